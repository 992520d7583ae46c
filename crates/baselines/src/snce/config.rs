//! SocialNCE's training config (`configs/train/socialnce.toml`, `socialnce_nocl.toml`):
//! demonstrations from a trained SARL expert (the authors' `demonstrate.config`), behaviour
//! cloning of the SAIL student (their `imitate.py` as `run_snce.sh` / `run_vanilla.sh` run
//! it) and the Social-NCE contrastive loss with event sampling.

use std::path::{Path, PathBuf};

use crowdnav::RewardConfig;
use policy::sail::SailConfig;
use serde::{Deserialize, Serialize};

use crate::Result;
use crate::sarl::config::{authors_reward, invalid};

/// The demonstrations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct DataConfig {
    /// The expert: a SARL model file, relative to the workspace root (default:
    /// `models/sarl.safetensors`).
    pub expert: PathBuf,
    /// Episodes (default: 10000); all are kept.
    pub episodes: u64,
    /// Uniform noise in ±`noise` m/s on each component of the executed velocity; the
    /// expert's clean action is the label (default: 0.2).
    pub noise: f64,
    /// Share of the first 70% of the frames used for training (default: 0.5).
    pub percent_label: f64,
    /// Share of the frames, the last ones, held out for validation (default: 0.3).
    pub validation: f64,
    /// Discount per second of the frames' values; frames of value ≤ 0 are dropped
    /// (default: 0.9).
    pub gamma: f64,
}

impl Default for DataConfig {
    fn default() -> Self {
        Self {
            expert: PathBuf::from("models/sarl.safetensors"),
            episodes: 10000,
            noise: 0.2,
            percent_label: 0.5,
            validation: 0.3,
            gamma: 0.9,
        }
    }
}

/// Behaviour cloning.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct BcConfig {
    /// Epochs (default: 200).
    pub epochs: u64,
    /// Minibatch size (default: 128).
    pub batch_size: usize,
    /// Adam learning rate (default: 1e-3).
    pub learning_rate: f64,
    /// ReduceLROnPlateau on the training loss: factor (default: 0.5).
    pub plateau_factor: f64,
    /// Epochs without relative improvement of `plateau_threshold` before a reduction
    /// (default: 20).
    pub plateau_patience: u64,
    /// Relative improvement that counts (default: 0.01).
    pub plateau_threshold: f64,
    /// Epochs after a reduction before counting again (default: 20).
    pub plateau_cooldown: u64,
    /// Lowest learning rate (default: 1e-5).
    pub min_learning_rate: f64,
}

impl Default for BcConfig {
    fn default() -> Self {
        Self {
            epochs: 200,
            batch_size: 128,
            learning_rate: 1e-3,
            plateau_factor: 0.5,
            plateau_patience: 20,
            plateau_threshold: 0.01,
            plateau_cooldown: 20,
            min_learning_rate: 1e-5,
        }
    }
}

/// The Social-NCE contrastive loss (event sampling).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ContrastConfig {
    /// Weight of the contrastive loss (default: 2.0; 0 is "SocialNCE w/o CL").
    pub weight: f64,
    /// Horizon H in steps (default: 4).
    pub horizon: usize,
    /// Temperature τ (default: 0.2).
    pub temperature: f64,
    /// Radius of the 8 negative offsets around each pedestrian, m (default: 0.6).
    pub min_separation: f64,
    /// Width of the uniform noise added to every sample, m (default: 0.05).
    pub noise_local: f64,
}

impl Default for ContrastConfig {
    fn default() -> Self {
        Self {
            weight: 2.0,
            horizon: 4,
            temperature: 0.2,
            min_separation: 0.6,
            noise_local: 0.05,
        }
    }
}

/// Evaluations.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SnceLog {
    /// Epochs between evaluations (default: 50; 0: only at the end).
    pub eval_every: u64,
    /// Trials per setting (default: 50).
    pub eval_trials: u64,
    /// Scene seed (default: 1000; Table I uses 0).
    pub eval_seed: u64,
}

impl Default for SnceLog {
    fn default() -> Self {
        Self {
            eval_every: 50,
            eval_trials: 50,
            eval_seed: 1000,
        }
    }
}

/// Where the demonstrations run: the expert acts in these settings (over its own action
/// space, as its model file records) and the reward gives the frames' values.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SnceWorld {
    /// Environment config file, relative to the workspace root (default:
    /// `configs/paper.toml`).
    pub env_config: PathBuf,
    /// Settings episodes cycle through (episode e runs setting e mod len; default: the
    /// paper's four).
    pub settings: Vec<String>,
    /// The reward, replacing the env config's (default: [`authors_reward`], SARL's).
    pub reward: RewardConfig,
}

impl Default for SnceWorld {
    fn default() -> Self {
        Self {
            env_config: PathBuf::from("configs/paper.toml"),
            settings: ["single/5", "single/10", "stochastic/5", "stochastic/10"]
                .map(String::from)
                .to_vec(),
            reward: authors_reward(),
        }
    }
}

/// A whole SocialNCE run (default: `configs/train/socialnce.toml`).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SnceConfig {
    /// Always `socialnce`.
    pub algorithm: String,
    /// Model name (default: `socialnce`; `socialnce-nocl` without the contrastive loss).
    pub name: String,
    /// Master seed (default: 1).
    pub seed: u64,
    /// Where the demonstrations run (the reward gives the frames' values).
    pub world: SnceWorld,
    /// Demonstrations.
    pub data: DataConfig,
    /// Behaviour cloning.
    pub bc: BcConfig,
    /// Contrastive loss.
    pub contrast: ContrastConfig,
    /// The student.
    pub net: SailConfig,
    /// Evaluations.
    pub log: SnceLog,
}

impl Default for SnceConfig {
    fn default() -> Self {
        Self {
            algorithm: "socialnce".into(),
            name: "socialnce".into(),
            seed: 1,
            world: SnceWorld::default(),
            data: DataConfig::default(),
            bc: BcConfig::default(),
            contrast: ContrastConfig::default(),
            net: SailConfig::default(),
            log: SnceLog::default(),
        }
    }
}

impl groupnav_files::TomlConfig for SnceConfig {
    type Error = crate::Error;

    fn check(&self, origin: &Path) -> Result<()> {
        self.validate(origin)
    }
}

impl SnceConfig {
    /// Checks every value, naming the first wrong field.
    pub fn validate(&self, origin: &Path) -> Result<()> {
        let bad = |field: &str, why: String| Err(invalid(origin, field, why));
        if self.algorithm != "socialnce" {
            return bad(
                "algorithm",
                format!("= {:?}, expected \"socialnce\"", self.algorithm),
            );
        }
        if self.data.episodes == 0 {
            return bad("data.episodes", "must be at least 1".into());
        }
        for (field, v, lo, hi) in [
            ("data.percent_label", self.data.percent_label, 0.0, 1.0),
            ("data.validation", self.data.validation, 0.0, 1.0),
            ("data.gamma", self.data.gamma, 0.0, 1.0),
            ("bc.plateau_factor", self.bc.plateau_factor, 0.0, 1.0),
            ("bc.plateau_threshold", self.bc.plateau_threshold, 0.0, 1.0),
        ] {
            if !(v.is_finite() && (lo..=hi).contains(&v)) {
                return bad(field, format!("= {v} must be in [{lo}, {hi}]"));
            }
        }
        for (field, v) in [
            ("bc.learning_rate", self.bc.learning_rate),
            ("contrast.temperature", self.contrast.temperature),
        ] {
            if !(v.is_finite() && v > 0.0) {
                return bad(field, format!("= {v} must be finite and > 0"));
            }
        }
        for (field, v) in [
            ("data.noise", self.data.noise),
            ("contrast.weight", self.contrast.weight),
            ("contrast.min_separation", self.contrast.min_separation),
            ("contrast.noise_local", self.contrast.noise_local),
            ("bc.min_learning_rate", self.bc.min_learning_rate),
        ] {
            if !(v.is_finite() && v >= 0.0) {
                return bad(field, format!("= {v} must be finite and >= 0"));
            }
        }
        if self.bc.batch_size == 0 {
            return bad("bc.batch_size", "must be at least 1".into());
        }
        if self.contrast.horizon == 0 {
            return bad("contrast.horizon", "must be at least 1".into());
        }
        if self.world.settings.is_empty() {
            return bad("world.settings", "needs at least one setting".into());
        }
        for s in &self.world.settings {
            eval::Setting::parse(s).map_err(|why| invalid(origin, "world.settings", why))?;
        }
        self.net.validate().map_err(|e| invalid(origin, "net", e))?;
        Ok(())
    }
}
