//! `ppo`: the paper's trainer, proximal policy optimisation (Schulman et al. 2017) with the
//! Atari hyperparameters except windows of 16 steps and 64 windows per batch, on the
//! crowdnav environments and the `policy` network.
//!
//! Layer 5: it depends on `trainer` (its error and checkpoint files), `crowdnav` (the
//! environments, their vector and the observation), `policy` and `eval` (periodic
//! evaluations). File output beyond checkpoints and models is the caller's.
//!
//! - [`TrainConfig`]: every hyperparameter, `configs/train/*.toml`.
//! - [`Trainer`]: rollouts, GAE ([`gae::gae`]), the clipped update with Adam
//!   ([`adam::Adam`]), evaluations, checkpoints that resume bit-identically.
#![warn(missing_docs)]

pub use policy::adam;
mod checkpoint;
mod config;
mod error;
pub mod gae;
mod rollout;
mod trainer;
mod update;

pub use ::trainer::{Resumes, Saves};
pub use config::{LogConfig, PpoConfig, TrainConfig, WorldConfig, parse_setting};
pub use error::{Error, Result};
pub use groupnav_files::TomlConfig;
pub use trainer::{IterationLog, Trainer, setting_configs};
pub use update::{UpdateParts, UpdateStats};
