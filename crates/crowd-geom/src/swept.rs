//! Closest approach of two discs moving at constant velocity over one time step: CrowdNav's
//! collision test.

use crate::{Real, Vec2, distance_point_segment};

/// Smallest distance between two points that move linearly from `a0` to `a1` and from `b0` to
/// `b1` over the same time interval.
///
/// This is CrowdNav's test: the relative position sweeps the segment from `b0 − a0` to
/// `b1 − a1`, and its distance to the origin is the closest approach.
pub fn min_distance_moving_points(a0: Vec2, a1: Vec2, b0: Vec2, b1: Vec2) -> Real {
    distance_point_segment(Vec2::ZERO, b0 - a0, b1 - a1)
}

/// Smallest boundary-to-boundary gap of two discs during one step of length `dt` seconds.
///
/// Disc A starts at `pos_a` with velocity `vel_a` and radius `radius_a`; likewise B.
/// The result is the closest centre distance minus both radii: negative means they overlap
/// at some instant of the step (CrowdNav counts that as a collision).
pub fn closest_approach_discs(
    pos_a: Vec2,
    vel_a: Vec2,
    radius_a: Real,
    pos_b: Vec2,
    vel_b: Vec2,
    radius_b: Real,
    dt: Real,
) -> Real {
    let start = pos_b - pos_a;
    let end = start + (vel_b - vel_a) * dt;
    distance_point_segment(Vec2::ZERO, start, end) - radius_a - radius_b
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn discs_that_pass_through_each_other_within_the_step_collide() {
        // Head-on at 1 m/s each, 1.9 m apart: start and end are both far, middle overlaps.
        let gap = closest_approach_discs(
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            0.3,
            Vec2::new(1.9, 0.0),
            Vec2::new(-1.0, 0.0),
            0.3,
            1.9,
        );
        assert!((gap - (-0.6)).abs() < 1e-12, "{gap}");
    }

    #[test]
    fn parallel_motion_keeps_the_gap() {
        let gap = closest_approach_discs(
            Vec2::new(0.0, 0.0),
            Vec2::new(1.0, 0.0),
            0.3,
            Vec2::new(0.0, 2.0),
            Vec2::new(1.0, 0.0),
            0.2,
            0.25,
        );
        assert!((gap - 1.5).abs() < 1e-12);
    }

    #[test]
    fn closest_approach_in_the_middle_of_the_step() {
        // B passes A at 1 m lateral offset exactly halfway through the step.
        let d = min_distance_moving_points(
            Vec2::ZERO,
            Vec2::ZERO,
            Vec2::new(-1.0, 1.0),
            Vec2::new(1.0, 1.0),
        );
        assert!((d - 1.0).abs() < 1e-12);
    }
}
