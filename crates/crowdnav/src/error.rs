//! The crate's error type: what configuration, scene sampling or an action can reject.

use crate::Real;

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why an environment could not be configured, reset or stepped.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// A configuration value is out of its range.
    #[error("config field `{field}` = {value}: {expected}")]
    InvalidConfig {
        /// Dotted path of the field, e.g. `reward.d_coll`.
        field: &'static str,
        /// The value given.
        value: Real,
        /// What it should be.
        expected: String,
    },
    /// A configuration file could not be read, or is not valid TOML for this config (the
    /// message names the file, line, column and key).
    #[error(transparent)]
    Config(#[from] groupnav_files::ConfigError),
    /// The sampler could not place every pedestrian without overlap.
    #[error(
        "cannot place {n_humans} pedestrians without overlap after {attempts} attempts (episode {episode}): the scene is too crowded"
    )]
    SceneTooCrowded {
        /// Pedestrians requested.
        n_humans: usize,
        /// Placement attempts made.
        attempts: usize,
        /// Episode index.
        episode: u64,
    },
    /// A scripted scene's entry is out of range or cannot be built (placement, free path).
    #[error("{field}: {message}")]
    Scenario {
        /// Dotted path of the entry, e.g. `scenario.pedestrians[2].spawn` or `scene.walls[0]`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A config file's values are wrong: the file, then the field.
    #[error("config {path}: {source}")]
    InFile {
        /// The file, or where the text came from.
        path: std::path::PathBuf,
        /// What is wrong.
        source: Box<Error>,
    },
    /// A discrete action index outside `0..n_actions`.
    #[error("action index {index} is out of range (the action space has {n_actions} actions)")]
    ActionOutOfRange {
        /// The index given.
        index: usize,
        /// Number of actions.
        n_actions: usize,
    },
    /// The simulator rejected the scene (a bug in the sampler if it happens).
    #[error(transparent)]
    Sim(#[from] socialforce::Error),
}
