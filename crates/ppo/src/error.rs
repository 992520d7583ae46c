//! The trainer's errors: the trainers' one error type (`trainer::Error`).

pub use trainer::{Error, Result};
