//! The authors' pedestrian update (`humans.dynamics = "socialgroupnav"`): the preferred
//! velocity every agent is restarted from, each environment step.

use crate::Vec2;

/// SocialGroupNav's preferred velocity: the vector to the goal, scaled to unit length when
/// it is longer than 1 m (so agents slow down inside the last metre).
///
/// The length is numpy's `linalg.norm` of a 2-vector, `sqrt(dot(d, d))`, whose BLAS `ddot`
/// is `fma(y, y, x·x)`; with it the golden rollouts match PySocialForce to the last bit.
#[inline]
pub fn preferred_velocity(position: Vec2, goal: Vec2) -> Vec2 {
    let d = Vec2::new(goal.x - position.x, goal.y - position.y);
    let speed = d.y.mul_add(d.y, d.x * d.x).sqrt();
    if speed > 1.0 {
        Vec2::new(d.x / speed, d.y / speed)
    } else {
        d
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn unit_far_away_raw_inside_one_metre() {
        let v = preferred_velocity(Vec2::new(1.0, 1.0), Vec2::new(4.0, 5.0));
        assert!((v - Vec2::new(0.6, 0.8)).length() < 1e-15);
        let v = preferred_velocity(Vec2::new(1.0, 1.0), Vec2::new(1.3, 0.6));
        assert_eq!(v, Vec2::new(1.3 - 1.0, 0.6 - 1.0));
        assert_eq!(preferred_velocity(Vec2::ONE, Vec2::ONE), Vec2::ZERO);
    }
}
