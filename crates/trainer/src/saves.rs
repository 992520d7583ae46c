//! What the training driver asks of every trainer beside its units of work: its files.

use std::path::Path;

use crate::Result;

/// A trainer's files: the checkpoint a run resumes from and the model it ships.
pub trait Saves {
    /// The checkpoint's bytes (its format is the trainer's own checkpoint module's).
    fn checkpoint_bytes(&self) -> Result<Vec<u8>>;

    /// Writes the model to `path` with `extra` in its metadata.
    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()>;

    /// Writes a checkpoint to `path` atomically (a temporary sibling, then a rename).
    fn save_checkpoint(&self, path: &Path) -> Result<()> {
        crate::checkpoint::write(path, &self.checkpoint_bytes()?)
    }
}
