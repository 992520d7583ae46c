//! The policy crate's errors.

use std::path::PathBuf;

/// Everything that can go wrong building, running, saving or loading a network.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A network size out of range.
    #[error("network config: `{field}` {why}")]
    InvalidConfig {
        /// The field.
        field: &'static str,
        /// What is wrong with it.
        why: String,
    },
    /// An input of the wrong shape.
    #[error("{what}: expected {expected}, got {got}")]
    Shape {
        /// Which input.
        what: &'static str,
        /// The expected shape.
        expected: String,
        /// The shape given.
        got: String,
    },
    /// A model file that cannot be read or does not fit.
    #[error("model file {path}: {why}")]
    ModelFile {
        /// The file.
        path: PathBuf,
        /// What is wrong.
        why: String,
    },
    /// An error of candle.
    #[error(transparent)]
    Candle(#[from] candle_core::Error),
}

/// `Result` with [`Error`].
pub type Result<T, E = Error> = std::result::Result<T, E>;
