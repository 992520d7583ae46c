//! The desired force: relaxation towards the desired velocity along the goal direction.

use crate::config::DesiredForceConfig;
use crate::{Real, Vec2};

/// Writes `factor · (ê·desired_speed − v) / τ` per agent, or `factor · (−v) / τ` within
/// `goal_threshold` of the goal.
///
/// `goal_dir` holds each agent's `(ê, D)` = normalize(goal − position).
/// The operation order is PySocialForce's, so both profiles share this function; they differ
/// only in the desired speed they pass.
pub(crate) fn desired(
    velocities: &[Vec2],
    goal_dir: &[(Vec2, Real)],
    desired_speed: &[Real],
    cfg: &DesiredForceConfig,
    out: &mut [Vec2],
) {
    for (((f, v), (e, dist)), speed) in out
        .iter_mut()
        .zip(velocities)
        .zip(goal_dir)
        .zip(desired_speed)
    {
        let raw = if *dist > cfg.goal_threshold {
            Vec2::new(e.x * speed - v.x, e.y * speed - v.y)
        } else {
            Vec2::new(-v.x, -v.y)
        };
        *f = Vec2::new(
            raw.x / cfg.relaxation_time * cfg.factor,
            raw.y / cfg.relaxation_time * cfg.factor,
        );
    }
}
