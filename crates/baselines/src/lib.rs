//! `baselines`: the trainers of the paper's baselines, beside `ppo` (layer 4).
//!
//! - SARL (Chen et al. 2019): [`SarlTrainer`], CrowdNav's imitation learning from ORCA then
//!   deep V-learning, acting by one-step lookahead ([`eval::ValueLookahead`]).
//!
//! It depends on `crowdnav`, `policy` and `eval`, never on `ppo`.
#![warn(missing_docs)]

mod error;
pub mod memory;
mod sarl;
mod sarl_checkpoint;
mod sarl_config;
pub mod sgd;
mod value_fit;

pub use error::{Error, Result};
pub use sarl::{EpisodeLog, Progress, SarlTrainer};
pub use sarl_config::{IlConfig, RlConfig, SarlConfig, SarlLog, SarlWorld, crowdnav_reward};
