//! Scenarios in the PySocialForce golden format (`inputs` and `config` of the JSON files
//! in `crates/socialforce/tests/golden/`), so that any recorded or hand-written scenario can be
//! replayed.
//!
//! Only the serde types live here; the caller parses the JSON (with serde_json's
//! `float_roundtrip` feature for exact values).

use serde::{Deserialize, Serialize};

use crate::config::{Profile, SocialForceConfig};
use crate::{Agent, Error, Real, Result, Segment, Vec2};

/// A scenario file: its inputs and, optionally, the parameters PySocialForce ran with.
/// Other fields of the file (trajectory, forces, …) are ignored.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayScenario {
    /// The initial state, groups, walls and number of steps.
    pub inputs: ReplayInputs,
    /// The recording's configuration block.
    #[serde(default)]
    pub config: Option<ReplayConfig>,
}

/// `inputs` of a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayInputs {
    /// One row per agent: `px, py, vx, vy, gx, gy` (a 7th column, tau, is ignored).
    pub initial_state: Vec<Vec<Real>>,
    /// Index lists of the groups.
    #[serde(default)]
    pub groups: Vec<Vec<usize>>,
    /// Walls as `(startx, endx, starty, endy)`.
    #[serde(default)]
    pub obstacles: Vec<[Real; 4]>,
    /// Number of steps to run.
    pub steps: usize,
}

/// `config` of a scenario file.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ReplayConfig {
    /// The values PySocialForce actually used; `None` means its defaults.
    #[serde(default)]
    pub effective_parameters: Option<EffectiveParameters>,
}

/// `config.effective_parameters`: every field optional, missing ones keep the defaults.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct EffectiveParameters {
    pub step_width_dt: Option<Real>,
    pub agent_radius: Option<Real>,
    pub max_speed_multiplier: Option<Real>,
    pub obstacle_resolution: Option<Real>,
    pub enable_group: Option<bool>,
    pub arrival_stop_distance: Option<Real>,
    #[serde(default)]
    pub forces: EffectiveForces,
}

/// `effective_parameters.forces`.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct EffectiveForces {
    pub desired: Option<EffectiveForce>,
    pub social: Option<EffectiveForce>,
    pub obstacle: Option<EffectiveForce>,
    pub group_coherence: Option<EffectiveForce>,
    pub group_repulsive: Option<EffectiveForce>,
    pub group_gaze: Option<EffectiveForce>,
}

/// The parameters of one force; each is optional.
#[derive(Debug, Clone, Default, PartialEq, Serialize, Deserialize)]
#[allow(missing_docs)]
pub struct EffectiveForce {
    pub factor: Option<Real>,
    pub relaxation_time: Option<Real>,
    pub goal_threshold: Option<Real>,
    pub lambda_importance: Option<Real>,
    pub gamma: Option<Real>,
    pub n: Option<Real>,
    pub n_prime: Option<Real>,
    pub sigma: Option<Real>,
    pub threshold: Option<Real>,
}

impl ReplayScenario {
    /// The agents of `inputs.initial_state`, checked for shape (finiteness is checked by
    /// [`crate::Sim::new`]).
    pub fn agents(&self) -> Result<Vec<Agent>> {
        self.inputs
            .initial_state
            .iter()
            .enumerate()
            .map(|(i, row)| {
                if row.len() < 6 {
                    return Err(Error::BadScenario {
                        field: format!("inputs.initial_state[{i}]"),
                        reason: format!(
                            "needs 6 columns (px, py, vx, vy, gx, gy), has {}",
                            row.len()
                        ),
                    });
                }
                Ok(Agent::new(
                    Vec2::new(row[0], row[1]),
                    Vec2::new(row[2], row[3]),
                    Vec2::new(row[4], row[5]),
                ))
            })
            .collect()
    }

    /// The walls of `inputs.obstacles`.
    pub fn obstacles(&self) -> Vec<Segment> {
        self.inputs
            .obstacles
            .iter()
            .map(|o| Segment::from_pysocialforce(*o))
            .collect()
    }

    /// The defaults of `profile` overridden by the file's effective parameters.
    pub fn config(&self, profile: Profile) -> SocialForceConfig {
        let mut cfg = SocialForceConfig {
            profile,
            ..SocialForceConfig::default()
        };
        let Some(p) = self
            .config
            .as_ref()
            .and_then(|c| c.effective_parameters.as_ref())
        else {
            return cfg;
        };
        let set = |dst: &mut Real, src: Option<Real>| {
            if let Some(v) = src {
                *dst = v;
            }
        };
        set(&mut cfg.scene.step_width, p.step_width_dt);
        set(&mut cfg.scene.agent_radius, p.agent_radius);
        set(&mut cfg.scene.max_speed_multiplier, p.max_speed_multiplier);
        set(&mut cfg.scene.resolution, p.obstacle_resolution);
        set(&mut cfg.scene.goal_stop_distance, p.arrival_stop_distance);
        if let Some(g) = p.enable_group {
            cfg.scene.enable_group = g;
        }
        let f = &p.forces;
        if let Some(d) = &f.desired {
            set(&mut cfg.desired_force.factor, d.factor);
            set(&mut cfg.desired_force.relaxation_time, d.relaxation_time);
            set(&mut cfg.desired_force.goal_threshold, d.goal_threshold);
        }
        if let Some(s) = &f.social {
            set(&mut cfg.social_force.factor, s.factor);
            set(&mut cfg.social_force.lambda_importance, s.lambda_importance);
            set(&mut cfg.social_force.gamma, s.gamma);
            set(&mut cfg.social_force.n, s.n);
            set(&mut cfg.social_force.n_prime, s.n_prime);
        }
        if let Some(o) = &f.obstacle {
            set(&mut cfg.obstacle_force.factor, o.factor);
            set(&mut cfg.obstacle_force.sigma, o.sigma);
            set(&mut cfg.obstacle_force.threshold, o.threshold);
        }
        if let Some(c) = &f.group_coherence {
            set(&mut cfg.group_coherence_force.factor, c.factor);
        }
        if let Some(r) = &f.group_repulsive {
            set(&mut cfg.group_repulsive_force.factor, r.factor);
            set(&mut cfg.group_repulsive_force.threshold, r.threshold);
        }
        if let Some(g) = &f.group_gaze {
            set(&mut cfg.group_gaze_force.factor, g.factor);
        }
        cfg
    }

    /// Builds the simulator for this scenario under `profile`.
    pub fn build(&self, profile: Profile) -> Result<crate::Sim> {
        crate::Sim::new(
            self.config(profile),
            &self.agents()?,
            &self.inputs.groups,
            &self.obstacles(),
        )
    }
}
