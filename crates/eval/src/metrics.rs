//! The paper's metrics (section V.B), computed per trial from its records; each is defined
//! once in `docs/metrics.md`.

use serde::Serialize;

use crate::{Real, Trial};
use crowdnav::{Hit, Outcome, StepRecord, Vec2};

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
    /// Success weighted by path length (SPL): success × ℓ / max(p, ℓ).
    Spl,
    /// Path length over the straight-line distance to the goal region (successful trials).
    PathLengthRatio,
    /// Total heading change per metre of path (rad/m, SocNavBench's path irregularity).
    PathIrregularity,
    /// Time with the robot slower than 0.05 m/s (s).
    TimeNotMoving,
    /// 1 if some 5 s window brought the robot less than 0.1 m closer to its goal.
    FailureToProgress,
    /// Mean magnitude of the robot's acceleration (m/s²).
    AccelerationMean,
    /// Largest magnitude of the robot's acceleration (m/s²).
    AccelerationMax,
    /// Largest magnitude of the robot's jerk (m/s³).
    JerkMax,
    /// Total heading change of the robot's velocity (rad).
    HeadingChange,
    /// Smallest time to collision with a pedestrian, both moving at constant velocity (s);
    /// excluded (NaN) when no pedestrian is ever on a collision course.
    MinTimeToCollision,
    /// Smallest distance between the robot's centre and a pedestrian's (m).
    MinDistance,
    /// Share of steps with some pedestrian in the robot's intimate space (gap < 0.45 m).
    IntimateSpace,
    /// Share of steps with some pedestrian in its personal space (gap < 1.2 m).
    PersonalSpace,
    /// Share of steps with some pedestrian in its social space (gap < 3.6 m).
    SocialSpace,
    /// Share of steps with no pedestrian within a 0.5 m gap.
    PersonalSpaceCompliance,
    /// Share of steps with the robot inside some group's space.
    GroupSpaceShare,
    /// Longest stay inside groups' space (s).
    GroupSpaceLongest,
    /// 1 if the robot collided with a pedestrian.
    CollisionPedestrian,
    /// 1 if it collided with a wall.
    CollisionWall,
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
    pub const ALL: [Metric; 35] = [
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
        Metric::Spl,
        Metric::PathLengthRatio,
        Metric::PathIrregularity,
        Metric::TimeNotMoving,
        Metric::FailureToProgress,
        Metric::AccelerationMean,
        Metric::AccelerationMax,
        Metric::JerkMax,
        Metric::HeadingChange,
        Metric::MinTimeToCollision,
        Metric::MinDistance,
        Metric::IntimateSpace,
        Metric::PersonalSpace,
        Metric::SocialSpace,
        Metric::PersonalSpaceCompliance,
        Metric::GroupSpaceShare,
        Metric::GroupSpaceLongest,
        Metric::CollisionPedestrian,
        Metric::CollisionWall,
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
            Metric::Spl => "eval/spl",
            Metric::PathLengthRatio => "eval/path_length_ratio",
            Metric::PathIrregularity => "eval/path_irregularity_rad_per_m",
            Metric::TimeNotMoving => "eval/time_not_moving_s",
            Metric::FailureToProgress => "eval/failure_to_progress",
            Metric::AccelerationMean => "eval/acceleration_mean_mps2",
            Metric::AccelerationMax => "eval/acceleration_max_mps2",
            Metric::JerkMax => "eval/jerk_max_mps3",
            Metric::HeadingChange => "eval/heading_change_rad",
            Metric::MinTimeToCollision => "eval/min_time_to_collision_s",
            Metric::MinDistance => "eval/min_distance_m",
            Metric::IntimateSpace => "eval/intimate_space_share",
            Metric::PersonalSpace => "eval/personal_space_share",
            Metric::SocialSpace => "eval/social_space_share",
            Metric::PersonalSpaceCompliance => "eval/personal_space_compliance",
            Metric::GroupSpaceShare => "eval/group_space_share",
            Metric::GroupSpaceLongest => "eval/group_space_longest_s",
            Metric::CollisionPedestrian => "eval/collision_pedestrian",
            Metric::CollisionWall => "eval/collision_wall",
        }
    }

    /// Which direction is better.
    pub fn better(self) -> Better {
        match self {
            Metric::Success
            | Metric::RobotVelocity
            | Metric::PedestrianVelocity
            | Metric::MinSeparation
            | Metric::Spl
            | Metric::MinTimeToCollision
            | Metric::MinDistance
            | Metric::PersonalSpaceCompliance => Better::Higher,
            Metric::Groups => Better::Neither,
            _ => Better::Lower,
        }
    }

    /// Whether Table I reports the sum over trials (counts) rather than the mean.
    pub fn is_count(self) -> bool {
        matches!(
            self,
            Metric::Success
                | Metric::Collision
                | Metric::Timeout
                | Metric::GroupIntersections
                | Metric::FailureToProgress
                | Metric::CollisionPedestrian
                | Metric::CollisionWall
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
    compute(m)(trial)
}

/// The function that computes a metric: one per metric, below.
fn compute(m: Metric) -> fn(&Trial) -> Real {
    match m {
        Metric::Success => success,
        Metric::Collision => collision,
        Metric::Timeout => timeout,
        Metric::TimeToGoal => time_to_goal,
        Metric::RobotVelocity => robot_velocity,
        Metric::PedestrianVelocity => pedestrian_velocity,
        Metric::PedestrianAngle => pedestrian_angle,
        Metric::GroupIntersections => group_intersections,
        Metric::IndividualDiscomfort => individual_discomfort,
        Metric::PedestrianSocialForce => pedestrian_social_force,
        Metric::RobotSocialForce => robot_social_force,
        Metric::Groups => groups,
        Metric::DiscomfortFrequency => discomfort_frequency,
        Metric::MinSeparation => min_separation,
        Metric::PathLength => path_length,
        Metric::Jerk => jerk,
        Metric::Spl => spl,
        Metric::PathLengthRatio => path_length_ratio,
        Metric::PathIrregularity => path_irregularity,
        Metric::TimeNotMoving => time_not_moving,
        Metric::FailureToProgress => failure_to_progress,
        Metric::AccelerationMean => |t| mean_over(accelerations(t).iter().map(|a| a.length())),
        Metric::AccelerationMax => |t| max_over(accelerations(t).iter().map(|a| a.length())),
        Metric::JerkMax => |t| max_over(jerks(t).iter().map(|j| j.length())),
        Metric::HeadingChange => heading_change,
        Metric::MinTimeToCollision => min_time_to_collision,
        Metric::MinDistance => min_distance,
        Metric::IntimateSpace => |t| share_within(t, INTIMATE),
        Metric::PersonalSpace => |t| share_within(t, PERSONAL),
        Metric::SocialSpace => |t| share_within(t, SOCIAL),
        Metric::PersonalSpaceCompliance => |t| 1.0 - share_within(t, COMPLIANCE),
        Metric::GroupSpaceShare => group_space_share,
        Metric::GroupSpaceLongest => group_space_longest,
        Metric::CollisionPedestrian => collision_pedestrian,
        Metric::CollisionWall => collision_wall,
    }
}

fn is(trial: &Trial, outcome: Outcome) -> Real {
    (trial.outcome == outcome) as u8 as Real
}

fn success(t: &Trial) -> Real {
    is(t, Outcome::Success)
}

fn collision(t: &Trial) -> Real {
    is(t, Outcome::Collision)
}

/// What the robot hit, if the trial ended in a collision (records before walls existed
/// carry no `hit`: their collisions are all with pedestrians).
fn hit(t: &Trial) -> Option<Hit> {
    if t.outcome != Outcome::Collision {
        return None;
    }
    Some(
        t.steps
            .last()
            .and_then(|s| s.hit)
            .unwrap_or(Hit::Pedestrian(0)),
    )
}

fn collision_pedestrian(t: &Trial) -> Real {
    matches!(hit(t), Some(Hit::Pedestrian(_))) as u8 as Real
}

fn collision_wall(t: &Trial) -> Real {
    matches!(hit(t), Some(Hit::Wall(_))) as u8 as Real
}

/// Whether pedestrian `i` is in the scene at step `s` (a scripted scene's late starts and
/// empty slots are not; they count for nothing).
fn present(s: &StepRecord, i: usize) -> bool {
    s.human_active.get(i).copied().unwrap_or(true)
}

fn timeout(t: &Trial) -> Real {
    is(t, Outcome::Timeout)
}

/// The number of steps, at least 1 (the denominator of every per-step mean and share).
fn n_steps(trial: &Trial) -> Real {
    trial.steps.len().max(1) as Real
}

/// A pedestrian's boundary gap to the robot from their centres' distance.
fn gap(trial: &Trial, d: Real) -> Real {
    d - trial.robot_radius - trial.human_radius
}

fn time_to_goal(trial: &Trial) -> Real {
    if trial.outcome == Outcome::Success {
        trial.duration()
    } else {
        Real::NAN
    }
}

fn robot_velocity(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .map(|s| s.robot_velocity.length())
        .sum::<Real>()
        / n_steps(trial)
}

fn pedestrian_velocity(trial: &Trial) -> Real {
    mean_over(trial.steps.iter().flat_map(|s| {
        s.human_velocities
            .iter()
            .enumerate()
            .filter(|(i, _)| present(s, *i))
            .map(|(_, v)| v.length())
    }))
}

fn pedestrian_angle(trial: &Trial) -> Real {
    mean_over(trial.steps.iter().flat_map(|s| {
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
    }))
}

fn group_intersections(trial: &Trial) -> Real {
    let steps = &trial.steps;
    let n_groups = steps.first().map_or(0, |s| s.group_entries.len());
    (0..n_groups)
        .filter(|&g| steps.iter().any(|s| s.group_entries[g]))
        .count() as Real
}

fn individual_discomfort(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .map(|s| {
            s.human_distances
                .iter()
                .filter(|d| gap(trial, **d) < 0.2)
                .count()
        })
        .sum::<usize>() as Real
}

fn pedestrian_social_force(trial: &Trial) -> Real {
    mean_over(trial.steps.iter().flat_map(|s| {
        s.social_from_humans
            .iter()
            .zip(&s.social_from_robot)
            .enumerate()
            .filter(|(i, _)| present(s, *i))
            .map(|(_, (a, b))| (*a + *b).length())
    }))
}

fn robot_social_force(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .map(|s| s.robot_social_force.length())
        .sum::<Real>()
        / n_steps(trial)
}

fn groups(trial: &Trial) -> Real {
    trial.groups.len() as Real
}

fn discomfort_frequency(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .filter(|s| s.human_distances.iter().any(|d| gap(trial, *d) < 0.2))
        .count() as Real
        / n_steps(trial)
}

fn min_separation(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .flat_map(|s| s.human_distances.iter().map(|d| gap(trial, *d)))
        .fold(Real::INFINITY, Real::min)
}

fn path_length(trial: &Trial) -> Real {
    let mut prev = trial.robot_start;
    let mut total = 0.0;
    for s in &trial.steps {
        total += (s.robot_position - prev).length();
        prev = s.robot_position;
    }
    total
}

fn jerk(trial: &Trial) -> Real {
    mean_over(jerks(trial).iter().map(|j| j.length()))
}

fn spl(trial: &Trial) -> Real {
    let l = straight_line(trial);
    let p = path_length(trial);
    if trial.outcome != Outcome::Success {
        0.0
    } else if l <= 0.0 {
        1.0
    } else {
        l / p.max(l)
    }
}

fn path_length_ratio(trial: &Trial) -> Real {
    let l = straight_line(trial);
    if trial.outcome == Outcome::Success && l > 0.0 {
        path_length(trial) / l
    } else {
        Real::NAN
    }
}

fn path_irregularity(trial: &Trial) -> Real {
    let p = path_length(trial);
    if p > 0.0 {
        heading_change(trial) / p
    } else {
        Real::NAN
    }
}

fn time_not_moving(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .filter(|s| s.robot_velocity.length() < NOT_MOVING)
        .count() as Real
        * trial.time_step
}

fn failure_to_progress(trial: &Trial) -> Real {
    let w = (PROGRESS_WINDOW / trial.time_step).round() as usize;
    let d: Vec<Real> = std::iter::once(trial.robot_start)
        .chain(trial.steps.iter().map(|s| s.robot_position))
        .map(|p| (trial.robot_goal - p).length())
        .collect();
    (d.len() > w && d.windows(w + 1).any(|x| x[0] - x[w] < MIN_PROGRESS)) as u8 as Real
}

fn heading_change(trial: &Trial) -> Real {
    let headings: Vec<Real> = trial
        .steps
        .iter()
        .filter(|s| s.robot_velocity.length() >= 1e-6)
        .map(|s| s.robot_velocity.y.atan2(s.robot_velocity.x))
        .collect();
    headings
        .windows(2)
        .map(|w| wrap_angle(w[1] - w[0]).abs())
        .sum()
}

fn min_time_to_collision(trial: &Trial) -> Real {
    let reach = trial.robot_radius + trial.human_radius;
    let start = trial
        .human_starts
        .iter()
        .zip(&trial.human_start_velocities)
        .map(|(p, v)| {
            time_to_collision(
                *p - trial.robot_start,
                *v - trial.robot_start_velocity,
                reach,
            )
        });
    let later = trial.steps.iter().flat_map(|s| {
        s.human_positions
            .iter()
            .zip(&s.human_velocities)
            .map(move |(p, v)| {
                time_to_collision(*p - s.robot_position, *v - s.robot_velocity, reach)
            })
    });
    let t = start.chain(later).fold(Real::INFINITY, Real::min);
    if t.is_finite() { t } else { Real::NAN }
}

fn min_distance(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .flat_map(|s| s.human_distances.iter().copied())
        .fold(Real::INFINITY, Real::min)
}

fn group_space_share(trial: &Trial) -> Real {
    trial
        .steps
        .iter()
        .filter(|s| s.group_entries.iter().any(|e| *e))
        .count() as Real
        / n_steps(trial)
}

fn group_space_longest(trial: &Trial) -> Real {
    let (mut run, mut longest) = (0usize, 0usize);
    for s in &trial.steps {
        run = if s.group_entries.iter().any(|e| *e) {
            run + 1
        } else {
            0
        };
        longest = longest.max(run);
    }
    longest as Real * trial.time_step
}

/// Below this speed the robot is not moving (m/s; Francis et al.'s "time not moving").
pub const NOT_MOVING: Real = 0.05;
/// The failure-to-progress window (s) and the progress it must make (m).
pub const PROGRESS_WINDOW: Real = 5.0;
/// See [`PROGRESS_WINDOW`].
pub const MIN_PROGRESS: Real = 0.1;
/// Hall's proxemic distances as boundary gaps (m): intimate, personal, social.
pub const INTIMATE: Real = 0.45;
/// See [`INTIMATE`].
pub const PERSONAL: Real = 1.2;
/// See [`INTIMATE`].
pub const SOCIAL: Real = 3.6;
/// The gap personal-space compliance asks for (m).
pub const COMPLIANCE: Real = 0.5;

/// The straight-line distance from the robot's start to its goal region (the disc of the
/// success radius around the goal).
fn straight_line(trial: &Trial) -> Real {
    ((trial.robot_goal - trial.robot_start).length() - trial.goal_radius).max(0.0)
}

/// The robot's accelerations by finite differences of its velocity per step, from its
/// initial velocity.
fn accelerations(trial: &Trial) -> Vec<Vec2> {
    differences(
        std::iter::once(trial.robot_start_velocity)
            .chain(trial.steps.iter().map(|s| s.robot_velocity))
            .collect(),
        trial.time_step,
    )
}

/// The robot's jerks: finite differences of [`accelerations`].
fn jerks(trial: &Trial) -> Vec<Vec2> {
    differences(accelerations(trial), trial.time_step)
}

fn differences(xs: Vec<Vec2>, dt: Real) -> Vec<Vec2> {
    xs.windows(2).map(|w| (w[1] - w[0]) / dt).collect()
}

/// Share of steps with some pedestrian within boundary gap `gap` of the robot.
fn share_within(trial: &Trial, gap: Real) -> Real {
    let reach = trial.robot_radius + trial.human_radius + gap;
    trial
        .steps
        .iter()
        .filter(|s| s.human_distances.iter().any(|d| *d < reach))
        .count() as Real
        / trial.steps.len().max(1) as Real
}

/// The first time t ≥ 0 at which two discs whose centres are `dp` apart (other minus
/// robot) and move apart at `dv` come within `reach`: 0 if they overlap already, infinite if
/// never.
pub fn time_to_collision(dp: Vec2, dv: Vec2, reach: Real) -> Real {
    let c = dp.length_squared() - reach * reach;
    if c < 0.0 {
        return 0.0;
    }
    let a = dv.length_squared();
    let b = dp.dot(dv);
    if a == 0.0 || b >= 0.0 {
        return Real::INFINITY;
    }
    let disc = b * b - a * c;
    if disc < 0.0 {
        return Real::INFINITY;
    }
    (-b - disc.sqrt()) / a
}

fn wrap_angle(a: Real) -> Real {
    let two_pi = std::f64::consts::TAU;
    let mut a = a % two_pi;
    if a > std::f64::consts::PI {
        a -= two_pi;
    } else if a <= -std::f64::consts::PI {
        a += two_pi;
    }
    a
}

fn max_over(xs: impl Iterator<Item = Real>) -> Real {
    xs.fold(Real::NAN, Real::max)
}

fn mean_over(xs: impl Iterator<Item = Real>) -> Real {
    let (sum, n) = xs.fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { Real::NAN } else { sum / n as Real }
}
