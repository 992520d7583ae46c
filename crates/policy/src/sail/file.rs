//! SAIL model files: safetensors with every tensor under its name and, in the metadata,
//! the student's config, the model's name and what the trainer adds (written atomically).
//! [`format_of`] tells a caller which kind of model a file holds.

use std::path::Path;

use serde::{Deserialize, Serialize};

use crate::Result;
use groupnav_files::write_atomic;

use crate::model_file::{file_error, model_bytes, read_flat, read_metadata};
use crate::sail::{SailConfig, SailNet};

/// The format written in [`SailInfo::format`].
pub const FORMAT: &str = "groupnav-sail/1";

/// What a SAIL model file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct SailInfo {
    /// Always [`FORMAT`].
    pub format: String,
    /// The model's name (Table I's row).
    pub name: String,
    /// The network it holds.
    pub sail: SailConfig,
    /// What trained it.
    #[serde(default)]
    pub extra: serde_json::Value,
}

/// The `format` a groupnav model file declares (`groupnav-policy/1` or
/// `groupnav-sail/1`), read from its header alone.
pub fn format_of(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| file_error(path, e.to_string()))?;
    read_metadata(&bytes, path)?
        .get("format")
        .and_then(|f| f.as_str())
        .map(str::to_owned)
        .ok_or_else(|| file_error(path, "metadata has no format"))
}

/// Writes `net` named `name` to `path` atomically.
pub fn save(net: &SailNet, name: &str, extra: serde_json::Value, path: &Path) -> Result<()> {
    let info = SailInfo {
        format: FORMAT.to_owned(),
        name: name.to_owned(),
        sail: net.config().clone(),
        extra,
    };
    let out = model_bytes(&net.flat()?, net.tensors(), &info, path)?;
    write_atomic(path, &out).map_err(|e| file_error(path, e.to_string()))
}

/// Reads a SAIL model file.
pub fn load(path: &Path) -> Result<(SailNet, SailInfo)> {
    let bytes = std::fs::read(path).map_err(|e| file_error(path, e.to_string()))?;
    let info: SailInfo = serde_json::from_value(read_metadata(&bytes, path)?)
        .map_err(|e| file_error(path, format!("bad `groupnav` metadata: {e}")))?;
    if info.format != FORMAT {
        return Err(file_error(
            path,
            format!("format `{}`, expected `{FORMAT}`", info.format),
        ));
    }
    info.sail
        .validate()
        .map_err(|e| file_error(path, e.to_string()))?;
    let (layout, size) = info.sail.tensors();
    let flat = read_flat(&bytes, &layout, size, path)?;
    Ok((SailNet::from_flat(info.sail.clone(), flat)?, info))
}
