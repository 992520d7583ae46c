//! `baselines`: the trainers of the paper's baselines, beside `ppo` (layer 5).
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

mod error;
mod sarl;
mod snce;

pub use error::{Error, Result};
pub use groupnav_files::TomlConfig;
pub use sarl::config::{
    IlConfig, RlConfig, SarlConfig, SarlLog, SarlWorld, authors_reward, crowdnav_actions,
    crowdnav_reward,
};
pub use sarl::{EpisodeLog, Progress, SarlTrainer};
pub use sarl::{memory, sgd};
pub use snce::config::{BcConfig, ContrastConfig, DataConfig, SnceConfig, SnceLog, SnceWorld};
pub use snce::{EpochLog, SnceProgress, SnceTrainer};
pub use snce::{demos, plateau};
pub use trainer::{Resumes, Saves};
