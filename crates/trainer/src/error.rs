//! The trainers' error: every variant names the file, field or step it is about.

use std::path::{Path, PathBuf};

use groupnav_files::ConfigError;

/// Why training could not start or go on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A bad training config.
    #[error("training config {path}: {message}")]
    Config {
        /// The file.
        path: PathBuf,
        /// What is wrong, naming the field.
        message: String,
    },
    /// A bad checkpoint, or one that does not belong to this run.
    #[error("checkpoint {path}: {why}")]
    Checkpoint {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// The loss, a gradient or the parameters became NaN or infinite.
    #[error("{at}: the {what} is not finite; training stopped (the last checkpoint is kept)")]
    NonFinite {
        /// Where (phase and counter, e.g. `iteration 12`).
        at: String,
        /// What went non-finite.
        what: &'static str,
    },
    /// The environment failed.
    #[error(transparent)]
    Env(#[from] crowdnav::Error),
    /// The network failed.
    #[error(transparent)]
    Policy(#[from] policy::Error),
    /// The evaluation failed.
    #[error(transparent)]
    Eval(#[from] eval::Error),
    /// candle failed.
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
    /// A file could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: PathBuf,
        /// The cause.
        source: std::io::Error,
    },
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

impl From<ConfigError> for Error {
    fn from(e: ConfigError) -> Self {
        let message = match &e {
            ConfigError::Io { source, .. } => source.to_string(),
            ConfigError::Parse { message, .. } => message.clone(),
        };
        Error::Config {
            path: e.path().to_path_buf(),
            message,
        }
    }
}

/// A config error of `field` in the file `origin`.
pub fn invalid(origin: &Path, field: &str, why: impl std::fmt::Display) -> Error {
    Error::Config {
        path: origin.to_path_buf(),
        message: format!("`{field}` {why}"),
    }
}
