//! Why a training run could not start or go on.

use std::path::PathBuf;

/// A training run's error; every variant names the file or field it is about.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The run folder does not fit the request (a run already there, no checkpoint to
    /// resume).
    #[error("{path}: {why}")]
    RunDir {
        /// The folder.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// A file could not be read or written.
    #[error("{path}: {why}")]
    File {
        /// The file.
        path: PathBuf,
        /// The cause.
        why: String,
    },
    /// The trainer stopped (a NaN, a failing environment); the last checkpoint is kept.
    #[error(
        "training stopped; the last checkpoint in {out} is kept (resume with --resume): {source}"
    )]
    Stopped {
        /// The run folder.
        out: PathBuf,
        /// Why.
        source: Box<Error>,
    },
    /// A stage of a job (`pipeline`) failed.
    #[error("stage `{stage}`: {source}")]
    Stage {
        /// The stage's name.
        stage: String,
        /// Why.
        source: Box<Error>,
    },
    /// The trainer (PPO, SARL or SocialNCE) failed.
    #[error(transparent)]
    Trainer(#[from] trainer::Error),
    /// The environment config failed.
    #[error(transparent)]
    Env(#[from] crowdnav::Error),
    /// The curve could not be drawn.
    #[error(transparent)]
    Figure(#[from] groupnav_viz::Error),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// A bad training config (unreadable, unknown algorithm, a wrong field): the trainers' own
/// `trainer::Error::Config`.
pub(crate) fn config(path: impl Into<std::path::PathBuf>, message: impl Into<String>) -> Error {
    Error::Trainer(trainer::Error::Config {
        path: path.into(),
        message: message.into(),
    })
}

/// An error of the file at `path`.
pub(crate) fn file(path: &std::path::Path, why: impl std::fmt::Display) -> Error {
    Error::File {
        path: path.to_path_buf(),
        why: why.to_string(),
    }
}
