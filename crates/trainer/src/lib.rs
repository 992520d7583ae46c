//! `trainer`: what groupnav's trainers share, written once (layer 4, beneath `ppo` and
//! `baselines`): their error type ([`Error`], the one error that crosses from a trainer to
//! the training driver) and the reading and writing of their checkpoint files
//! ([`checkpoint`]; the format itself is `groupnav_files::checkpoint`), and their training
//! settings as environment configs ([`setting_configs`]).
#![warn(missing_docs)]

pub mod checkpoint;
mod error;
mod saves;
mod settings;

pub use error::{Error, Result, invalid};
pub use saves::{Resumes, Saves};
pub use settings::{scenario_fits, setting_configs};
