//! One evaluated episode: its scene and the record of every step.

use crowdnav::{Outcome, StepRecord, Vec2, WallConfig};
use serde::Serialize;

use crate::Real;

/// The scene and per-step records of one trial, enough to recompute every metric.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct Trial {
    /// Policy name.
    pub policy: String,
    /// Setting name, e.g. `single/5`.
    pub setting: String,
    /// Trial index (the episode index of the scene).
    pub trial: u64,
    /// Every group (pedestrian indices), individuals included.
    pub groups: Vec<Vec<usize>>,
    /// Pedestrian positions at time 0 (m), so that outside tools can replay the trial.
    pub human_starts: Vec<Vec2>,
    /// Pedestrian velocities at time 0 (m/s).
    pub human_start_velocities: Vec<Vec2>,
    /// Pedestrian goals (m).
    pub human_goals: Vec<Vec2>,
    /// Robot start and goal (m).
    pub robot_start: Vec2,
    /// Robot velocity at time 0 (m/s).
    pub robot_start_velocity: Vec2,
    /// Robot goal (m).
    pub robot_goal: Vec2,
    /// Environment time step (s).
    pub time_step: Real,
    /// Distance from the goal within which the robot has arrived (m, `reward.d_coll`).
    pub goal_radius: Real,
    /// Robot and pedestrian radii (m).
    pub robot_radius: Real,
    /// Pedestrian radius (m).
    pub human_radius: Real,
    /// Distance to the goal within which a pedestrian has arrived (m).
    pub human_stop_distance: Real,
    /// The scene's walls (absent in the paper's open plane).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub walls: Vec<WallConfig>,
    /// One record per step.
    pub steps: Vec<StepRecord>,
    /// For policies with attention: per step, the weight of each pedestrian behind the
    /// action taken at the start of that step (empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub attention: Vec<Vec<f32>>,
    /// For wall-aware networks: per step, the wall pieces their rows held behind that
    /// step's action, with their attention weights (empty otherwise).
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub wall_attention: Vec<Vec<WallWeight>>,
    /// Per step, the discrete action index the policy chose (`null` for a velocity
    /// command).
    pub actions: Vec<Option<usize>>,
    /// Per step, the logits the policy computed (actor-critic), when outputs are recorded.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub logits: Vec<Vec<f32>>,
    /// Per step, the value of each action (`r + γ̄·V(s')`, SARL), when outputs are recorded.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub action_values: Vec<Vec<f64>>,
    /// How the episode ended.
    pub outcome: Outcome,
}

impl Trial {
    /// Episode duration (s).
    pub fn duration(&self) -> Real {
        self.steps.last().map_or(0.0, |s| s.time)
    }
}

/// One wall piece a wall-aware network saw, and its attention weight.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct WallWeight {
    /// One end (m, world frame).
    pub a: Vec2,
    /// The other end.
    pub b: Vec2,
    /// Its attention weight.
    pub weight: f32,
}
