//! The deployment layer's errors: bad parameters and bad input name the value.

/// What can go wrong between a tracker's poses and a command.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A parameter out of its range.
    #[error("{name} = {value}: {expected}")]
    Parameter {
        /// The parameter.
        name: &'static str,
        /// Its value.
        value: f64,
        /// What it must be.
        expected: &'static str,
    },
    /// A non-finite number in the input (a pose, a time): never passed on.
    #[error("{what} = {value}: must be finite")]
    NonFinite {
        /// Which input.
        what: String,
        /// Its value.
        value: f64,
    },
    /// The same track twice in one update.
    #[error("track {id} appears twice in one update")]
    DuplicateTrack {
        /// The track.
        id: u64,
    },
    /// More pedestrians than a model reads, or none where one is needed.
    #[error("{0}")]
    Observation(String),
    /// The environment or the policy refused.
    #[error(transparent)]
    Eval(#[from] eval::Error),
}

impl From<crowdnav::Error> for Error {
    fn from(e: crowdnav::Error) -> Self {
        Error::Eval(eval::Error::Env(e))
    }
}

/// The deployment layer's result.
pub type Result<T> = std::result::Result<T, Error>;
