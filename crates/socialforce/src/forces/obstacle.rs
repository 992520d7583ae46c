//! The obstacle force: exponential repulsion from every wall sample point in range
//! (PySocialForce's), or from the nearest point of every wall segment in range (the
//! corrected profile's, Helbing & Molnár's border force on exact segment distances).

use crowd_geom::{SegmentGrid, distance_point_segment};

use crate::config::ObstacleForceConfig;
use crate::forces::normalize_with;
use crate::forces::wall_cells::WallCells;
use crate::numerics::chunked;
use crate::numerics::obstacle_lanes::{self, Params};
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
/// segment is pushed along its normal. The candidates come from `cells`, built for
/// [`segment_reach`].
pub(crate) fn obstacle_segments(
    positions: &[Vec2],
    cells: &WallCells,
    agent_radius: Real,
    cfg: &ObstacleForceConfig,
    out: &mut [Vec2],
) {
    let params = Params {
        radius: agent_radius,
        reach: segment_reach(agent_radius, cfg),
        sigma: cfg.sigma,
    };
    chunked(out, |first, out| {
        let positions = &positions[first..first + out.len()];
        let run_of = |p: Vec2| cells.run(p);
        obstacle_lanes::sum_all(
            &params,
            positions,
            cells.segments(),
            run_of,
            cfg.factor,
            out,
        );
    });
}

/// Centre distance below which a segment counts in the corrected profile: `δ < cutoff` ⇔
/// `d < cutoff + r`, with `cutoff = threshold + r`.
pub(crate) fn segment_reach(agent_radius: Real, cfg: &ObstacleForceConfig) -> Real {
    let cutoff = cfg.threshold + agent_radius;
    (cutoff + agent_radius).max(0.0)
}
