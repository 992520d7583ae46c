//! `baselines`: the trainers of the paper's baselines, beside `ppo` (layer 4).
//!
//! - SARL (Chen et al. 2019): [`SarlTrainer`], CrowdNav's imitation learning from ORCA then
//!   deep V-learning, acting by one-step lookahead ([`eval::ValueLookahead`]).
//! - SocialNCE (Liu et al. 2021): [`SnceTrainer`], demonstrations from a SARL expert
//!   ([`demos`]), behaviour cloning of the SAIL student with and without the Social-NCE
//!   contrastive loss (event sampling), acting directly ([`eval::SailPolicy`]).
//!
//! It depends on `crowdnav`, `policy` and `eval`, never on `ppo`. Every random draw comes
//! from a stream named by its purpose and counter, so checkpoints resume exactly.
#![warn(missing_docs)]

pub mod demos;
mod error;
pub mod memory;
pub mod plateau;
mod sarl;
mod sarl_checkpoint;
mod sarl_config;
pub mod sgd;
mod snce;
mod snce_checkpoint;
mod snce_config;
mod toml_file;
mod value_fit;

pub use error::{Error, Result};
pub use sarl::{EpisodeLog, Progress, SarlTrainer};
pub use sarl_config::{
    IlConfig, RlConfig, SarlConfig, SarlLog, SarlWorld, authors_reward, crowdnav_actions,
    crowdnav_reward,
};
pub use snce::{EpochLog, SnceProgress, SnceTrainer};
pub use snce_config::{BcConfig, ContrastConfig, DataConfig, SnceConfig, SnceLog, SnceWorld};
