//! A uniform grid over line segments: which walls can be within a distance of a point or of
//! a short move, without looking at every wall (the spatial index of the simulator's
//! obstacle force and of the environment's wall tests).

use crate::{Real, Segment, Vec2};

/// Most cells along one axis; a finer request gets larger cells.
const MAX_CELLS_PER_AXIS: usize = 512;

/// What [`SegmentGrid::near_point_ascending`] keeps between calls: the candidates, and a
/// bit per segment with the words set (so each comes back once, in order, without sorting).
#[derive(Debug, Clone, Default)]
pub struct GridScratch {
    /// The last query's candidates.
    pub out: Vec<u32>,
    bits: Vec<u64>,
    words: Vec<u32>,
}

/// Segments bucketed into square cells by their bounding boxes.
///
/// A query returns the indices of every segment whose bounding box meets the query's box,
/// ascending and each once, so a caller that then tests the exact distance visits the
/// segments in their original order: summing over the candidates gives the same floating
/// point result as summing over all segments and skipping those out of range.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct SegmentGrid {
    segments: Vec<Segment>,
    origin: Vec2,
    cell: Real,
    nx: usize,
    ny: usize,
    /// Cell `c` holds `items[offsets[c]..offsets[c + 1]]`.
    offsets: Vec<u32>,
    items: Vec<u32>,
}

impl SegmentGrid {
    /// Buckets `segments` into cells of side `cell` m (at least 1 mm; larger when the
    /// segments span more than 512 cells along an axis). Non-finite segments are left out
    /// of every cell (callers validate walls before indexing them).
    pub fn new(segments: &[Segment], cell: Real) -> Self {
        let finite = |s: &Segment| s.start.is_finite() && s.end.is_finite();
        let (mut lo, mut hi) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
        for s in segments.iter().filter(|s| finite(s)) {
            lo = lo.min(s.start.min(s.end));
            hi = hi.max(s.start.max(s.end));
        }
        if lo.x > hi.x {
            return Self {
                segments: segments.to_vec(),
                ..Self::default()
            };
        }
        let extent = (hi - lo).max_element();
        let cell = if cell.is_finite() {
            cell.max(1e-3)
        } else {
            extent.max(1e-3)
        }
        .max(extent / MAX_CELLS_PER_AXIS as Real);
        let nx = (((hi.x - lo.x) / cell).floor() as usize + 1).min(MAX_CELLS_PER_AXIS + 1);
        let ny = (((hi.y - lo.y) / cell).floor() as usize + 1).min(MAX_CELLS_PER_AXIS + 1);
        let mut grid = Self {
            segments: segments.to_vec(),
            origin: lo,
            cell,
            nx,
            ny,
            offsets: vec![0; nx * ny + 1],
            items: Vec::new(),
        };
        // Two passes: count per cell, then fill (compressed rows, no per-cell vectors).
        let ranges: Vec<Option<[usize; 4]>> = segments
            .iter()
            .map(|s| finite(s).then(|| grid.cells_of(s.start.min(s.end), s.start.max(s.end)))?)
            .collect();
        for r in ranges.iter().flatten() {
            for y in r[2]..=r[3] {
                for x in r[0]..=r[1] {
                    grid.offsets[y * nx + x + 1] += 1;
                }
            }
        }
        for c in 0..nx * ny {
            grid.offsets[c + 1] += grid.offsets[c];
        }
        let mut fill = grid.offsets.clone();
        grid.items = vec![0; grid.offsets[nx * ny] as usize];
        for (i, r) in ranges.iter().enumerate() {
            let Some(r) = r else { continue };
            for y in r[2]..=r[3] {
                for x in r[0]..=r[1] {
                    let c = y * nx + x;
                    grid.items[fill[c] as usize] = i as u32;
                    fill[c] += 1;
                }
            }
        }
        grid
    }

    /// The indexed segments, in the order given.
    pub fn segments(&self) -> &[Segment] {
        &self.segments
    }

    /// Whether there are no segments.
    pub fn is_empty(&self) -> bool {
        self.segments.is_empty()
    }

    /// The cell range `[x0, x1, y0, y1]` covering the box `[lo, hi]`, or `None` when the box
    /// misses the grid.
    fn cells_of(&self, lo: Vec2, hi: Vec2) -> Option<[usize; 4]> {
        if self.nx == 0 || !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let a = (lo - self.origin) / self.cell;
        let b = (hi - self.origin) / self.cell;
        let (mx, my) = ((self.nx - 1) as Real, (self.ny - 1) as Real);
        if b.x < 0.0 || b.y < 0.0 || a.x.floor() > mx || a.y.floor() > my {
            return None;
        }
        let clamp = |v: Real, m: Real| v.floor().clamp(0.0, m) as usize;
        Some([
            clamp(a.x, mx),
            clamp(b.x, mx),
            clamp(a.y, my),
            clamp(b.y, my),
        ])
    }

    /// Writes into `out` (cleared first) the segments whose bounding boxes meet the box
    /// `[lo, hi]`: every segment closer than the box's margin is among them.
    pub fn query_box(&self, lo: Vec2, hi: Vec2, out: &mut Vec<u32>) {
        out.clear();
        let Some([x0, x1, y0, y1]) = self.cells_of(lo, hi) else {
            return;
        };
        for y in y0..=y1 {
            let row = y * self.nx;
            let (s, e) = (self.offsets[row + x0], self.offsets[row + x1 + 1]);
            out.extend_from_slice(&self.items[s as usize..e as usize]);
        }
        if y1 > y0 || x1 > x0 {
            out.sort_unstable();
            out.dedup();
        }
    }

    /// The candidates within `radius` of `point` into `scratch.out`, ascending and each
    /// once, without sorting them: each marks its bit in a bitmap over the segments, and the
    /// words marked are read back in order.
    pub fn near_point_ascending(&self, point: Vec2, radius: Real, scratch: &mut GridScratch) {
        scratch.out.clear();
        let r = Vec2::splat(radius);
        let Some([x0, x1, y0, y1]) = self.cells_of(point - r, point + r) else {
            return;
        };
        let n_words = self.segments.len().div_ceil(64);
        if scratch.bits.len() != n_words {
            scratch.bits = vec![0; n_words];
        }
        scratch.words.clear();
        for y in y0..=y1 {
            let row = y * self.nx;
            let (s, e) = (self.offsets[row + x0], self.offsets[row + x1 + 1]);
            for &i in &self.items[s as usize..e as usize] {
                let word = &mut scratch.bits[(i >> 6) as usize];
                if *word == 0 {
                    scratch.words.push(i >> 6);
                }
                *word |= 1 << (i & 63);
            }
        }
        scratch.words.sort_unstable();
        for &w in &scratch.words {
            let mut bits = std::mem::take(&mut scratch.bits[w as usize]);
            while bits != 0 {
                scratch.out.push((w << 6) | bits.trailing_zeros());
                bits &= bits - 1;
            }
        }
    }

    /// The candidates within `radius` of `point` (a superset: test the exact distance).
    pub fn near_point(&self, point: Vec2, radius: Real, out: &mut Vec<u32>) {
        self.query_box(
            point - Vec2::splat(radius),
            point + Vec2::splat(radius),
            out,
        );
    }

    /// The candidates within `radius` of the segment `[a, b]` (a superset).
    pub fn near_segment(&self, a: Vec2, b: Vec2, radius: Real, out: &mut Vec<u32>) {
        self.query_box(
            a.min(b) - Vec2::splat(radius),
            a.max(b) + Vec2::splat(radius),
            out,
        );
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::distance_point_segment;

    #[test]
    fn finds_exactly_the_walls_in_range_in_order() {
        let v = Vec2::new;
        let walls = [
            Segment::new(v(0.0, 0.0), v(10.0, 0.0)),
            Segment::new(v(0.0, 5.0), v(10.0, 5.0)),
            Segment::new(v(20.0, -3.0), v(20.0, 8.0)),
        ];
        let grid = SegmentGrid::new(&walls, 1.0);
        let mut out = Vec::new();
        grid.near_point(v(5.0, 1.0), 1.5, &mut out);
        assert_eq!(out, [0]);
        grid.near_point(v(5.0, 2.5), 3.0, &mut out);
        assert_eq!(out, [0, 1]);
        grid.near_point(v(-50.0, 2.5), 3.0, &mut out);
        assert!(out.is_empty());
        grid.near_segment(v(11.0, 2.0), v(19.5, 2.0), 0.6, &mut out);
        assert_eq!(out, [2]);
        let mut scratch = GridScratch::default();
        grid.near_point_ascending(v(5.0, 2.5), 3.0, &mut scratch);
        assert_eq!(scratch.out, [0, 1]);
        assert!(SegmentGrid::new(&[], 1.0).is_empty());
        let mut none = vec![7];
        SegmentGrid::new(&[], 1.0).near_point(v(0.0, 0.0), 1.0, &mut none);
        assert!(none.is_empty());
        // Every wall within the radius is a candidate (brute force over a lattice).
        for i in -5..30 {
            for j in -5..12 {
                let p = v(i as Real * 0.9, j as Real * 0.8);
                grid.near_point(p, 1.3, &mut out);
                grid.near_point_ascending(p, 1.3, &mut scratch);
                assert_eq!(scratch.out, out);
                for (k, w) in walls.iter().enumerate() {
                    if distance_point_segment(p, w.start, w.end) < 1.3 {
                        assert!(out.contains(&(k as u32)), "{p:?} {k}");
                    }
                }
            }
        }
    }
}
