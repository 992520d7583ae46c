//! The obstacle force: exponential repulsion from every wall sample point in range
//! (PySocialForce's), or from the nearest point of every wall segment in range (the
//! corrected profile's, Helbing & Molnár's border force on exact segment distances).

use crowd_geom::{GridScratch, SegmentGrid, distance_point_segment};

use crate::config::ObstacleForceConfig;
use crate::forces::normalize_with;
use crate::numerics::obstacle_lanes::{self, Candidates, Params};
use crate::sim::Wall;
use crate::{Real, Vec2};

/// Writes `factor · Σ_points ê·exp(−δ/σ)` per agent, over the sample points with surface
/// distance `δ = ‖p − o‖ − r` below `threshold + r` (PySocialForce's test, which makes the
/// centre-distance cut-off `threshold + 2r`).
///
/// A wall whose segment is out of range as a whole is skipped without visiting its points;
/// the result is the same, because every sample point lies on the segment. The walls near
/// an agent come from `grid` in ascending order, so the sum runs in the walls' order, as
/// over all of them: the index changes the work, not one bit of the force.
#[allow(clippy::too_many_arguments)]
pub(crate) fn obstacle(
    positions: &[Vec2],
    walls: &[Wall],
    grid: &SegmentGrid,
    near: &mut Vec<u32>,
    points: &[Vec2],
    agent_radius: Real,
    cfg: &ObstacleForceConfig,
    norm: impl Fn(Vec2) -> Real + Copy,
    out: &mut [Vec2],
) {
    let cutoff = cfg.threshold + agent_radius;
    for (f, p) in out.iter_mut().zip(positions) {
        let mut acc = Vec2::ZERO;
        grid.near_point(*p, (cutoff + agent_radius + 1e-9).max(0.0), near);
        for wall in near.iter().map(|&w| &walls[w as usize]) {
            let gap = distance_point_segment(*p, wall.segment.start, wall.segment.end);
            // Margin against round-off between the segment distance and the point norms.
            if gap - agent_radius >= cutoff + 1e-9 {
                continue;
            }
            for o in &points[wall.points.clone()] {
                let (e, dist) = normalize_with(*p - *o, norm);
                let surface = dist - agent_radius;
                if surface < cutoff {
                    let w = (-surface / cfg.sigma).exp();
                    acc.x += e.x * w;
                    acc.y += e.y * w;
                }
            }
        }
        *f = Vec2::new(acc.x * cfg.factor, acc.y * cfg.factor);
    }
}

/// The corrected profile's obstacle force: `factor · Σ_segments ê·exp(−δ/σ)` per agent, with
/// `δ = d − r` the surface distance to the segment's nearest point and `ê` the unit vector
/// from it to the agent, over the segments with `δ` below `threshold + r` (the package's
/// cut-off, on the exact distance). One term per segment instead of one per sample point:
/// the force no longer grows with `scene.resolution` or with the length of wall in range,
/// so a person fits through a 1.2 m door (`docs/socialforce.md`). An agent exactly on a
/// segment is pushed along its normal.
#[allow(clippy::too_many_arguments)]
pub(crate) fn obstacle_segments(
    positions: &[Vec2],
    walls: &[Wall],
    grid: &SegmentGrid,
    lists: &mut NearLists,
    agent_radius: Real,
    cfg: &ObstacleForceConfig,
    out: &mut [Vec2],
) {
    let cutoff = cfg.threshold + agent_radius;
    // Centre distance below which a segment counts: δ < cutoff ⇔ d < cutoff + r.
    let params = Params {
        radius: agent_radius,
        reach: (cutoff + agent_radius).max(0.0),
        sigma: cfg.sigma,
    };
    lists.fit(positions.len());
    for (i, (f, p)) in out.iter_mut().zip(positions).enumerate() {
        let list = lists.for_agent(i, *p, params.reach, walls, grid);
        let acc = obstacle_lanes::sum(&params, *p, list);
        *f = Vec2::new(acc.x * cfg.factor, acc.y * cfg.factor);
    }
}

/// How far (m) an agent may move from where its list of near walls was made before it is
/// made again: a list holds every segment within the force's reach plus this.
const SKIN: Real = 1.5;

/// Per agent, the walls near where it was (a Verlet list: walls do not move, so a list
/// stays complete until its agent has moved [`SKIN`]), in ascending wall order.
#[derive(Debug, Clone, Default)]
pub(crate) struct NearLists {
    anchors: Vec<Vec2>,
    lists: Vec<Candidates>,
    query: GridScratch,
}

impl NearLists {
    fn fit(&mut self, n: usize) {
        if self.anchors.len() != n {
            self.anchors = vec![Vec2::splat(Real::NAN); n];
            self.lists = vec![Candidates::default(); n];
        }
    }

    /// Agent `i`'s list, made again at `p` when it has moved too far (or never had one).
    fn for_agent(
        &mut self,
        i: usize,
        p: Vec2,
        reach: Real,
        walls: &[Wall],
        grid: &SegmentGrid,
    ) -> &mut Candidates {
        let anchor = self.anchors[i];
        // A NaN anchor (no list yet) is never near: it rebuilds.
        let near = (p - anchor).length_squared() <= SKIN * SKIN;
        if !near {
            let wide = reach + SKIN;
            grid.near_point_ascending(p, wide, &mut self.query);
            let list = &mut self.lists[i];
            list.clear();
            for wall in self.query.out.iter().map(|&w| &walls[w as usize]) {
                let s = &wall.segment;
                if distance_point_segment(p, s.start, s.end) < wide {
                    list.push(s.start, s.end - s.start, wall.inv_len_sq);
                }
            }
            list.pad();
            self.anchors[i] = p;
        }
        &mut self.lists[i]
    }
}
