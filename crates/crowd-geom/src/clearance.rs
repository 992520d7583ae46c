//! A raster of lower bounds on the distance to the nearest of a set of segments, up to a
//! cap: the free space around a point answered by one lookup, so that a short move far
//! from every wall is known not to touch one without testing any wall.

use crate::{CellLayout, Real, Segment, Vec2};

/// Most cells; finer requests over a larger scene get larger cells.
const MAX_CELLS: usize = 1 << 20;

/// Taken off every bound, so that rounding in the distances never makes one too large (m).
const SLACK: Real = 1e-6;

/// Per square cell, a lower bound on the distance from any point of the cell to the
/// nearest segment, capped at `cap`.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct ClearanceMap {
    cells: CellLayout,
    cap: Real,
    /// Per cell of `cells`.
    bounds: Vec<f32>,
}

impl ClearanceMap {
    /// The map of `segments` with cells of side `cell` m (larger when the scene would need
    /// more than 2²⁰ of them) and bounds capped at `cap` m. Non-finite segments are left
    /// out (callers validate walls first).
    pub fn new(segments: &[Segment], cell: Real, cap: Real) -> Self {
        let cap = if cap.is_finite() { cap.max(0.0) } else { 0.0 };
        // Beyond the segments' box widened by more than the cap, every point is farther.
        let layout = CellLayout::over_segments(segments, cap + cell, cell, MAX_CELLS);
        let Some(cells) = layout.filter(|_| cap > 0.0) else {
            return Self {
                cap,
                ..Self::default()
            };
        };
        // A point of a cell is at most half its diagonal from the centre.
        let half_diagonal = cells.cell() * std::f64::consts::FRAC_1_SQRT_2;
        let reach = cap + half_diagonal;
        let mut nearest = vec![reach; cells.len()];
        for s in segments
            .iter()
            .filter(|s| s.start.is_finite() && s.end.is_finite())
        {
            cells.near_segment(s, reach, |c, d| nearest[c] = nearest[c].min(d));
        }
        let bounds = nearest
            .iter()
            // f32 rounds down here, never up.
            .map(|d| round_down((d - half_diagonal - SLACK).clamp(0.0, cap)))
            .collect();
        Self { cells, cap, bounds }
    }

    /// A lower bound on the distance from `p` to the nearest segment, at most the cap: 0
    /// for a non-finite `p` (nothing is promised there).
    pub fn lower_bound(&self, p: Vec2) -> Real {
        if !p.is_finite() {
            return 0.0;
        }
        // Outside the widened box (or no segments): the cap away from every segment.
        self.cells
            .index(p)
            .map_or(self.cap, |c| Real::from(self.bounds[c]))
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
    use crate::distance_point_segment;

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
        assert!(vast.cells.len() <= MAX_CELLS);
        assert_eq!(vast.lower_bound(Vec2::new(5.0e5, 5.0e5)), 0.0);
        assert!(vast.lower_bound(Vec2::new(5.0e5, 5.0e5 + 20.0)) <= 1.0);
    }
}
