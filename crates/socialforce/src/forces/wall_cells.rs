//! The corrected profile's walls by place: the plane under the walls cut once into square
//! cells, each holding every segment that can be within the wall force's reach of a point
//! in it, in ascending wall order. Walls do not move, so an agent's candidates are its
//! cell's run: nothing is searched or remade while stepping, and the simulators rebuilt on
//! the same walls share one index ([`crate::Sim::with_agents`]).
//!
//! A cell of side `c` takes the segments closer than `reach + ¾c` to its centre (a point of
//! the cell is at most `c/√2` from it), so every segment within `reach` of an agent is in
//! its cell's run; the rest give exactly zero ([`crate::numerics::obstacle_lanes`]), so the
//! force is the same sum, bit for bit, as over every wall. Beyond the walls' box widened by
//! `reach + c` no segment is in reach, and there are no cells.
//!
//! Cells that hold the same walls share one run (along a straight wall, every cell within
//! its reach holds that wall alone), so the segments an agent reads are a few runs that stay
//! in the cache, not a copy per cell. Memory is bounded: at most [`MAX_CELLS`] cells and
//! [`MAX_ENTRIES`] entries (unless the walls alone are more: then one cell holds them all);
//! a scene that would need more gets larger cells (longer runs, the same forces).

use std::ops::Range;

use crowd_geom::CellLayout;

use crate::numerics::lanes::LANES;
use crate::numerics::obstacle_lanes::Segments;
use crate::sim::Wall;
use crate::{Real, Vec2};

/// The cells' side as a share of the force's reach (finer cells hold shorter runs and take
/// more memory; measured on `cargo xtask bench crowdnav --filter station`, docs/perf.md).
const CELL_IN_REACHES: Real = 0.25;

/// Most cells.
const MAX_CELLS: usize = 1 << 20;

/// Most entries, padding included (40 bytes each: 80 MB).
const MAX_ENTRIES: usize = 1 << 21;

/// The cells and their runs of candidate segments.
#[derive(Debug, Clone, Default)]
pub(crate) struct WallCells {
    cells: CellLayout,
    /// Cell `c`'s run is `runs[run_of[c]]` (start and end in `segs`, whole vectors). Cells
    /// with the same segments share one run (along a straight wall, every cell within its
    /// reach holds that wall alone): a few runs, which stay in the cache, however many
    /// cells.
    run_of: Vec<u32>,
    runs: Vec<(u32, u32)>,
    segs: Segments,
}

impl WallCells {
    /// Indexes `walls` for a force that reaches `reach` m (centre distance).
    pub(crate) fn new(walls: &[Wall], reach: Real) -> Self {
        if !(reach.is_finite() && reach > 0.0) {
            return Self::default();
        }
        let first = (reach * CELL_IN_REACHES).max(1e-3);
        let segments = || walls.iter().map(|w| &w.segment);
        let mut cell = first;
        while let Some(cells) =
            CellLayout::over_segments(segments(), reach + first, cell, MAX_CELLS)
        {
            // One cell holds every wall: nothing larger would hold fewer.
            let limit = if cells.len() == 1 {
                usize::MAX
            } else {
                MAX_ENTRIES
            };
            if let Some(grid) = Self::fill(cells, walls, reach, limit) {
                return grid;
            }
            cell = cells.cell() * 2.0;
        }
        Self::default()
    }

    /// The runs of every cell of `cells`, or `None` when they would take more than `limit`
    /// entries.
    fn fill(cells: CellLayout, walls: &[Wall], reach: Real, limit: usize) -> Option<Self> {
        let take = reach + 0.75 * cells.cell();
        let mut counts = vec![0u32; cells.len()];
        let mut total = 0usize;
        for w in walls {
            cells.near_segment(&w.segment, take, |c, _| {
                counts[c] += 1;
                total += 1;
            });
        }
        if total > limit {
            return None;
        }
        // Each cell's walls, in ascending order (walls are visited in order).
        let mut offsets = Vec::with_capacity(cells.len() + 1);
        offsets.push(0u32);
        let mut at = 0u32;
        for &k in &counts {
            at += k;
            offsets.push(at);
        }
        let mut ids = vec![0u32; total];
        let mut cursor: Vec<u32> = offsets[..cells.len()].to_vec();
        for (k, w) in walls.iter().enumerate() {
            cells.near_segment(&w.segment, take, |c, _| {
                ids[cursor[c] as usize] = k as u32;
                cursor[c] += 1;
            });
        }
        // One run per distinct list of walls, in the order cells first hold them (the map
        // is only looked up, never iterated, so the runs do not depend on its order).
        let mut interned: std::collections::HashMap<&[u32], u32> = std::collections::HashMap::new();
        let mut runs = vec![(0u32, 0u32)];
        // The walls of each run (those of the first cell that holds it).
        let mut lists: Vec<&[u32]> = vec![&[]];
        let mut entries = 0usize;
        let mut run_of = Vec::with_capacity(cells.len());
        for c in 0..cells.len() {
            let list = &ids[offsets[c] as usize..offsets[c + 1] as usize];
            if list.is_empty() {
                run_of.push(0);
                continue;
            }
            let next = runs.len() as u32;
            let r = *interned.entry(list).or_insert_with(|| {
                let start = entries;
                entries += list.len().next_multiple_of(LANES);
                runs.push((start as u32, entries as u32));
                lists.push(list);
                next
            });
            if entries > limit {
                return None;
            }
            run_of.push(r);
        }
        let mut segs = Segments::with_padding(entries);
        for (&(start, _), list) in runs.iter().zip(&lists) {
            for (k, &w) in list.iter().enumerate() {
                let (w, s) = (&walls[w as usize], &walls[w as usize].segment);
                segs.set(start as usize + k, s.start, s.end - s.start, w.inv_len_sq);
            }
        }
        Some(Self {
            cells,
            run_of,
            runs,
            segs,
        })
    }

    /// The candidates for an agent at `p`: its cell's run (empty outside the cells, or for
    /// a non-finite `p`).
    pub(crate) fn run(&self, p: Vec2) -> Range<usize> {
        match self.cells.index(p) {
            Some(c) => {
                let (start, end) = self.runs[self.run_of[c] as usize];
                start as usize..end as usize
            }
            None => 0..0,
        }
    }

    /// The candidates' arrays.
    pub(crate) fn segments(&self) -> &Segments {
        &self.segs
    }

    /// The cells' side (m).
    #[cfg(test)]
    pub(crate) fn cell(&self) -> Real {
        self.cells.cell()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowd_geom::{Segment, distance_point_segment};

    fn walls(segments: &[Segment]) -> Vec<Wall> {
        segments
            .iter()
            .map(|s| Wall {
                segment: *s,
                points: 0..0,
                inv_len_sq: 1.0 / (s.end - s.start).length_squared(),
            })
            .collect()
    }

    /// Every segment within reach of a point is in its cell's run, whatever the point.
    #[test]
    fn a_cell_holds_every_segment_in_reach() {
        let segs: Vec<Segment> = (0..40)
            .map(|k| {
                let a = Vec2::new((k * 7 % 23) as Real - 11.0, (k * 5 % 17) as Real - 8.0);
                Segment::new(a, a + Vec2::new(0.3 + 0.1 * (k % 4) as Real, 0.5))
            })
            .collect();
        let ws = walls(&segs);
        let reach = 3.7;
        let cells = WallCells::new(&ws, reach);
        let mut missed = 0;
        for i in 0..200 {
            for j in 0..120 {
                let p = Vec2::new(-17.0 + 0.173 * i as Real, -14.0 + 0.231 * j as Real);
                let run = cells.run(p);
                let s = cells.segments();
                for w in &ws {
                    let seg = &w.segment;
                    if distance_point_segment(p, seg.start, seg.end) < reach {
                        let found = run.clone().any(|k| {
                            s.start(k) == seg.start && s.direction(k) == seg.end - seg.start
                        });
                        missed += usize::from(!found);
                    }
                }
            }
        }
        assert_eq!(missed, 0);
    }

    #[test]
    fn runs_are_in_wall_order_and_whole_vectors() {
        let segs: Vec<Segment> = (0..30)
            .map(|k| {
                let a = Vec2::new(0.4 * k as Real, (k % 3) as Real);
                Segment::new(a, a + Vec2::new(0.4, 0.0))
            })
            .collect();
        let ws = walls(&segs);
        let cells = WallCells::new(&ws, 3.7);
        let p = Vec2::new(6.0, 1.0);
        let run = cells.run(p);
        assert!(run.start.is_multiple_of(LANES) && run.end.is_multiple_of(LANES));
        let xs: Vec<Real> = run
            .clone()
            .map(|k| cells.segments().start(k).x)
            .filter(|x| *x < 1.0e5)
            .collect();
        assert!(xs.len() > 8, "{xs:?}");
        assert!(xs.windows(2).all(|w| w[0] < w[1]), "{xs:?}");
    }

    #[test]
    fn far_away_nan_and_empty_have_no_candidates() {
        let ws = walls(&[Segment::new(Vec2::ZERO, Vec2::new(1.0, 0.0))]);
        let cells = WallCells::new(&ws, 3.7);
        for p in [
            Vec2::new(0.0, 100.0),
            Vec2::new(-1e300, 0.0),
            Vec2::new(Real::NAN, 0.0),
            Vec2::new(Real::INFINITY, 0.0),
        ] {
            assert!(cells.run(p).is_empty(), "{p:?}");
        }
        assert!(!cells.run(Vec2::new(0.5, 3.0)).is_empty());
        assert!(WallCells::new(&[], 3.7).run(Vec2::ZERO).is_empty());
    }

    /// Along one straight wall every cell in reach holds that wall alone: one run of one
    /// vector for all of them, and the same run wherever the agent is.
    #[test]
    fn cells_with_the_same_walls_share_one_run() {
        let ws = walls(&[Segment::new(Vec2::ZERO, Vec2::new(100.0, 0.0))]);
        let cells = WallCells::new(&ws, 3.7);
        assert_eq!(cells.segments().len(), LANES);
        assert_eq!(cells.runs.len(), 2, "the empty run and the wall's");
        let (a, b) = (
            cells.run(Vec2::new(1.0, 1.0)),
            cells.run(Vec2::new(90.0, -2.0)),
        );
        assert!(!a.is_empty() && a == b, "{a:?} {b:?}");
        // The room's four walls: a run per side and per corner's pair of walls.
        let side = 100.0;
        let c = [
            Vec2::new(0.0, 0.0),
            Vec2::new(side, 0.0),
            Vec2::new(side, side),
            Vec2::new(0.0, side),
        ];
        let room: Vec<Segment> = (0..4).map(|k| Segment::new(c[k], c[(k + 1) % 4])).collect();
        let cells = WallCells::new(&walls(&room), 3.7);
        assert!(cells.runs.len() <= 1 + 4 + 4, "{} runs", cells.runs.len());
    }

    /// A wall kilometres long gets larger cells, not more memory than the bound.
    #[test]
    fn memory_stays_bounded() {
        let ws = walls(&[
            Segment::new(Vec2::ZERO, Vec2::new(1.0e5, 0.0)),
            Segment::new(Vec2::ZERO, Vec2::new(0.0, 1.0e5)),
        ]);
        let cells = WallCells::new(&ws, 3.7);
        assert!(cells.cells.len() <= MAX_CELLS);
        assert!(cells.segments().len() <= MAX_ENTRIES);
        assert!(cells.cell() > 3.7 * CELL_IN_REACHES);
        assert!(!cells.run(Vec2::new(5.0e4, 1.0)).is_empty());
    }
}
