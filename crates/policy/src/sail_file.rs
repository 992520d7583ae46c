//! SAIL model files: safetensors with every tensor under its name and, in the metadata,
//! the student's config, the model's name and what the trainer adds (written atomically).
//! [`format_of`] tells a caller which kind of model a file holds.

use std::collections::HashMap;
use std::path::Path;

use safetensors::tensor::{Dtype, TensorView};
use serde::{Deserialize, Serialize};

use crate::file::{f32_from_le_bytes, f32_to_le_bytes, write_atomic};
use crate::sail::{SailConfig, SailNet};
use crate::{Error, Result};

const KEY: &str = "groupnav";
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

fn file_error(path: &Path, why: impl Into<String>) -> Error {
    Error::ModelFile {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// The `format` a groupnav model file declares (`groupnav-policy/1` or
/// `groupnav-sail/1`), read from its header alone.
pub fn format_of(path: &Path) -> Result<String> {
    let bytes = std::fs::read(path).map_err(|e| file_error(path, e.to_string()))?;
    let (_, meta) = safetensors::SafeTensors::read_metadata(&bytes)
        .map_err(|e| file_error(path, format!("not a safetensors file ({e})")))?;
    let json = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(KEY))
        .ok_or_else(|| file_error(path, format!("no `{KEY}` metadata: not a groupnav model")))?;
    let v: serde_json::Value = serde_json::from_str(json)
        .map_err(|e| file_error(path, format!("bad `{KEY}` metadata: {e}")))?;
    v.get("format")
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
    let bytes = f32_to_le_bytes(&net.flat()?);
    let mut views = Vec::new();
    for (tname, shape, at) in net.tensors() {
        let len: usize = shape.iter().product();
        let view = TensorView::new(Dtype::F32, shape.clone(), &bytes[at * 4..(at + len) * 4])
            .map_err(|e| file_error(path, e.to_string()))?;
        views.push((tname.clone(), view));
    }
    let mut meta = HashMap::new();
    meta.insert(
        KEY.to_owned(),
        serde_json::to_string(&info).expect("model info serialises"),
    );
    let out =
        safetensors::serialize(views, Some(meta)).map_err(|e| file_error(path, e.to_string()))?;
    write_atomic(path, &out).map_err(|e| file_error(path, e.to_string()))
}

/// Reads a SAIL model file.
pub fn load(path: &Path) -> Result<(SailNet, SailInfo)> {
    let bytes = std::fs::read(path).map_err(|e| file_error(path, e.to_string()))?;
    let (_, meta) = safetensors::SafeTensors::read_metadata(&bytes)
        .map_err(|e| file_error(path, format!("not a safetensors file ({e})")))?;
    let json = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(KEY))
        .ok_or_else(|| file_error(path, format!("no `{KEY}` metadata: not a groupnav model")))?;
    let info: SailInfo = serde_json::from_str(json)
        .map_err(|e| file_error(path, format!("bad `{KEY}` metadata: {e}")))?;
    if info.format != FORMAT {
        return Err(file_error(
            path,
            format!("format `{}`, expected `{FORMAT}`", info.format),
        ));
    }
    info.sail
        .validate()
        .map_err(|e| file_error(path, e.to_string()))?;
    let tensors = safetensors::SafeTensors::deserialize(&bytes)
        .map_err(|e| file_error(path, format!("corrupt tensors ({e})")))?;
    let (layout, size) = info.sail.tensors();
    let mut flat = vec![0f32; size];
    for (name, shape, at) in &layout {
        let t = tensors
            .tensor(name)
            .map_err(|_| file_error(path, format!("tensor `{name}` missing")))?;
        if t.dtype() != Dtype::F32 || t.shape() != shape.as_slice() {
            return Err(file_error(
                path,
                format!(
                    "tensor `{name}` is {:?} {:?}, expected F32 {shape:?}",
                    t.dtype(),
                    t.shape()
                ),
            ));
        }
        let len: usize = shape.iter().product();
        flat[*at..at + len].copy_from_slice(&f32_from_le_bytes(t.data()));
    }
    if let Some(bad) = flat.iter().position(|x| !x.is_finite()) {
        return Err(file_error(path, format!("parameter {bad} is not finite")));
    }
    Ok((SailNet::from_flat(info.sail.clone(), flat)?, info))
}
