//! Reading and writing the trainers' checkpoint files: atomic writes, and read errors that
//! name the file. What each trainer stores is said in its own checkpoint module; the format
//! is `groupnav_files::checkpoint`.

use std::path::Path;

use crate::{Error, Result};

/// A checkpoint error of the file at `path`.
pub fn bad(path: &Path, why: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// Writes a checkpoint's bytes to `path` atomically (a temporary sibling, then a rename).
pub fn write(path: &Path, bytes: &[u8]) -> Result<()> {
    groupnav_files::write_atomic(path, bytes).map_err(|source| Error::Io {
        path: path.to_path_buf(),
        source,
    })
}

/// A checkpoint file's bytes.
pub fn read(path: &Path) -> Result<Vec<u8>> {
    std::fs::read(path).map_err(|e| bad(path, e.to_string()))
}
