//! What the training driver asks of every trainer beside its units of work: its files.

use std::path::Path;

use crate::Result;

/// A trainer's files: the checkpoint a run resumes from and the model it ships.
pub trait Saves {
    /// Writes a checkpoint to `path` atomically.
    fn save_checkpoint(&self, path: &Path) -> Result<()>;

    /// Writes the model to `path` with `extra` in its metadata.
    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()>;
}
