//! The field's standard metrics (Francis et al. 2023, SocNavBench, SPL) on a hand-built
//! trial whose answers are worked out by hand in the comments.

use crowdnav::{Outcome, StepRecord, Vec2};
use eval::metrics::{metric, time_to_collision};
use eval::{Metric, Trial};

/// Five steps of 0.25 s from (0, 0) towards the goal (0, 3) (success radius 0.6): up, up,
/// right, stand, up. One pedestrian starts at (3, 0.5) walking at (−1, 0). The robot is in
/// the one group's space at steps 2, 3 and 5.
fn turning(outcome: Outcome) -> Trial {
    let v = [
        Vec2::new(0.0, 1.0),
        Vec2::new(0.0, 1.0),
        Vec2::new(1.0, 0.0),
        Vec2::ZERO,
        Vec2::new(0.0, 1.0),
    ];
    let mut robot = Vec2::ZERO;
    let steps = (0..5)
        .map(|k| {
            robot += v[k] * 0.25;
            let ped = Vec2::new(3.0 - 0.25 * (k + 1) as f64, 0.5);
            StepRecord {
                time: 0.25 * (k + 1) as f64,
                robot_position: robot,
                robot_velocity: v[k],
                human_positions: vec![ped],
                human_velocities: vec![Vec2::new(-1.0, 0.0)],
                human_distances: vec![(ped - robot).length()],
                group_entries: vec![[false, true, true, false, true][k]],
                ..StepRecord::default()
            }
        })
        .collect();
    Trial {
        policy: "hand".into(),
        setting: "single/1".into(),
        trial: 0,
        groups: vec![vec![0]],
        human_starts: vec![Vec2::new(3.0, 0.5)],
        human_start_velocities: vec![Vec2::new(-1.0, 0.0)],
        human_goals: vec![Vec2::new(-5.0, 0.5)],
        robot_start: Vec2::ZERO,
        robot_start_velocity: Vec2::ZERO,
        robot_goal: Vec2::new(0.0, 3.0),
        time_step: 0.25,
        goal_radius: 0.6,
        robot_radius: 0.3,
        human_radius: 0.3,
        human_stop_distance: 0.5,
        walls: Vec::new(),
        steps,
        attention: Vec::new(),
        wall_attention: Vec::new(),
        actions: Vec::new(),
        logits: Vec::new(),
        action_values: Vec::new(),
        outcome,
    }
}

fn assert_close(got: f64, want: f64, what: &str) {
    assert!((got - want).abs() < 1e-9, "{what}: {got} vs {want}");
}

#[test]
fn path_efficiency() {
    let t = turning(Outcome::Success);
    // Path 4 × 0.25 = 1 m; the goal region is 3 − 0.6 = 2.4 m away.
    assert_close(metric(&t, Metric::Spl), 2.4 / 2.4, "SPL");
    assert_close(metric(&t, Metric::PathLengthRatio), 1.0 / 2.4, "ratio");
    // Heading: up → right (π/2), then right → up after the stop (π/2).
    assert_close(
        metric(&t, Metric::HeadingChange),
        std::f64::consts::PI,
        "heading",
    );
    assert_close(
        metric(&t, Metric::PathIrregularity),
        std::f64::consts::PI,
        "irregularity",
    );
    assert_close(metric(&t, Metric::TimeNotMoving), 0.25, "not moving");
    assert_close(metric(&t, Metric::FailureToProgress), 0.0, "progress");
    // Not a success: SPL 0, no ratio.
    let failed = turning(Outcome::Timeout);
    assert_eq!(metric(&failed, Metric::Spl), 0.0);
    assert!(metric(&failed, Metric::PathLengthRatio).is_nan());
    // Standing still for 6 s (24 steps > the 5 s window): a failure to progress.
    let mut stuck = turning(Outcome::Timeout);
    stuck.steps = (1..=24)
        .map(|k| StepRecord {
            time: 0.25 * k as f64,
            human_distances: vec![5.0],
            group_entries: vec![false],
            ..StepRecord::default()
        })
        .collect();
    assert_close(metric(&stuck, Metric::FailureToProgress), 1.0, "stuck");
    assert_close(
        metric(&stuck, Metric::TimeNotMoving),
        6.0,
        "stuck not moving",
    );
    assert!(metric(&stuck, Metric::PathIrregularity).is_nan());
}

#[test]
fn motion_quality() {
    let t = turning(Outcome::Success);
    // Accelerations from rest: |(0,4)| 4, 0, |(4,−4)| 4√2, |(−4,0)| 4, |(0,4)| 4.
    let s2 = 2f64.sqrt();
    assert_close(
        metric(&t, Metric::AccelerationMean),
        (12.0 + 4.0 * s2) / 5.0,
        "mean accel",
    );
    assert_close(metric(&t, Metric::AccelerationMax), 4.0 * s2, "max accel");
    // Jerks: 16, 16√2, |(−32, 16)| = √1280, 16√2.
    assert_close(metric(&t, Metric::JerkMax), 1280f64.sqrt(), "max jerk");
}

#[test]
fn safety_and_comfort() {
    let t = turning(Outcome::Success);
    // At step 3 the robot (0.25, 0.5) moves right at 1 m/s, the pedestrian (2.25, 0.5)
    // left at 1 m/s: 2 m apart closing at 2 m/s, contact at 0.6 m: 0.7 s. At time 0 it is
    // 2.668 s; at steps 1, 2 and 5 they miss; at step 4 (robot standing) 1.15 s.
    assert_close(metric(&t, Metric::MinTimeToCollision), 0.7, "TTC");
    // Closest centres at step 5: (1.75, 0.5) − (0.25, 0.75).
    assert_close(
        metric(&t, Metric::MinDistance),
        2.3125f64.sqrt(),
        "min distance",
    );
    // Gaps 2.16, 1.9, 1.4, 1.15, 0.92 m: none intimate, two personal, all social.
    assert_close(metric(&t, Metric::IntimateSpace), 0.0, "intimate");
    assert_close(metric(&t, Metric::PersonalSpace), 0.4, "personal");
    assert_close(metric(&t, Metric::SocialSpace), 1.0, "social");
    assert_close(
        metric(&t, Metric::PersonalSpaceCompliance),
        1.0,
        "compliance",
    );
    // Time to collision by hand: head-on at 2 m/s from 2 m, overlapping, diverging.
    assert_close(
        time_to_collision(Vec2::new(2.0, 0.0), Vec2::new(-2.0, 0.0), 0.6),
        0.7,
        "head-on",
    );
    assert_eq!(
        time_to_collision(Vec2::new(0.5, 0.0), Vec2::new(1.0, 0.0), 0.6),
        0.0
    );
    assert!(time_to_collision(Vec2::new(2.0, 0.0), Vec2::new(1.0, 0.0), 0.6).is_infinite());
}

#[test]
fn groups_and_collisions() {
    let t = turning(Outcome::Success);
    assert_close(metric(&t, Metric::GroupSpaceShare), 0.6, "group share");
    assert_close(metric(&t, Metric::GroupSpaceLongest), 0.5, "longest stay");
    assert_eq!(metric(&t, Metric::CollisionPedestrian), 0.0);
    let hit = turning(Outcome::Collision);
    assert_eq!(metric(&hit, Metric::CollisionPedestrian), 1.0);
    assert_eq!(metric(&hit, Metric::CollisionWall), 0.0);
    assert_eq!(metric(&hit, Metric::Collision), 1.0);
}
