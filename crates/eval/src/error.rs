//! The crate's error type.

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Why an evaluation could not run.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum Error {
    /// The environment rejected a configuration, scene or action.
    #[error(transparent)]
    Env(#[from] crowdnav::Error),
    /// A policy name that is not known.
    #[error("unknown policy `{name}` (built-ins: straight, orca, social-force; or learned=PATH)")]
    UnknownPolicy {
        /// The name given.
        name: String,
    },
    /// A model file that cannot act here: missing, corrupt, or not fitting the world.
    #[error("model file {}: {message}", path.display())]
    Model {
        /// The file.
        path: std::path::PathBuf,
        /// What is wrong.
        message: String,
    },
    /// A t-test needs at least two values per sample.
    #[error("a t-test needs at least two values in each sample (got {a} and {b})")]
    TooFewValues {
        /// Size of the first sample.
        a: usize,
        /// Size of the second sample.
        b: usize,
    },
}
