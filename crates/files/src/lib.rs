//! `groupnav-files`: the file chores every groupnav layer shares, written once.
//!
//! - [`write_atomic`]: a synced temporary sibling, then a rename, so that a reader never
//!   sees half a file and an interrupted write loses nothing already written;
//! - [`config`]: TOML configs read and checked with errors that name the file (and, through
//!   the caller's check, the field): [`load_config`], [`parse_config`];
//! - [`checkpoint`]: the trainers' checkpoint format (named F32 tensors and one JSON
//!   metadata entry, checked against the run being resumed);
//! - [`f32_to_le_bytes`] / [`f32_from_le_bytes`]: safetensors' F32 layout.
//!
//! Layer 0: no workspace dependency, no candle.
#![warn(missing_docs)]

pub mod checkpoint;
pub mod config;

use std::path::Path;

pub use config::{ConfigError, TomlConfig, load_config, parse_config};

/// Writes `bytes` to `path` atomically: a synced temporary sibling `.NAME.tmp`, then a
/// rename, so a reader never sees half a file and an interrupted write loses nothing.
pub fn write_atomic(path: &Path, bytes: &[u8]) -> std::io::Result<()> {
    use std::io::Write;
    let name = path.file_name().and_then(|n| n.to_str()).ok_or_else(|| {
        std::io::Error::new(std::io::ErrorKind::InvalidInput, "path has no file name")
    })?;
    let tmp = path.with_file_name(format!(".{name}.tmp"));
    let mut f = std::fs::File::create(&tmp)?;
    f.write_all(bytes)?;
    f.sync_all()?;
    std::fs::rename(&tmp, path)
}

/// `values` as little-endian bytes (safetensors' F32 layout).
pub fn f32_to_le_bytes(values: &[f32]) -> Vec<u8> {
    values.iter().flat_map(|x| x.to_le_bytes()).collect()
}

/// Little-endian F32 bytes back to values (a trailing partial value is ignored).
pub fn f32_from_le_bytes(data: &[u8]) -> Vec<f32> {
    data.chunks_exact(4)
        .map(|c| f32::from_le_bytes([c[0], c[1], c[2], c[3]]))
        .collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn an_atomic_write_replaces_the_file_and_leaves_no_temporary() {
        let dir = std::env::temp_dir().join(format!("groupnav-files-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("x.bin");
        write_atomic(&path, b"first").unwrap();
        write_atomic(&path, b"second").unwrap();
        assert_eq!(std::fs::read(&path).unwrap(), b"second");
        assert!(!dir.join(".x.bin.tmp").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }

    #[test]
    fn f32_bytes_round_trip() {
        let v = [0.0f32, -1.5, f32::MAX, 1e-38];
        assert_eq!(f32_from_le_bytes(&f32_to_le_bytes(&v)), v);
    }
}
