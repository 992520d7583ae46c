//! The paper's metrics (section V.B), computed per trial from its records; each is defined
//! once in `docs/metrics.md`.

use serde::Serialize;

use crate::{Real, Trial};
use crowdnav::{Outcome, Vec2};

/// Every metric, in Table I's column order, then the extra ones.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum Metric {
    /// 1 if the robot reached its goal.
    Success,
    /// 1 if it collided.
    Collision,
    /// 1 if time ran out.
    Timeout,
    /// Episode time of a successful trial (s); excluded (NaN) otherwise.
    TimeToGoal,
    /// Mean robot speed over the steps (m/s).
    RobotVelocity,
    /// Mean pedestrian speed over steps and pedestrians (m/s).
    PedestrianVelocity,
    /// Mean angle between a moving, not yet arrived pedestrian's velocity and the direction
    /// to its goal (degrees).
    PedestrianAngle,
    /// Groups whose space the robot entered (each group once per trial).
    GroupIntersections,
    /// (step, pedestrian) pairs with a boundary gap below 0.2 m.
    IndividualDiscomfort,
    /// Mean magnitude of the social force on a pedestrian from the other pedestrians and the
    /// robot (m/s²).
    PedestrianSocialForce,
    /// Mean magnitude of the social force the pedestrians exert on the robot (m/s²).
    RobotSocialForce,
    /// Groups in the scene, individuals included.
    Groups,
    /// Share of steps with some pedestrian within a 0.2 m gap (CrowdNav's discomfort
    /// frequency).
    DiscomfortFrequency,
    /// Smallest boundary gap to any pedestrian over the trial (m).
    MinSeparation,
    /// Length of the robot's path (m).
    PathLength,
    /// Mean magnitude of the robot's jerk (m/s³).
    Jerk,
}

/// Whether a larger value of a metric is better, worse, or neither (for bolding the best).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Better {
    /// Larger is better.
    Higher,
    /// Smaller is better.
    Lower,
    /// No order (e.g. the number of groups).
    Neither,
}

impl Metric {
    /// Every metric.
    pub const ALL: [Metric; 16] = [
        Metric::Success,
        Metric::Collision,
        Metric::Timeout,
        Metric::TimeToGoal,
        Metric::RobotVelocity,
        Metric::PedestrianVelocity,
        Metric::PedestrianAngle,
        Metric::GroupIntersections,
        Metric::IndividualDiscomfort,
        Metric::PedestrianSocialForce,
        Metric::RobotSocialForce,
        Metric::Groups,
        Metric::DiscomfortFrequency,
        Metric::MinSeparation,
        Metric::PathLength,
        Metric::Jerk,
    ];

    /// The key in `results.json`, e.g. `eval/success`.
    pub fn key(self) -> &'static str {
        match self {
            Metric::Success => "eval/success",
            Metric::Collision => "eval/collision",
            Metric::Timeout => "eval/timeout",
            Metric::TimeToGoal => "eval/time_to_goal_s",
            Metric::RobotVelocity => "eval/robot_velocity_mps",
            Metric::PedestrianVelocity => "eval/pedestrian_velocity_mps",
            Metric::PedestrianAngle => "eval/pedestrian_angle_deg",
            Metric::GroupIntersections => "eval/group_intersections",
            Metric::IndividualDiscomfort => "eval/individual_discomfort",
            Metric::PedestrianSocialForce => "eval/pedestrian_social_force",
            Metric::RobotSocialForce => "eval/robot_social_force",
            Metric::Groups => "eval/groups",
            Metric::DiscomfortFrequency => "eval/discomfort_frequency",
            Metric::MinSeparation => "eval/min_separation_m",
            Metric::PathLength => "eval/path_length_m",
            Metric::Jerk => "eval/jerk_mps3",
        }
    }

    /// Which direction is better.
    pub fn better(self) -> Better {
        match self {
            Metric::Success
            | Metric::RobotVelocity
            | Metric::PedestrianVelocity
            | Metric::MinSeparation => Better::Higher,
            Metric::Groups => Better::Neither,
            _ => Better::Lower,
        }
    }

    /// Whether Table I reports the sum over trials (counts) rather than the mean.
    pub fn is_count(self) -> bool {
        matches!(
            self,
            Metric::Success | Metric::Collision | Metric::Timeout | Metric::GroupIntersections
        )
    }
}

/// Every metric of one trial, in [`Metric::ALL`] order.
pub fn trial_metrics(trial: &Trial) -> Vec<(Metric, Real)> {
    Metric::ALL
        .iter()
        .map(|m| (*m, metric(trial, *m)))
        .collect()
}

/// One metric of one trial.
pub fn metric(trial: &Trial, m: Metric) -> Real {
    let steps = &trial.steps;
    let n_steps = steps.len().max(1) as Real;
    let gap = |d: Real| d - trial.robot_radius - trial.human_radius;
    match m {
        Metric::Success => (trial.outcome == Outcome::Success) as u8 as Real,
        Metric::Collision => (trial.outcome == Outcome::Collision) as u8 as Real,
        Metric::Timeout => (trial.outcome == Outcome::Timeout) as u8 as Real,
        Metric::TimeToGoal => {
            if trial.outcome == Outcome::Success {
                trial.duration()
            } else {
                Real::NAN
            }
        }
        Metric::RobotVelocity => {
            steps
                .iter()
                .map(|s| s.robot_velocity.length())
                .sum::<Real>()
                / n_steps
        }
        Metric::PedestrianVelocity => mean_over(
            steps
                .iter()
                .flat_map(|s| s.human_velocities.iter().map(|v| v.length())),
        ),
        Metric::PedestrianAngle => mean_over(steps.iter().flat_map(|s| {
            s.human_velocities
                .iter()
                .zip(&s.human_positions)
                .zip(&trial.human_goals)
                .filter_map(|((v, p), g)| {
                    let to_goal = *g - *p;
                    let (speed, dist) = (v.length(), to_goal.length());
                    if speed < 1e-6 || dist < trial.human_stop_distance {
                        return None;
                    }
                    Some(
                        (v.dot(to_goal) / (speed * dist))
                            .clamp(-1.0, 1.0)
                            .acos()
                            .to_degrees(),
                    )
                })
        })),
        Metric::GroupIntersections => {
            let n_groups = steps.first().map_or(0, |s| s.group_entries.len());
            (0..n_groups)
                .filter(|&g| steps.iter().any(|s| s.group_entries[g]))
                .count() as Real
        }
        Metric::IndividualDiscomfort => steps
            .iter()
            .map(|s| s.human_distances.iter().filter(|d| gap(**d) < 0.2).count())
            .sum::<usize>() as Real,
        Metric::PedestrianSocialForce => mean_over(steps.iter().flat_map(|s| {
            s.social_from_humans
                .iter()
                .zip(&s.social_from_robot)
                .map(|(a, b)| (*a + *b).length())
        })),
        Metric::RobotSocialForce => {
            steps
                .iter()
                .map(|s| s.robot_social_force.length())
                .sum::<Real>()
                / n_steps
        }
        Metric::Groups => trial.groups.len() as Real,
        Metric::DiscomfortFrequency => {
            steps
                .iter()
                .filter(|s| s.human_distances.iter().any(|d| gap(*d) < 0.2))
                .count() as Real
                / n_steps
        }
        Metric::MinSeparation => steps
            .iter()
            .flat_map(|s| s.human_distances.iter().map(|d| gap(*d)))
            .fold(Real::INFINITY, Real::min),
        Metric::PathLength => {
            let mut prev = trial.robot_start;
            let mut total = 0.0;
            for s in steps {
                total += (s.robot_position - prev).length();
                prev = s.robot_position;
            }
            total
        }
        Metric::Jerk => {
            let dt = trial.time_step;
            let velocities: Vec<Vec2> = std::iter::once(Vec2::ZERO)
                .chain(steps.iter().map(|s| s.robot_velocity))
                .collect();
            let accel: Vec<Vec2> = velocities.windows(2).map(|w| (w[1] - w[0]) / dt).collect();
            mean_over(accel.windows(2).map(|w| ((w[1] - w[0]) / dt).length()))
        }
    }
}

fn mean_over(xs: impl Iterator<Item = Real>) -> Real {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { Real::NAN } else { sum / n as Real }
}
