//! A uniform layout of square cells over the box of some segments: which cell a point lies
//! in, and the cells whose centres are near a segment. The tables by place over walls (the
//! simulator's runs of near walls, the environment's clearance map) are laid out on it.

use crate::{Real, Segment, Vec2, distance_point_segment};

/// Square cells over a box, row-major.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct CellLayout {
    origin: Vec2,
    cell: Real,
    nx: usize,
    ny: usize,
}

impl CellLayout {
    /// Cells of side `cell` m over the box of the finite `segments` widened by `margin` on
    /// every side, the side doubled until there are at most `max_cells`; `None` without a
    /// finite segment, or for a side or margin that is not finite and positive (a zero
    /// margin is allowed).
    pub fn over_segments<'s>(
        segments: impl IntoIterator<Item = &'s Segment>,
        margin: Real,
        cell: Real,
        max_cells: usize,
    ) -> Option<Self> {
        let (mut lo, mut hi) = (Vec2::splat(Real::INFINITY), Vec2::splat(Real::NEG_INFINITY));
        for s in segments {
            if s.start.is_finite() && s.end.is_finite() {
                lo = lo.min(s.start.min(s.end));
                hi = hi.max(s.start.max(s.end));
            }
        }
        let usable = margin.is_finite() && margin >= 0.0 && cell.is_finite() && cell > 0.0;
        if lo.x > hi.x || !usable {
            return None;
        }
        let origin = lo - Vec2::splat(margin);
        let extent = hi + Vec2::splat(margin) - origin;
        let count = |c: Real| {
            (
                (extent.x / c).ceil().max(1.0),
                (extent.y / c).ceil().max(1.0),
            )
        };
        let mut cell = cell;
        while count(cell).0 * count(cell).1 > max_cells.max(1) as Real {
            cell *= 2.0;
        }
        let (nx, ny) = count(cell);
        Some(Self {
            origin,
            cell,
            nx: nx as usize,
            ny: ny as usize,
        })
    }

    /// The cells' side (m).
    pub fn cell(&self) -> Real {
        self.cell
    }

    /// How many cells.
    pub fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Whether there are no cells.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }

    /// The cell `p` lies in; `None` outside the cells or for a non-finite `p`.
    pub fn index(&self, p: Vec2) -> Option<usize> {
        let q = (p - self.origin) / self.cell;
        let inside = q.x >= 0.0 && q.y >= 0.0 && q.x < self.nx as Real && q.y < self.ny as Real;
        inside.then(|| q.y as usize * self.nx + q.x as usize)
    }

    /// Calls `f(cell, distance)` for every cell whose centre is closer than `reach` to `s`,
    /// in row order, with the centre's distance to `s`.
    pub fn near_segment(&self, s: &Segment, reach: Real, mut f: impl FnMut(usize, Real)) {
        if self.is_empty() {
            return;
        }
        let grow = Vec2::splat(reach);
        let a = ((s.start.min(s.end) - grow - self.origin) / self.cell).floor();
        let b = ((s.start.max(s.end) + grow - self.origin) / self.cell).floor();
        let clamp = |v: Real, n: usize| v.clamp(0.0, (n - 1) as Real) as usize;
        let (x0, x1) = (clamp(a.x, self.nx), clamp(b.x, self.nx));
        let (y0, y1) = (clamp(a.y, self.ny), clamp(b.y, self.ny));
        for y in y0..=y1 {
            for x in x0..=x1 {
                let centre = self.origin + Vec2::new(x as Real + 0.5, y as Real + 0.5) * self.cell;
                let d = distance_point_segment(centre, s.start, s.end);
                if d < reach {
                    f(y * self.nx + x, d);
                }
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn cells_points_and_segments() {
        let s = Segment::new(Vec2::new(0.0, 0.0), Vec2::new(4.0, 0.0));
        let layout = CellLayout::over_segments([&s], 1.0, 0.5, 1000).unwrap();
        assert_eq!((layout.nx, layout.ny, layout.cell()), (12, 4, 0.5));
        assert_eq!(layout.index(Vec2::new(-1.0, -1.0)), Some(0));
        assert_eq!(layout.index(Vec2::new(-1.01, 0.0)), None);
        assert_eq!(layout.index(Vec2::new(Real::NAN, 0.0)), None);
        let mut near = Vec::new();
        layout.near_segment(&s, 0.3, |c, d| near.push((c, d)));
        // The two rows of centres 0.25 m from the segment, over its length.
        assert_eq!(near.len(), 16);
        assert!(near.iter().all(|&(_, d)| (d - 0.25).abs() < 1e-12));
        assert!(near.windows(2).all(|w| w[0].0 < w[1].0));
        // Too many cells: larger ones.
        let coarse = CellLayout::over_segments([&s], 1.0, 0.5, 10).unwrap();
        assert!(coarse.len() <= 10 && coarse.cell() > 0.5);
        assert!(CellLayout::over_segments([], 1.0, 0.5, 10).is_none());
        assert!(CellLayout::over_segments([&s], 1.0, 0.0, 10).is_none());
    }
}
