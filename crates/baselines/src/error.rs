//! The baseline trainers' errors.

use std::path::PathBuf;

/// Why training could not go on.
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
        /// Where (phase and counter).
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
