//! A raster of lower bounds on the distance to the nearest of a set of segments, up to a
//! cap: the free space around a point answered by one lookup, so that a short move far
//! from every wall is known not to touch one without testing any wall.

use crate::{Real, Segment, Vec2, distance_point_segment};

/// Most cells; finer requests over a larger scene get larger cells.
const MAX_CELLS: usize = 1 << 20;

/// Taken off every bound, so that rounding in the distances never makes one too large (m).
const SLACK: Real = 1e-6;

/// Per square cell, a lower bound on the distance from any point of the cell to the
/// nearest segment, capped at [`ClearanceMap::cap`].
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClearanceMap {
    origin: Vec2,
    cell: Real,
    nx: usize,
    ny: usize,
    cap: Real,
    /// Row-major bounds.
    bounds: Vec<f32>,
}

impl ClearanceMap {
    /// The map of `segments` with cells of side `cell` m (larger when the scene would need
    /// more than 2²⁰ of them) and bounds capped at `cap` m. Non-finite segments are left
    /// out (callers validate walls first).
    pub fn new(segments: &[Segment], cell: Real, cap: Real) -> Self {
        let finite: Vec<&Segment> = segments
            .iter()
            .filter(|s| s.start.is_finite() && s.end.is_finite())
            .collect();
        let (mut lo, mut hi) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
        for s in &finite {
            lo = lo.min(s.start.min(s.end));
            hi = hi.max(s.start.max(s.end));
        }
        let cap = if cap.is_finite() { cap.max(0.0) } else { 0.0 };
        if finite.is_empty() || !(cell.is_finite() && cell > 0.0) || cap == 0.0 {
            return Self {
                cap,
                ..Self::default()
            };
        }
        // Beyond the segments' box widened by the cap, every point is the cap away.
        let origin = lo - Vec2::splat(cap);
        let extent = hi + Vec2::splat(cap) - origin;
        let mut cell = cell;
        let count = |c: Real| {
            (
                (extent.x / c).ceil().max(1.0),
                (extent.y / c).ceil().max(1.0),
            )
        };
        while count(cell).0 * count(cell).1 > MAX_CELLS as Real {
            cell *= 2.0;
        }
        let (nx, ny) = (count(cell).0 as usize, count(cell).1 as usize);
        // A point of a cell is at most half its diagonal from the centre.
        let half_diagonal = cell * std::f64::consts::FRAC_1_SQRT_2;
        let reach = cap + half_diagonal;
        let mut nearest = vec![reach; nx * ny];
        let last = |n: usize| (n - 1) as Real;
        for s in finite {
            let a = ((s.start.min(s.end) - Vec2::splat(reach) - origin) / cell).floor();
            let b = ((s.start.max(s.end) + Vec2::splat(reach) - origin) / cell).floor();
            let (x0, x1) = (
                a.x.clamp(0.0, last(nx)) as usize,
                b.x.clamp(0.0, last(nx)) as usize,
            );
            let (y0, y1) = (
                a.y.clamp(0.0, last(ny)) as usize,
                b.y.clamp(0.0, last(ny)) as usize,
            );
            for y in y0..=y1 {
                for x in x0..=x1 {
                    let centre = origin + Vec2::new(x as Real + 0.5, y as Real + 0.5) * cell;
                    let d = distance_point_segment(centre, s.start, s.end);
                    let slot = &mut nearest[y * nx + x];
                    *slot = slot.min(d);
                }
            }
        }
        let bounds = nearest
            .iter()
            // f32 rounds down here, never up.
            .map(|d| round_down((d - half_diagonal - SLACK).clamp(0.0, cap)))
            .collect();
        Self {
            origin,
            cell,
            nx,
            ny,
            cap,
            bounds,
        }
    }

    /// A lower bound on the distance from `p` to the nearest segment, at most the cap: 0
    /// for a non-finite `p` (nothing is promised there).
    pub fn lower_bound(&self, p: Vec2) -> Real {
        if !p.is_finite() {
            return 0.0;
        }
        let q = (p - self.origin) / self.cell;
        if !(q.x >= 0.0 && q.y >= 0.0 && q.x < self.nx as Real && q.y < self.ny as Real) {
            // Outside the widened box (or no segments): the cap away from every segment.
            return self.cap;
        }
        Real::from(self.bounds[q.y as usize * self.nx + q.x as usize])
    }

    /// The most a bound says (m).
    pub fn cap(&self) -> Real {
        self.cap
    }
}

/// The largest `f32` not above `x` (for `x ≥ 0`).
fn round_down(x: Real) -> f32 {
    let f = x as f32;
    if Real::from(f) > x { f.next_down() } else { f }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn bounds_are_below_the_true_distance_and_close_to_it() {
        let segs = vec![
            Segment::new(Vec2::new(0.0, 0.0), Vec2::new(10.0, 0.0)),
            Segment::new(Vec2::new(3.0, 2.0), Vec2::new(3.3, 5.0)),
            Segment::new(Vec2::new(8.0, 4.0), Vec2::new(6.0, 1.0)),
        ];
        let map = ClearanceMap::new(&segs, 0.25, 1.0);
        let mut gap: Real = 0.0;
        for i in 0..300 {
            for j in 0..200 {
                let p = Vec2::new(-2.0 + 0.047 * i as Real, -2.0 + 0.049 * j as Real);
                let truth = segs
                    .iter()
                    .map(|s| distance_point_segment(p, s.start, s.end))
                    .fold(Real::INFINITY, Real::min);
                let b = map.lower_bound(p);
                assert!(b <= truth && b <= 1.0, "{p:?}: bound {b} above {truth}");
                gap = gap.max(truth.min(1.0) - b);
            }
        }
        // At most a cell's diagonal below the truth (and the slack).
        assert!(gap <= 0.25 * 2.0_f64.sqrt() + 1e-5, "{gap}");
        assert_eq!(map.lower_bound(Vec2::new(50.0, 50.0)), 1.0);
        assert_eq!(map.lower_bound(Vec2::new(Real::NAN, 0.0)), 0.0);
        assert_eq!(map.lower_bound(Vec2::new(5.0, 0.0)), 0.0);
    }

    #[test]
    fn no_segments_or_a_vast_scene() {
        assert_eq!(
            ClearanceMap::new(&[], 0.25, 1.0).lower_bound(Vec2::ZERO),
            1.0
        );
        let vast = ClearanceMap::new(
            &[Segment::new(Vec2::ZERO, Vec2::new(1.0e6, 1.0e6))],
            0.25,
            1.0,
        );
        assert!(vast.nx * vast.ny <= MAX_CELLS);
        assert_eq!(vast.lower_bound(Vec2::new(5.0e5, 5.0e5)), 0.0);
        assert!(vast.lower_bound(Vec2::new(5.0e5, 5.0e5 + 20.0)) <= 1.0);
    }
}
