//! What every model file of groupnav shares (the actor-critic's and the SAIL student's):
//! safetensors with every tensor under its layout name and one JSON metadata entry under
//! `groupnav`, read back with errors that name the file.

use std::collections::HashMap;
use std::path::Path;

use groupnav_files::{f32_from_le_bytes, f32_to_le_bytes};
use safetensors::tensor::{Dtype, TensorView};
use serde::Serialize;

use crate::{Error, ParamSpec, Result};

/// The metadata key under which a model file's JSON is stored.
pub(crate) const KEY: &str = "groupnav";

pub(crate) fn file_error(path: &Path, why: impl Into<String>) -> Error {
    Error::ModelFile {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

/// A model file's bytes: every tensor of `specs` from `flat` under its name, F32, and
/// `info` as the `groupnav` metadata; `path` names it in errors.
pub(crate) fn model_bytes(
    flat: &[f32],
    specs: &[ParamSpec],
    info: &impl Serialize,
    path: &Path,
) -> Result<Vec<u8>> {
    let bytes = f32_to_le_bytes(flat);
    let mut views = Vec::new();
    for p in specs {
        let data = &bytes[p.offset * 4..(p.offset + p.len()) * 4];
        let view = TensorView::new(Dtype::F32, p.shape.clone(), data)
            .map_err(|e| file_error(path, e.to_string()))?;
        views.push((p.name.clone(), view));
    }
    let mut meta = HashMap::new();
    meta.insert(
        KEY.to_owned(),
        serde_json::to_string(info).expect("model info serialises"),
    );
    safetensors::serialize(views, Some(meta)).map_err(|e| file_error(path, e.to_string()))
}

/// A groupnav model file's `groupnav` metadata, from its header alone.
pub(crate) fn read_metadata(bytes: &[u8], path: &Path) -> Result<serde_json::Value> {
    let (_, meta) = safetensors::SafeTensors::read_metadata(bytes)
        .map_err(|e| file_error(path, format!("not a safetensors file ({e})")))?;
    let json = meta
        .metadata()
        .as_ref()
        .and_then(|m| m.get(KEY))
        .ok_or_else(|| file_error(path, format!("no `{KEY}` metadata: not a groupnav model")))?;
    serde_json::from_str(json).map_err(|e| file_error(path, format!("bad `{KEY}` metadata: {e}")))
}

/// The flat parameters (`size` values) of a model file whose tensors are `specs`: every
/// tensor present, F32, of its shape, and every value finite.
pub(crate) fn read_flat(
    bytes: &[u8],
    specs: &[ParamSpec],
    size: usize,
    path: &Path,
) -> Result<Vec<f32>> {
    let tensors = safetensors::SafeTensors::deserialize(bytes)
        .map_err(|e| file_error(path, format!("corrupt tensors ({e})")))?;
    let mut flat = vec![0f32; size];
    for p in specs {
        let t = tensors
            .tensor(&p.name)
            .map_err(|_| file_error(path, format!("tensor `{}` missing", p.name)))?;
        if t.dtype() != Dtype::F32 || t.shape() != p.shape.as_slice() {
            return Err(file_error(
                path,
                format!(
                    "tensor `{}` is {:?} {:?}, expected F32 {:?}",
                    p.name,
                    t.dtype(),
                    t.shape(),
                    p.shape
                ),
            ));
        }
        flat[p.offset..p.offset + p.len()].copy_from_slice(&f32_from_le_bytes(t.data()));
    }
    if let Some(bad) = flat.iter().position(|x| !x.is_finite()) {
        return Err(file_error(path, format!("parameter {bad} is not finite")));
    }
    Ok(flat)
}
