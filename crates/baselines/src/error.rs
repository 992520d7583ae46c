//! The baseline trainers' errors: the trainers' one error type (`trainer::Error`).

pub use trainer::{Error, Result};
