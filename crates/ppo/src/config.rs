//! The training configuration (`configs/train/*.toml`): the world, the settings, the PPO
//! hyperparameters of the paper, the network, and logging; every field named, with serde
//! defaults equal to `configs/train/group_aware.toml`.

use std::path::{Path, PathBuf};

use policy::NetConfig;
use serde::{Deserialize, Serialize};

use crate::Result;

/// PPO hyperparameters (default: the paper's, i.e. Schulman et al.'s Atari values with
/// windows of 16 steps and 64 windows per batch).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PpoConfig {
    /// Environments, i.e. windows per batch (default: 64).
    pub n_envs: usize,
    /// Steps per window (default: 16).
    pub n_steps: usize,
    /// Passes over each batch (default: 3).
    pub epochs: usize,
    /// Samples per minibatch (default: 256).
    pub minibatch_size: usize,
    /// Clipping ε of the surrogate (default: 0.1).
    pub clip: f64,
    /// Anneal ε linearly to 0 with the learning rate (default: true, as Schulman et al.).
    pub anneal_clip: bool,
    /// Value loss coefficient c₁ (default: 1.0).
    pub vf_coef: f64,
    /// Entropy coefficient c₂ (default: 0.01).
    pub ent_coef: f64,
    /// Adam learning rate (default: 2.5e-4).
    pub learning_rate: f64,
    /// Anneal the learning rate linearly to 0 (default: true).
    pub anneal_lr: bool,
    /// Adam ε (default: 1e-5).
    pub adam_eps: f64,
    /// Adam β₁ (default: 0.9).
    pub adam_beta1: f64,
    /// Adam β₂ (default: 0.999).
    pub adam_beta2: f64,
    /// Discount γ per step (default: 0.99).
    pub gamma: f64,
    /// GAE λ (default: 0.95).
    pub gae_lambda: f64,
    /// Normalise advantages per minibatch (default: true).
    pub norm_adv: bool,
    /// Clip the value loss like the surrogate (default: false, the paper does not say so).
    pub clip_value_loss: bool,
    /// Largest global gradient norm (default: 0.5).
    pub max_grad_norm: f64,
}

impl Default for PpoConfig {
    fn default() -> Self {
        Self {
            n_envs: 64,
            n_steps: 16,
            epochs: 3,
            minibatch_size: 256,
            clip: 0.1,
            anneal_clip: true,
            vf_coef: 1.0,
            ent_coef: 0.01,
            learning_rate: 2.5e-4,
            anneal_lr: true,
            adam_eps: 1e-5,
            adam_beta1: 0.9,
            adam_beta2: 0.999,
            gamma: 0.99,
            gae_lambda: 0.95,
            norm_adv: true,
            clip_value_loss: false,
            max_grad_norm: 0.5,
        }
    }
}

/// Where training runs. Two are equal when what a config file says is (the scenarios'
/// configs read from their files are not compared, as `env_config`'s are not).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct WorldConfig {
    /// Environment config file, relative to the workspace root (default:
    /// `configs/paper.toml`, the paper's world).
    pub env_config: PathBuf,
    /// C_group of the reward, replacing the env config's `reward.group` (default: 0.25;
    /// 0 trains the group-unaware control).
    pub group_reward: f64,
    /// d_group of the reward, replacing the env config's `reward.d_group` when given
    /// (default: none, the env config's; `docs/results.md` trains with the authors' 0.3).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub group_distance: Option<f64>,
    /// The collision penalty of the reward (its magnitude), replacing the env config's
    /// `reward.collision` when given (default: none, the env config's: Eq. (1)'s 0.25).
    /// Training only: the evaluation's metrics do not read the reward.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub collision_reward: Option<f64>,
    /// Settings the environments cycle through, e.g. `stochastic/10` (default: the paper's
    /// four; environment k runs setting k mod 4).
    pub settings: Vec<String>,
    /// Scenarios of the suite the environments cycle through after the settings, by name
    /// (`configs/scenarios/NAME.toml`; default: none). Each runs with its own walls and
    /// pedestrians and this run's reward terms; only a wall-aware network (`net.max_walls`
    /// > 0) can train on them.
    #[serde(skip_serializing_if = "Vec::is_empty")]
    pub scenarios: Vec<String>,
    /// With `scenarios`: how many of the `ppo.n_envs` environments run the settings
    /// (environment k < m runs setting k mod |settings|, the rest scenario (k − m) mod
    /// |scenarios|), which fixes the mix's share of each. Default: none, every environment
    /// cycles through the settings followed by the scenarios (environment k runs entry k
    /// mod (|settings| + |scenarios|)).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub settings_envs: Option<usize>,
    /// The scenarios' configs, in `scenarios`' order: read by whoever reads this config
    /// (`train`, from the checkout's `configs/scenarios/`), never written.
    #[serde(skip)]
    pub scenario_configs: Vec<crowdnav::EnvConfig>,
}

impl PartialEq for WorldConfig {
    fn eq(&self, other: &Self) -> bool {
        // Every field named, so that a new one cannot be left out by mistake.
        let Self {
            env_config,
            group_reward,
            group_distance,
            collision_reward,
            settings,
            scenarios,
            settings_envs,
            scenario_configs: _,
        } = self;
        (
            env_config,
            group_reward,
            group_distance,
            collision_reward,
            settings,
            scenarios,
            settings_envs,
        ) == (
            &other.env_config,
            &other.group_reward,
            &other.group_distance,
            &other.collision_reward,
            &other.settings,
            &other.scenarios,
            &other.settings_envs,
        )
    }
}

impl WorldConfig {
    /// The entry of the mix (the settings, then the scenarios) that environment `k` runs.
    pub fn entry_of_env(&self, k: usize) -> usize {
        let n_settings = self.settings.len();
        match self.settings_envs {
            Some(m) if k < m => k % n_settings,
            Some(m) => n_settings + (k - m) % self.scenarios.len(),
            None => k % (n_settings + self.scenarios.len()),
        }
    }
}

impl Default for WorldConfig {
    fn default() -> Self {
        Self {
            env_config: PathBuf::from("configs/paper.toml"),
            group_reward: 0.25,
            group_distance: None,
            collision_reward: None,
            settings: ["single/5", "single/10", "stochastic/5", "stochastic/10"]
                .map(String::from)
                .to_vec(),
            scenarios: Vec::new(),
            settings_envs: None,
            scenario_configs: Vec::new(),
        }
    }
}

/// Checkpoints, evaluations and logs.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct LogConfig {
    /// Iterations between checkpoints (default: 100).
    pub checkpoint_every: u64,
    /// Iterations between evaluations (default: 250; 0: never).
    pub eval_every: u64,
    /// Trials per setting of each evaluation (default: 50).
    pub eval_trials: u64,
    /// Scene seed of the evaluations during training; Table I uses seed 0, so this must
    /// differ (default: 1000).
    pub eval_seed: u64,
}

impl Default for LogConfig {
    fn default() -> Self {
        Self {
            checkpoint_every: 100,
            eval_every: 250,
            eval_trials: 50,
            eval_seed: 1000,
        }
    }
}

/// A whole training run (default: `configs/train/group_aware.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct TrainConfig {
    /// The model's name in its file and in Table I (default: `group-aware`).
    pub name: String,
    /// Master seed: weights, training scenes, action draws, minibatches (default: 1).
    pub seed: u64,
    /// PPO iterations (default: 7000).
    pub iterations: u64,
    /// The world and settings.
    pub world: WorldConfig,
    /// PPO.
    pub ppo: PpoConfig,
    /// The network.
    pub net: NetConfig,
    /// Logging.
    pub log: LogConfig,
}

impl Default for TrainConfig {
    fn default() -> Self {
        Self {
            name: "group-aware".to_owned(),
            seed: 1,
            iterations: 7000,
            world: WorldConfig::default(),
            ppo: PpoConfig::default(),
            net: NetConfig::default(),
            log: LogConfig::default(),
        }
    }
}

use trainer::invalid;

impl groupnav_files::TomlConfig for TrainConfig {
    type Error = crate::Error;

    fn check(&self, origin: &Path) -> Result<()> {
        self.validate(origin)
    }
}

impl TrainConfig {
    /// Reads `world.scenarios`' configs from `configs/scenarios/NAME.toml` under
    /// `configs` (a checkout's `configs/` folder) into `world.scenario_configs`; `origin`
    /// names this config in errors (a name not in the suite, a file that does not read).
    pub fn read_scenarios(&mut self, configs: &Path, origin: &Path) -> Result<()> {
        let names: Vec<&str> = crowdnav::suite::names().collect();
        self.world.scenario_configs = self
            .world
            .scenarios
            .iter()
            .map(|name| {
                if !names.contains(&name.as_str()) {
                    return Err(invalid(
                        origin,
                        "world.scenarios",
                        format!("`{name}` is not in the suite ({})", names.join(", ")),
                    ));
                }
                let file = crowdnav::suite::path(configs, name);
                crowdnav::EnvConfig::from_toml_file(&file)
                    .map_err(|e| invalid(origin, "world.scenarios", format!("`{name}`: {e}")))
            })
            .collect::<Result<_>>()?;
        Ok(())
    }

    /// Checks every value; `origin` names the config in errors.
    pub fn validate(&self, origin: &Path) -> Result<()> {
        let p = &self.ppo;
        let bad = |field: &str, why: String| Err(invalid(origin, field, why));
        if self.iterations == 0 {
            return bad("iterations", "must be at least 1".into());
        }
        if p.n_envs == 0 || p.n_steps == 0 || p.epochs == 0 {
            return bad(
                "ppo.n_envs",
                "n_envs, n_steps and epochs must be at least 1".into(),
            );
        }
        let batch = p.n_envs * p.n_steps;
        if p.minibatch_size == 0 || p.minibatch_size > batch {
            return bad(
                "ppo.minibatch_size",
                format!(
                    "= {} must be between 1 and the batch n_envs × n_steps = {batch}",
                    p.minibatch_size
                ),
            );
        }
        for (field, v, lo, hi) in [
            ("ppo.clip", p.clip, 0.0, 1.0),
            ("ppo.gamma", p.gamma, 0.0, 1.0),
            ("ppo.gae_lambda", p.gae_lambda, 0.0, 1.0),
            ("ppo.adam_beta1", p.adam_beta1, 0.0, 1.0),
            ("ppo.adam_beta2", p.adam_beta2, 0.0, 1.0),
        ] {
            if !(v.is_finite() && v >= lo && v <= hi) {
                return bad(field, format!("= {v} must be in [{lo}, {hi}]"));
            }
        }
        for (field, v) in [
            ("ppo.learning_rate", p.learning_rate),
            ("ppo.adam_eps", p.adam_eps),
            ("ppo.max_grad_norm", p.max_grad_norm),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("= {v} must be finite and > 0"));
            }
        }
        for (field, v) in [("ppo.vf_coef", p.vf_coef), ("ppo.ent_coef", p.ent_coef)] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("= {v} must be finite and >= 0"));
            }
        }
        if !self.world.group_reward.is_finite() {
            return bad("world.group_reward", "must be finite".into());
        }
        if let Some(d) = self.world.group_distance
            && !(d.is_finite() && d > 0.0)
        {
            return bad("world.group_distance", "must be finite and > 0".into());
        }
        if let Some(c) = self.world.collision_reward
            && !(c.is_finite() && c >= 0.0)
        {
            return bad(
                "world.collision_reward",
                format!("= {c} must be finite and >= 0"),
            );
        }
        if self.world.settings.is_empty() {
            return bad("world.settings", "needs at least one setting".into());
        }
        for s in &self.world.settings {
            parse_setting(s).map_err(|why| invalid(origin, "world.settings", why))?;
        }
        if let Some(m) = self.world.settings_envs {
            if self.world.scenarios.is_empty() {
                return bad(
                    "world.settings_envs",
                    format!(
                        "= {m} needs world.scenarios (without them every environment runs a setting)"
                    ),
                );
            }
            if m == 0 || m >= p.n_envs {
                return bad(
                    "world.settings_envs",
                    format!(
                        "= {m} must leave at least one of the ppo.n_envs = {} environments to the settings and one to the scenarios",
                        p.n_envs
                    ),
                );
            }
        }
        if self.log.checkpoint_every == 0 {
            return bad("log.checkpoint_every", "must be at least 1".into());
        }
        self.net
            .validate()
            .map_err(|e| invalid(origin, "net", e.to_string()))?;
        Ok(())
    }
}

/// `single/5` → (grouping, pedestrians): [`eval::Setting::parse`].
pub fn parse_setting(s: &str) -> std::result::Result<eval::Setting, String> {
    eval::Setting::parse(s)
}
