//! Running policies over the trials of a setting: every policy sees the same scenes (trial i
//! is episode i of the setting's seed), trials run in parallel and come back in order.

use crowdnav::{Action, Env, EnvConfig, Grouping};
use rayon::prelude::*;

use crate::{AttentionRows, Outputs, Policy, Result, Trial, WallWeight};

/// One of the paper's four settings (or any other grouping and count).
#[derive(Debug, Clone, Copy, PartialEq, Eq, serde::Serialize)]
pub struct Setting {
    /// `single` or `stochastic`.
    pub grouping: Grouping,
    /// 5 or 10 pedestrians.
    pub n_humans: usize,
}

impl Setting {
    /// The paper's four settings, in Table I's order.
    pub const PAPER: [Setting; 4] = [
        Setting {
            grouping: Grouping::Single,
            n_humans: 5,
        },
        Setting {
            grouping: Grouping::Single,
            n_humans: 10,
        },
        Setting {
            grouping: Grouping::Stochastic,
            n_humans: 5,
        },
        Setting {
            grouping: Grouping::Stochastic,
            n_humans: 10,
        },
    ];

    /// E.g. `single/5`.
    pub fn name(&self) -> String {
        let g = match self.grouping {
            Grouping::Single => "single",
            Grouping::Stochastic => "stochastic",
            Grouping::None => "none",
        };
        format!("{g}/{}", self.n_humans)
    }

    /// Parses `GROUPING/N`, e.g. `stochastic/10` (the inverse of [`Setting::name`]).
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        let (g, n) = s
            .split_once('/')
            .ok_or_else(|| format!("`{s}`: expected GROUPING/N, e.g. stochastic/10"))?;
        let grouping = match g {
            "single" => Grouping::Single,
            "stochastic" => Grouping::Stochastic,
            "none" => Grouping::None,
            _ => {
                return Err(format!(
                    "`{s}`: grouping must be single, stochastic or none"
                ));
            }
        };
        let n_humans = n
            .parse::<usize>()
            .ok()
            .filter(|n| *n > 0)
            .ok_or_else(|| format!("`{s}`: pedestrian count must be a positive number"))?;
        Ok(Setting { grouping, n_humans })
    }

    /// `base` with this setting's grouping and pedestrian count.
    pub fn config(&self, base: &EnvConfig) -> EnvConfig {
        let mut cfg = base.clone();
        cfg.humans.grouping = self.grouping;
        cfg.humans.n_humans = self.n_humans;
        cfg.humans.max_humans = cfg.humans.max_humans.max(self.n_humans);
        cfg
    }
}

/// Runs `trials` episodes of `setting` with a fresh policy from `make` per trial, in
/// parallel; `progress` is called once per finished trial (from any thread).
pub fn run_setting<P: Policy>(
    base: &EnvConfig,
    setting: Setting,
    seed: u64,
    trials: u64,
    policy_name: &str,
    make: impl Fn() -> P + Sync,
    progress: &(dyn Fn() + Sync),
) -> Result<Vec<Trial>> {
    run_setting_recording(
        base,
        setting,
        seed,
        trials,
        policy_name,
        make,
        progress,
        false,
    )
}

/// [`run_setting`], also recording the policy's outputs at every step when `outputs`.
#[allow(clippy::too_many_arguments)]
pub fn run_setting_recording<P: Policy>(
    base: &EnvConfig,
    setting: Setting,
    seed: u64,
    trials: u64,
    policy_name: &str,
    make: impl Fn() -> P + Sync,
    progress: &(dyn Fn() + Sync),
    outputs: bool,
) -> Result<Vec<Trial>> {
    let cfg = setting.config(base);
    run_config_recording(
        &cfg,
        &setting.name(),
        seed,
        trials,
        policy_name,
        make,
        progress,
        outputs,
    )
}

/// [`run_setting_recording`] on a config as it is (a scripted scenario), its trials named
/// `name`.
#[allow(clippy::too_many_arguments)]
pub fn run_config_recording<P: Policy>(
    cfg: &EnvConfig,
    name: &str,
    seed: u64,
    trials: u64,
    policy_name: &str,
    make: impl Fn() -> P + Sync,
    progress: &(dyn Fn() + Sync),
    outputs: bool,
) -> Result<Vec<Trial>> {
    cfg.validate()?;
    (0..trials)
        .into_par_iter()
        .map(|i| {
            let trial = run_trial_recording(cfg, name, seed, i, policy_name, &mut make(), outputs)?;
            progress();
            Ok(trial)
        })
        .collect()
}

/// Runs episode `episode` of `cfg` with `policy`, recording every step.
pub fn run_trial(
    cfg: &EnvConfig,
    setting: &str,
    seed: u64,
    episode: u64,
    policy_name: &str,
    policy: &mut impl Policy,
) -> Result<Trial> {
    run_trial_recording(cfg, setting, seed, episode, policy_name, policy, false)
}

/// [`run_trial`], also recording the policy's outputs at every step when `outputs`.
pub fn run_trial_recording(
    cfg: &EnvConfig,
    setting: &str,
    seed: u64,
    episode: u64,
    policy_name: &str,
    policy: &mut impl Policy,
    outputs: bool,
) -> Result<Trial> {
    let mut env = Env::new(cfg.clone(), seed)?;
    env.reset(episode)?;
    env.set_recording(true);
    let mut trial = TrialRecorder::start(&env, setting, policy_name);
    loop {
        let action = policy.act(&env);
        if outputs {
            trial.push_outputs(policy.outputs());
        }
        // Stepping the environment leaves the policy as it acted.
        let step = env.step(action)?;
        trial.push_rows(&env, action, policy.attention(), policy.attention_rows());
        if let Some(outcome) = step.outcome {
            return Ok(trial.finish(outcome));
        }
    }
}

/// A trial recorded step by step from an environment whose recording is on: what
/// [`run_trial`] and the Python environment's end-of-episode metrics share.
#[derive(Debug, Clone)]
pub struct TrialRecorder {
    trial: Trial,
    /// Who was present at the start of the episode (for the first step's attention).
    start_active: Vec<bool>,
}

impl TrialRecorder {
    /// Starts a trial of `env`'s current episode (just reset: its scene and initial state).
    pub fn start(env: &Env, setting: &str, policy_name: &str) -> Self {
        let cfg = env.config();
        let scene = env.scene();
        Self {
            trial: Trial {
                policy: policy_name.to_owned(),
                setting: setting.to_owned(),
                trial: env.episode(),
                groups: scene.groups.clone(),
                human_starts: env.human_positions().to_vec(),
                human_start_velocities: env.human_velocities().to_vec(),
                human_goals: scene.goals.clone(),
                robot_start: scene.robot_start,
                robot_start_velocity: env.robot().velocity,
                robot_goal: scene.robot_goal,
                time_step: cfg.scene.time_step,
                goal_radius: cfg.reward.d_coll,
                robot_radius: cfg.robot.radius,
                human_radius: cfg.humans.radius,
                human_stop_distance: cfg.socialforce.scene.goal_stop_distance,
                walls: cfg.scene.walls.clone(),
                steps: Vec::with_capacity(100),
                attention: Vec::new(),
                wall_attention: Vec::new(),
                actions: Vec::new(),
                logits: Vec::new(),
                action_values: Vec::new(),
                outcome: crowdnav::Outcome::Timeout,
            },
            start_active: env.human_active().to_vec(),
        }
    }

    /// Records the policy's outputs behind the next step.
    pub fn push_outputs(&mut self, outputs: Option<Outputs<'_>>) {
        match outputs {
            Some(Outputs::Logits(l)) => self.trial.logits.push(l.to_vec()),
            Some(Outputs::Values(v)) => self.trial.action_values.push(v.to_vec()),
            None => {}
        }
    }

    /// Adds the step `env` just took under `action` (its record), with the policy's
    /// attention weights behind it, if it has them.
    pub fn push(&mut self, env: &Env, action: Action, attention: Option<&[f32]>) {
        self.push_rows(env, action, attention, None);
    }

    /// [`TrialRecorder::push`] for a policy whose attention rows are not the present
    /// pedestrians in order (a wall-aware network): `rows` says whom each row held, so
    /// pedestrian weights go back to their slots and wall rows to their pieces.
    pub fn push_rows(
        &mut self,
        env: &Env,
        action: Action,
        attention: Option<&[f32]>,
        rows: Option<&AttentionRows>,
    ) {
        self.trial.actions.push(match action {
            Action::Discrete(a) => Some(a),
            Action::Velocity(_) => None,
        });
        if let (Some(w), Some(rows)) = (attention, rows) {
            let mut slots = vec![0.0; env.config().humans.n_humans];
            for (k, &i) in rows.people.iter().enumerate() {
                if let (Some(slot), Some(&weight)) = (slots.get_mut(i), w.get(k)) {
                    *slot = weight;
                }
            }
            self.trial.attention.push(slots);
            // Wall rows follow the pedestrian rows the network has room for.
            let walls = rows
                .walls
                .iter()
                .zip(w.iter().skip(rows.first_wall_row))
                .map(|(&[a, b], &weight)| WallWeight { a, b, weight })
                .collect();
            self.trial.wall_attention.push(walls);
        } else if let Some(w) = attention {
            let n = env.config().humans.n_humans.min(w.len());
            if env.has_plan() {
                // Rows hold the pedestrians present before the step, in order: back to slots.
                let mut slots = vec![0.0; env.config().humans.n_humans];
                let before = self.trial.steps.last().map(|s| s.human_active.clone());
                let present: Vec<usize> = match before {
                    Some(a) => (0..a.len()).filter(|&i| a[i]).collect(),
                    None => (0..slots.len()).filter(|&i| self.start_active[i]).collect(),
                };
                for (k, &i) in present.iter().enumerate().take(w.len()) {
                    slots[i] = w[k];
                }
                self.trial.attention.push(slots);
            } else {
                self.trial.attention.push(w[..n].to_vec());
            }
        }
        self.trial
            .steps
            .push(env.record().expect("recording is on").clone());
    }

    /// The steps so far.
    pub fn steps(&self) -> usize {
        self.trial.steps.len()
    }

    /// The trial so far (its outcome is not set until [`TrialRecorder::finish`]).
    pub fn trial(&self) -> &Trial {
        &self.trial
    }

    /// The finished trial.
    pub fn finish(mut self, outcome: crowdnav::Outcome) -> Trial {
        self.trial.outcome = outcome;
        self.trial
    }
}
