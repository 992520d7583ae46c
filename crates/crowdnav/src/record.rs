//! The per-step record that the metrics read: states, group hulls, social forces split by
//! source, distances and events. Filled in place when recording is on, so that it costs no
//! allocation after the first episode.

use serde::Serialize;
use socialforce::Sim;

use crate::env::{Env, Hit, Outcome};
use crate::reward::RewardTerms;
use crate::{Real, Vec2};

/// Everything the evaluation needs about one step (states after the step, forces evaluated
/// on the state before it, which moved the pedestrians).
#[derive(Debug, Clone, Default, PartialEq, Serialize)]
pub struct StepRecord {
    /// Time at the end of the step (s).
    pub time: Real,
    /// Robot position and velocity (m, m/s).
    pub robot_position: Vec2,
    /// Robot velocity (m/s).
    pub robot_velocity: Vec2,
    /// Pedestrian positions (m).
    pub human_positions: Vec<Vec2>,
    /// Pedestrian velocities (m/s).
    pub human_velocities: Vec<Vec2>,
    /// Pedestrian goals (m).
    pub human_goals: Vec<Vec2>,
    /// Social force on each pedestrian from the other pedestrians (m/s²).
    pub social_from_humans: Vec<Vec2>,
    /// Social force on each pedestrian from the robot (m/s²; zero when it is invisible).
    pub social_from_robot: Vec<Vec2>,
    /// Social force the pedestrians exert on the robot (m/s²; zero when it is invisible).
    pub robot_social_force: Vec2,
    /// Centre distance from the robot to each pedestrian (m).
    pub human_distances: Vec<Real>,
    /// Distance from the robot's centre to each multi-member group's convex hull (m).
    pub group_distances: Vec<Real>,
    /// Pedestrians whose boundary gap to the robot is below 0.2 m.
    pub discomfort_events: usize,
    /// For each multi-member group: whether the robot is inside its group space (centre
    /// within one pedestrian radius of the hull of the members' positions).
    pub group_entries: Vec<bool>,
    /// The reward terms of the step.
    pub terms: RewardTerms,
    /// The outcome, if the step ended the episode.
    pub outcome: Option<Outcome>,
    /// What the robot hit, if the step ended in a collision.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub hit: Option<Hit>,
    /// In a scripted scene, whether each pedestrian is in the scene (absent elsewhere:
    /// everyone is); absent pedestrians wait parked far away and count for nothing.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub human_active: Vec<bool>,
}

impl StepRecord {
    pub(crate) fn clear(&mut self) {
        self.time = 0.0;
        self.robot_position = Vec2::ZERO;
        self.robot_velocity = Vec2::ZERO;
        self.robot_social_force = Vec2::ZERO;
        self.discomfort_events = 0;
        self.terms = RewardTerms::default();
        self.outcome = None;
        self.hit = None;
        self.human_active.clear();
        for v in [
            &mut self.human_positions,
            &mut self.human_velocities,
            &mut self.human_goals,
            &mut self.social_from_humans,
            &mut self.social_from_robot,
        ] {
            v.clear();
        }
        self.human_distances.clear();
        self.group_distances.clear();
        self.group_entries.clear();
    }

    /// Before the simulator steps: the robot's share of each pedestrian's social force.
    pub(crate) fn begin(&mut self, sim: &Sim, n_humans: usize, robot_visible: bool) {
        self.social_from_robot.clear();
        self.social_from_robot.extend((0..n_humans).map(|i| {
            if robot_visible {
                sim.social_force_between(i, n_humans)
            } else {
                Vec2::ZERO
            }
        }));
    }

    /// After the step.
    pub(crate) fn finish(&mut self, env: &Env, terms: &RewardTerms, outcome: Option<Outcome>) {
        let cfg = env.config();
        let n = cfg.humans.n_humans;
        let sim = env.sim();
        let robot = env.robot();
        self.time = env.time();
        self.robot_position = robot.position;
        self.robot_velocity = robot.velocity;
        self.human_positions.clear();
        self.human_positions
            .extend_from_slice(env.human_positions());
        self.human_velocities.clear();
        self.human_velocities
            .extend_from_slice(env.human_velocities());
        self.human_goals.clear();
        self.human_goals.extend_from_slice(&sim.goals()[..n]);
        let social = &sim.forces().social;
        self.social_from_humans.clear();
        self.social_from_humans
            .extend((0..n).map(|i| social[i] - self.social_from_robot[i]));
        self.robot_social_force = if cfg.robot.visible {
            social[n]
        } else {
            Vec2::ZERO
        };
        self.human_distances.clear();
        self.human_distances.extend(
            env.human_positions()
                .iter()
                .map(|h| (*h - robot.position).length()),
        );
        let gap = cfg.robot.radius + cfg.humans.radius + 0.2;
        self.discomfort_events = self.human_distances.iter().filter(|d| **d < gap).count();
        self.group_distances.clear();
        self.group_distances.extend(
            env.group_hulls()
                .iter()
                .map(|h| h.distance_to_point(robot.position)),
        );
        self.group_entries.clear();
        self.group_entries
            .extend(self.group_distances.iter().map(|d| *d < cfg.humans.radius));
        self.terms = *terms;
        self.outcome = outcome;
        self.hit = env.hit();
        self.human_active.clear();
        if env.has_plan() {
            self.human_active.extend_from_slice(env.human_active());
        }
    }
}
