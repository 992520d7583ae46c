//! What the training driver asks of every trainer beside its units of work: its files,
//! and (where resuming needs nothing but the run's config and world) its resume.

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

/// A trainer that resumes from its checkpoint with exactly its run's config and world
/// (PPO, SARL; SocialNCE's resume also takes its expert).
pub trait Resumes: Sized {
    /// The run's config, which the checkpoint's must equal.
    type Config;

    /// Resumes from a checkpoint's bytes; `path` names them in errors.
    fn resume_from_bytes(
        cfg: Self::Config,
        base: &crowdnav::EnvConfig,
        bytes: &[u8],
        path: &Path,
    ) -> Result<Self>;

    /// Resumes from the checkpoint file at `path`.
    fn resume(cfg: Self::Config, base: &crowdnav::EnvConfig, path: &Path) -> Result<Self> {
        Self::resume_from_bytes(cfg, base, &crate::checkpoint::read(path)?, path)
    }
}
