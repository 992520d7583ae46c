//! Walls of a scene: polylines from the config, split into segments and indexed once, and
//! the two tests the environment needs, a disc's move touching a wall (the robot's
//! collision) and a point's move crossing one (no pedestrian walks through a wall).

use std::sync::{Arc, OnceLock};

use crowd_geom::{
    ClearanceMap, Segment, SegmentGrid, distance_point_segment, distance_segment_segment,
    intersect_segment_segment,
};
use serde::{Deserialize, Serialize};

use crate::{Real, Vec2};

/// One wall in a config: `[[scene.walls]]` with `points = [[x, y], ...]` in metres, and
/// `closed = true` to join the last point to the first (a polygon: a pillar, a table).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct WallConfig {
    /// The corners, at least two (three for a closed wall).
    pub points: Vec<[Real; 2]>,
    /// Whether the last point joins the first (default: false).
    #[serde(default, skip_serializing_if = "std::ops::Not::not")]
    pub closed: bool,
}

impl WallConfig {
    /// The wall's corners as points.
    pub fn vertices(&self) -> Vec<Vec2> {
        self.points.iter().map(|p| Vec2::new(p[0], p[1])).collect()
    }

    /// The wall's segments, in order (the closing one last); zero-length ones are left out.
    pub fn segments(&self) -> Vec<Segment> {
        let v = self.vertices();
        let mut out: Vec<Segment> = v.windows(2).map(|w| Segment::new(w[0], w[1])).collect();
        if self.closed && v.len() >= 3 {
            out.push(Segment::new(v[v.len() - 1], v[0]));
        }
        out.retain(|s| s.start != s.end);
        out
    }

    /// Why this wall is unusable, if it is: fewer than two points (three when closed), a
    /// non-finite coordinate, or no length at all.
    pub fn problem(&self) -> Option<String> {
        let least = if self.closed { 3 } else { 2 };
        if self.points.len() < least {
            return Some(format!(
                "has {} point(s); a{} wall needs at least {least}",
                self.points.len(),
                if self.closed { " closed" } else { "n open" }
            ));
        }
        if let Some(p) = self
            .points
            .iter()
            .find(|p| !(p[0].is_finite() && p[1].is_finite()))
        {
            return Some(format!("has a non-finite point [{}, {}]", p[0], p[1]));
        }
        if self.segments().is_empty() {
            return Some("has no length (every point is the same)".to_owned());
        }
        None
    }
}

/// The walls of a scene as segments, with their spatial index and a wall index per segment.
/// Queries take a scratch vector for the candidates (kept by the caller: no allocation).
#[derive(Debug, Clone, Default)]
pub struct Walls {
    grid: SegmentGrid,
    /// For each segment, the `[[scene.walls]]` entry it belongs to.
    owner: Vec<usize>,
    /// The free space around each place, up to [`CLEAR_CAP`]: made on first use (an
    /// environment that never steps, such as a robot controller's, never makes it) and
    /// shared by clones.
    clear: Arc<OnceLock<ClearanceMap>>,
}

/// Cell side of the walls' index in m: a few robot steps.
const CELL: Real = 2.0;

/// Cell side (m) and cap (m) of the clearance map: a pedestrian's move in one step is a
/// few tenths of a metre, so most moves are known to cross no wall by one lookup.
const CLEAR_CELL: Real = 0.25;
const CLEAR_CAP: Real = 1.0;

impl Walls {
    /// Indexes the walls of a config (validated before: bad walls are skipped here).
    pub fn new(walls: &[WallConfig]) -> Self {
        let (mut segments, mut owner) = (Vec::new(), Vec::new());
        for (w, wall) in walls.iter().enumerate() {
            if wall.problem().is_some() {
                continue;
            }
            for s in wall.segments() {
                segments.push(s);
                owner.push(w);
            }
        }
        Self {
            clear: Default::default(),
            grid: SegmentGrid::new(&segments, CELL),
            owner,
        }
    }

    /// Whether there are no walls.
    pub fn is_empty(&self) -> bool {
        self.grid.is_empty()
    }

    /// Every segment, wall after wall.
    pub fn segments(&self) -> &[Segment] {
        self.grid.segments()
    }

    /// The segments' spatial index.
    pub(crate) fn grid(&self) -> &SegmentGrid {
        &self.grid
    }

    /// The wall entry that segment `segment` belongs to.
    pub fn owner(&self, segment: usize) -> usize {
        self.owner[segment]
    }

    /// The first segment (lowest index) that a disc of `radius` touches while moving
    /// linearly from `a` to `b`: the swept-disc test, as for pedestrians.
    pub fn swept_hit(
        &self,
        a: Vec2,
        b: Vec2,
        radius: Real,
        scratch: &mut Vec<u32>,
    ) -> Option<usize> {
        if self.is_empty() {
            return None;
        }
        self.grid.near_segment(a, b, radius, scratch);
        let segs = self.grid.segments();
        scratch
            .iter()
            .map(|&i| i as usize)
            .find(|&i| distance_segment_segment(a, b, segs[i].start, segs[i].end) < radius)
    }

    fn clearance_map(&self) -> &ClearanceMap {
        self.clear
            .get_or_init(|| ClearanceMap::new(self.segments(), CLEAR_CELL, CLEAR_CAP))
    }

    /// Whether the move from `a` to `b` crosses (or touches) a wall.
    pub fn crosses(&self, a: Vec2, b: Vec2, scratch: &mut Vec<u32>) -> bool {
        // Every point of the move is within its length of `a`: with no wall that near, it
        // touches none (the answer the test below would give, without the test).
        if self.is_empty() || (b - a).length() < self.clearance_map().lower_bound(a) {
            return false;
        }
        self.grid.near_segment(a, b, 0.0, scratch);
        let segs = self.grid.segments();
        scratch
            .iter()
            .any(|&i| intersect_segment_segment(a, b, segs[i as usize].start, segs[i as usize].end))
    }

    /// The nearest point of any wall within `range` of `p`.
    pub fn nearest_point(&self, p: Vec2, range: Real, scratch: &mut Vec<u32>) -> Option<Vec2> {
        self.grid.near_point(p, range, scratch);
        let segs = self.grid.segments();
        scratch
            .iter()
            .map(|&i| {
                let s = &segs[i as usize];
                crowd_geom::closest_point_segment(p, s.start, s.end)
            })
            .map(|q| ((q - p).length(), q))
            .filter(|(d, _)| *d < range)
            .min_by(|a, b| a.0.total_cmp(&b.0))
            .map(|(_, q)| q)
    }

    /// Distance from `p` to the nearest wall within `range` (`range` itself if none is).
    pub fn clearance(&self, p: Vec2, range: Real, scratch: &mut Vec<u32>) -> Real {
        if self.is_empty() {
            return range;
        }
        self.grid.near_point(p, range, scratch);
        let segs = self.grid.segments();
        scratch
            .iter()
            .map(|&i| distance_point_segment(p, segs[i as usize].start, segs[i as usize].end))
            .fold(range, Real::min)
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn wall(points: &[[Real; 2]], closed: bool) -> WallConfig {
        WallConfig {
            points: points.to_vec(),
            closed,
        }
    }

    #[test]
    fn polylines_polygons_and_bad_walls() {
        let box_ = wall(&[[0.0, 0.0], [1.0, 0.0], [1.0, 1.0], [0.0, 1.0]], true);
        assert_eq!(box_.segments().len(), 4);
        assert!(box_.problem().is_none());
        assert!(
            wall(&[[0.0, 0.0]], false)
                .problem()
                .unwrap()
                .contains("1 point")
        );
        assert!(wall(&[[0.0, 0.0], [1.0, 0.0]], true).problem().is_some());
        assert!(
            wall(&[[0.0, 0.0], [Real::NAN, 0.0]], false)
                .problem()
                .unwrap()
                .contains("non-finite")
        );
        assert!(
            wall(&[[2.0, 2.0], [2.0, 2.0]], false)
                .problem()
                .unwrap()
                .contains("no length")
        );
    }

    #[test]
    fn swept_discs_and_crossings() {
        let walls = Walls::new(&[
            wall(&[[-5.0, 0.0], [5.0, 0.0]], false),
            wall(
                &[[10.0, -1.0], [11.0, -1.0], [11.0, 1.0], [10.0, 1.0]],
                true,
            ),
        ]);
        let mut sc = Vec::new();
        assert_eq!(walls.segments().len(), 5);
        assert_eq!(walls.owner(4), 1);
        // A disc of 0.3 m moving parallel at 0.4 m does not touch; at 0.25 m it does.
        assert_eq!(
            walls.swept_hit(Vec2::new(-1.0, 0.4), Vec2::new(1.0, 0.4), 0.3, &mut sc),
            None
        );
        assert_eq!(
            walls.swept_hit(Vec2::new(-1.0, 0.25), Vec2::new(1.0, 0.25), 0.3, &mut sc),
            Some(0)
        );
        // Jumping over the wall within one step is a hit and a crossing.
        assert_eq!(
            walls.swept_hit(Vec2::new(0.0, 1.0), Vec2::new(0.0, -1.0), 0.3, &mut sc),
            Some(0)
        );
        assert!(walls.crosses(Vec2::new(0.0, 1.0), Vec2::new(0.0, -1.0), &mut sc));
        assert!(!walls.crosses(Vec2::new(0.0, 1.0), Vec2::new(3.0, 2.0), &mut sc));
        assert_eq!(
            walls.swept_hit(Vec2::new(9.5, 0.0), Vec2::new(9.8, 0.0), 0.3, &mut sc),
            Some(4)
        );
        assert!((walls.clearance(Vec2::new(0.0, 2.0), 5.0, &mut sc) - 2.0).abs() < 1e-12);
        assert_eq!(walls.clearance(Vec2::new(0.0, 20.0), 5.0, &mut sc), 5.0);
    }

    /// The clearance map only skips tests whose answer is "no": every move near and far
    /// from the walls answers as the test against every segment does.
    #[test]
    fn crossings_are_those_of_every_segment() {
        let walls = Walls::new(&[
            wall(&[[-5.0, 0.0], [5.0, 0.0], [5.0, 3.0]], false),
            wall(&[[1.0, 1.0], [1.3, 1.0], [1.3, 1.4], [1.0, 1.4]], true),
        ]);
        let segs = walls.segments().to_vec();
        let mut sc = Vec::new();
        let (mut hits, mut moves) = (0, 0);
        for i in 0..120 {
            for j in 0..60 {
                let a = Vec2::new(-6.0 + 0.1 * i as Real, -1.5 + 0.083 * j as Real);
                for k in 0..8 {
                    let angle = std::f64::consts::TAU * k as Real / 8.0 + 0.1 * j as Real;
                    let b = a + Vec2::from_angle(angle) * (0.05 + 0.11 * k as Real);
                    let want = segs
                        .iter()
                        .any(|s| intersect_segment_segment(a, b, s.start, s.end));
                    assert_eq!(walls.crosses(a, b, &mut sc), want, "{a:?} -> {b:?}");
                    hits += usize::from(want);
                    moves += 1;
                }
            }
        }
        assert!(hits > 100 && hits < moves / 4, "{hits} of {moves}");
    }
}
