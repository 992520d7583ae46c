//! Every metric on a hand-built trajectory whose answers are worked out by hand.

use crowdnav::{Outcome, StepRecord, Vec2};
use eval::metrics::metric;
use eval::{Metric, Trial};

/// Four steps of 0.25 s: the robot walks up at 1 m/s from (0, −4); two pedestrians, one
/// walking straight at its goal (angle 0°), one walking across (90°); groups [0, 1] and [2].
fn trial(outcome: Outcome) -> Trial {
    let steps = (1..=4)
        .map(|k| {
            let robot = Vec2::new(0.0, -4.0 + 0.25 * k as f64);
            StepRecord {
                time: 0.25 * k as f64,
                robot_position: robot,
                robot_velocity: Vec2::new(0.0, 1.0),
                human_positions: vec![
                    Vec2::new(-1.0, 0.0),
                    Vec2::new(1.0, 0.0),
                    Vec2::new(5.0, 5.0),
                ],
                human_velocities: vec![Vec2::new(1.0, 0.0), Vec2::new(0.0, 2.0), Vec2::ZERO],
                human_goals: vec![
                    Vec2::new(3.0, 0.0),
                    Vec2::new(3.0, 0.0),
                    Vec2::new(5.0, 5.0),
                ],
                social_from_humans: vec![Vec2::new(3.0, 0.0), Vec2::ZERO, Vec2::ZERO],
                social_from_robot: vec![Vec2::new(0.0, 4.0), Vec2::new(0.0, 1.5), Vec2::ZERO],
                robot_social_force: Vec2::new(0.6, 0.8) * k as f64,
                // Gaps (minus 0.6 m of radii): 0.1, 0.5, 3 m in step 1; then 0.3, 0.1, 3 …
                human_distances: if k % 2 == 1 {
                    vec![0.7, 1.1, 3.6]
                } else {
                    vec![0.9, 0.7, 3.6]
                },
                group_distances: vec![1.0, 2.0],
                discomfort_events: 1,
                group_entries: vec![k == 3, false],
                ..StepRecord::default()
            }
        })
        .collect();
    Trial {
        policy: "hand".into(),
        setting: "single/3".into(),
        trial: 0,
        groups: vec![vec![0, 1], vec![2]],
        human_starts: vec![Vec2::ZERO; 3],
        human_start_velocities: vec![Vec2::ZERO; 3],
        human_goals: vec![
            Vec2::new(3.0, 0.0),
            Vec2::new(3.0, 0.0),
            Vec2::new(5.0, 5.0),
        ],
        robot_start: Vec2::new(0.0, -4.0),
        robot_goal: Vec2::new(0.0, 4.0),
        robot_start_velocity: Vec2::ZERO,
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

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() < 1e-12
}

#[test]
fn outcome_metrics() {
    let t = trial(Outcome::Success);
    assert_eq!(
        (
            metric(&t, Metric::Success),
            metric(&t, Metric::Collision),
            metric(&t, Metric::Timeout)
        ),
        (1.0, 0.0, 0.0)
    );
    assert!(close(metric(&t, Metric::TimeToGoal), 1.0));
    let t = trial(Outcome::Collision);
    assert_eq!(metric(&t, Metric::Collision), 1.0);
    assert!(
        metric(&t, Metric::TimeToGoal).is_nan(),
        "time to goal only counts successes"
    );
}

#[test]
fn motion_metrics() {
    let t = trial(Outcome::Success);
    assert!(close(metric(&t, Metric::RobotVelocity), 1.0));
    // Speeds 1, 2 and 0 at every step.
    assert!(close(metric(&t, Metric::PedestrianVelocity), 1.0));
    // 0° and 90°; the third pedestrian stands on its goal and is left out.
    assert!(close(metric(&t, Metric::PedestrianAngle), 45.0));
    assert!(close(metric(&t, Metric::PathLength), 1.0));
    // Velocities 0, 1, 1, 1, 1 (m/s up): accelerations 4, 0, 0, 0; jerks −16, 0, 0.
    assert!(close(metric(&t, Metric::Jerk), 16.0 / 3.0));
}

#[test]
fn social_metrics() {
    let t = trial(Outcome::Success);
    // Group 0 entered (at step 3), counted once; group 1 never.
    assert_eq!(metric(&t, Metric::GroupIntersections), 1.0);
    // Gaps below 0.2 m: one pedestrian per step (0.1 m, then 0.1 m for the other one).
    assert_eq!(metric(&t, Metric::IndividualDiscomfort), 4.0);
    assert!(close(metric(&t, Metric::DiscomfortFrequency), 1.0));
    assert!(close(metric(&t, Metric::MinSeparation), 0.1));
    // |(3, 4)| = 5, |(0, 1.5)| = 1.5, 0: mean 6.5 / 3.
    assert!(close(metric(&t, Metric::PedestrianSocialForce), 6.5 / 3.0));
    // |k·(0.6, 0.8)| = k for k = 1..4: mean 2.5.
    assert!(close(metric(&t, Metric::RobotSocialForce), 2.5));
    assert_eq!(metric(&t, Metric::Groups), 2.0);
}
