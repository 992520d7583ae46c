//! SARL's training config (`configs/train/sarl.toml`): CrowdNav's `train.config` values for
//! imitation learning from ORCA and deep V-learning, the world it trains in and CrowdNav's
//! reward expressed in the paper's reward terms.

use std::path::{Path, PathBuf};

use crowdnav::RewardConfig;
use policy::NetConfig;
use serde::{Deserialize, Serialize};

use crate::Result;

/// Where SARL trains.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SarlWorld {
    /// Environment config file, relative to the workspace root (default:
    /// `configs/paper.toml`).
    pub env_config: PathBuf,
    /// Settings episodes cycle through (episode e runs setting e mod len; default:
    /// `stochastic/5`, the fork's training scenes, `env_0.config`).
    pub settings: Vec<String>,
    /// The reward, replacing the env config's (default: [`authors_reward`], the authors'
    /// CrowdNav fork's circle-crossing reward without its group term).
    pub reward: RewardConfig,
    /// SARL's own action space, replacing the env config's (default: [`crowdnav_actions`];
    /// none: the env config's). Its model file records the one it trained with and acts with it in any
    /// world (CrowdNav's `cadrl.build_action_space`: exponential speeds).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub actions: Option<crowdnav::ActionConfig>,
}

/// CrowdNav's reward in the terms of the paper's Eq. (1): success 1, collision 0.25,
/// discomfort 0.5·Δt = 0.125 per metre inside 0.2 m of a pedestrian's surface, no progress
/// and no group term (see `docs/baselines.md`).
pub fn crowdnav_reward() -> RewardConfig {
    RewardConfig {
        progress: 0.0,
        goal: 1.0,
        discomfort: 0.125,
        collision: 0.25,
        group: 0.0,
        ..RewardConfig::default()
    }
}

/// The reward of the authors' CrowdNav fork (SocialGroupNav, `env_0.config`, circle
/// crossing): CrowdNav's plus `progress_reward = 0.1` per metre towards the goal, and its
/// `group_discomfort_penalty = 0` (see `docs/baselines.md`).
pub fn authors_reward() -> RewardConfig {
    RewardConfig {
        progress: 0.1,
        ..crowdnav_reward()
    }
}

/// CrowdNav's action space (`cadrl.build_action_space`, the fork's `policy_0.config`): stop
/// plus 16 headings × 5 exponentially spaced speeds, (e^(k/5) − 1)/(e − 1)·v_pref.
pub fn crowdnav_actions() -> crowdnav::ActionConfig {
    crowdnav::ActionConfig {
        spacing: crowdnav::SpeedSpacing::Exponential,
        ..crowdnav::ActionConfig::default()
    }
}

impl Default for SarlWorld {
    fn default() -> Self {
        Self {
            env_config: PathBuf::from("configs/paper.toml"),
            settings: vec!["stochastic/5".into()],
            reward: authors_reward(),
            actions: Some(crowdnav_actions()),
        }
    }
}

/// Phase 1: imitation of the ORCA robot.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct IlConfig {
    /// Demonstration episodes (default: 3000); only successes and collisions are kept.
    pub episodes: u64,
    /// Epochs over the memory (default: 50).
    pub epochs: u64,
    /// Minibatch size (default: 100).
    pub batch_size: usize,
    /// SGD learning rate (default: 0.01).
    pub learning_rate: f64,
    /// SGD momentum (default: 0.9).
    pub momentum: f64,
}

impl Default for IlConfig {
    fn default() -> Self {
        Self {
            episodes: 3000,
            epochs: 50,
            batch_size: 100,
            learning_rate: 0.01,
            momentum: 0.9,
        }
    }
}

/// Phase 2: deep V-learning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct RlConfig {
    /// Episodes (default: 10000), one sampled per iteration.
    pub episodes: u64,
    /// ε at episode 0 (default: 0.5).
    pub epsilon_start: f64,
    /// ε from `epsilon_decay` on (default: 0.1).
    pub epsilon_end: f64,
    /// Episodes of linear decay (default: 4000).
    pub epsilon_decay: u64,
    /// Episodes between copies of the network into the target network (default: 50).
    pub target_update: u64,
    /// Minibatch updates after each episode (default: 100).
    pub train_batches: u64,
    /// Minibatch size (default: 100).
    pub batch_size: usize,
    /// Replay memory capacity, shared with the imitation data (default: 100000).
    pub capacity: usize,
    /// Discount per second; one step discounts by `gamma^(Δt·v_pref)` (default: 0.9).
    pub gamma: f64,
    /// SGD learning rate (default: 0.001).
    pub learning_rate: f64,
    /// SGD momentum (default: 0.9).
    pub momentum: f64,
}

impl Default for RlConfig {
    fn default() -> Self {
        Self {
            episodes: 10000,
            epsilon_start: 0.5,
            epsilon_end: 0.1,
            epsilon_decay: 4000,
            target_update: 50,
            train_batches: 100,
            batch_size: 100,
            capacity: 100_000,
            gamma: 0.9,
            learning_rate: 0.001,
            momentum: 0.9,
        }
    }
}

/// Checkpoints and evaluations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SarlLog {
    /// RL episodes between checkpoints (default: 100; also after the imitation phase).
    pub checkpoint_every: u64,
    /// RL episodes between evaluations (default: 1000; 0: never).
    pub eval_every: u64,
    /// Trials per setting of each evaluation (default: 50).
    pub eval_trials: u64,
    /// Scene seed of the evaluations (default: 1000; Table I uses 0).
    pub eval_seed: u64,
}

impl Default for SarlLog {
    fn default() -> Self {
        Self {
            checkpoint_every: 100,
            eval_every: 1000,
            eval_trials: 50,
            eval_seed: 1000,
        }
    }
}

/// A whole SARL run (default: `configs/train/sarl.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SarlConfig {
    /// Always `sarl` (what `cargo xtask train` dispatches on).
    pub algorithm: String,
    /// Model name (default: `sarl`, Table I's row).
    pub name: String,
    /// Master seed (default: 1).
    pub seed: u64,
    /// Where it trains.
    pub world: SarlWorld,
    /// Imitation phase.
    pub il: IlConfig,
    /// Reinforcement phase.
    pub rl: RlConfig,
    /// How it acts by lookahead, in training and wherever its model acts (default: the
    /// authors' fork: pedestrians at constant velocity, every candidate bootstrapped).
    pub lookahead: eval::LookaheadMode,
    /// The value network: SARL's (the policy crate's network; SARL reads only its value).
    pub net: NetConfig,
    /// Checkpoints and evaluations.
    pub log: SarlLog,
}

impl Default for SarlConfig {
    fn default() -> Self {
        Self {
            algorithm: "sarl".into(),
            name: "sarl".into(),
            seed: 1,
            world: SarlWorld::default(),
            il: IlConfig::default(),
            rl: RlConfig::default(),
            lookahead: eval::LookaheadMode::default(),
            net: NetConfig::default(),
            log: SarlLog::default(),
        }
    }
}

pub(crate) use trainer::invalid;

impl groupnav_files::TomlConfig for SarlConfig {
    type Error = crate::Error;

    fn check(&self, origin: &Path) -> Result<()> {
        self.validate(origin)
    }
}

impl SarlConfig {
    /// Checks every value, naming the first wrong field.
    pub fn validate(&self, origin: &Path) -> Result<()> {
        let bad = |field: &str, why: String| Err(invalid(origin, field, why));
        if self.algorithm != "sarl" {
            return bad(
                "algorithm",
                format!("= {:?}, expected \"sarl\"", self.algorithm),
            );
        }
        if self.il.batch_size == 0 || self.rl.batch_size == 0 {
            return bad(
                "il.batch_size",
                "and rl.batch_size must be at least 1".into(),
            );
        }
        if self.rl.batch_size > self.rl.capacity {
            return bad(
                "rl.batch_size",
                format!(
                    "= {} is more than rl.capacity = {}",
                    self.rl.batch_size, self.rl.capacity
                ),
            );
        }
        if self.rl.target_update == 0 {
            return bad("rl.target_update", "must be at least 1".into());
        }
        for (field, v, lo, hi) in [
            ("rl.epsilon_start", self.rl.epsilon_start, 0.0, 1.0),
            ("rl.epsilon_end", self.rl.epsilon_end, 0.0, 1.0),
            ("rl.gamma", self.rl.gamma, 0.0, 1.0),
            ("il.momentum", self.il.momentum, 0.0, 1.0),
            ("rl.momentum", self.rl.momentum, 0.0, 1.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(field, format!("= {v} must be in [{lo}, {hi}]"));
            }
        }
        for (field, v) in [
            ("il.learning_rate", self.il.learning_rate),
            ("rl.learning_rate", self.rl.learning_rate),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("= {v} must be finite and > 0"));
            }
        }
        if self.world.settings.is_empty() {
            return bad("world.settings", "needs at least one setting".into());
        }
        for s in &self.world.settings {
            eval::Setting::parse(s).map_err(|why| invalid(origin, "world.settings", why))?;
        }
        if self.log.checkpoint_every == 0 {
            return bad("log.checkpoint_every", "must be at least 1".into());
        }
        self.net.validate().map_err(|e| invalid(origin, "net", e))?;
        Ok(())
    }

    /// The rule its model acts by: the lookahead mode, `rl.gamma`, the training reward and
    /// `world.actions` (the trainer records the training world's action space in its place
    /// when that is unset, [`crate::SarlTrainer::rule`]).
    pub fn lookahead_rule(&self) -> eval::LookaheadRule {
        eval::LookaheadRule {
            gamma: self.rl.gamma,
            mode: self.lookahead,
            reward: self.world.reward.clone(),
            actions: self.world.actions.clone(),
        }
    }

    /// The environment config of each setting: `base` with this config's reward, action
    /// space and the network's row count.
    pub fn setting_configs(&self, base: &crowdnav::EnvConfig) -> Result<Vec<crowdnav::EnvConfig>> {
        let mut base = base.clone();
        if let Some(a) = &self.world.actions {
            base.actions = a.clone();
        }
        setting_configs(&self.world.settings, &self.world.reward, &self.net, &base)
    }
}

/// `base` per setting, with `reward` and `net.max_humans` rows, checked against the network.
pub(crate) fn setting_configs(
    settings: &[String],
    reward: &RewardConfig,
    net: &NetConfig,
    base: &crowdnav::EnvConfig,
) -> Result<Vec<crowdnav::EnvConfig>> {
    let mut base = base.clone();
    base.reward = reward.clone();
    trainer::setting_configs(settings, net, &base)
}
