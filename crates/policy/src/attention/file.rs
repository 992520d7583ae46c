//! The actor-critic's model files (`crate::model_file`'s layout): in the metadata, the
//! network config, the input layout it reads, the model's name and whatever the trainer
//! adds (written atomically).

use std::path::Path;

use groupnav_files::write_atomic;
use serde::{Deserialize, Serialize};

use crate::model_file::{KEY, file_error, model_bytes, read_flat, read_metadata};
use crate::{AttentionNet, NetConfig, Result};

/// The format written in [`ModelInfo::format`].
pub const FORMAT: &str = "groupnav-policy/1";

/// What a model file says about itself.
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
pub struct ModelInfo {
    /// Always [`FORMAT`].
    pub format: String,
    /// The model's name, e.g. `group-aware` (the row name in Table I).
    pub name: String,
    /// The network it holds.
    pub net: NetConfig,
    /// The input layout the network reads (`crowdnav::InputLayout`'s name, e.g.
    /// `rotated-rows/1`): a model is refused where its input cannot be built. Files that
    /// name none read as [`DEFAULT_OBSERVATION`], which is not written, so the paper's
    /// models keep their bytes.
    #[serde(
        default = "default_observation",
        skip_serializing_if = "is_default_observation"
    )]
    pub observation: String,
    /// Anything else (the training config, seed, commit, iteration).
    #[serde(default)]
    pub extra: serde_json::Value,
}

/// The input layout of files that name none: the paper's rotated rows.
pub const DEFAULT_OBSERVATION: &str = "rotated-rows/1";

fn default_observation() -> String {
    DEFAULT_OBSERVATION.to_owned()
}

fn is_default_observation(o: &str) -> bool {
    o == DEFAULT_OBSERVATION
}

/// The file's bytes for `net` named `name`, reading the paper's input.
pub fn to_bytes(net: &AttentionNet, name: &str, extra: serde_json::Value) -> Result<Vec<u8>> {
    to_bytes_reading(net, name, DEFAULT_OBSERVATION, extra)
}

/// The file's bytes for `net` named `name`, reading the input layout `observation`.
pub fn to_bytes_reading(
    net: &AttentionNet,
    name: &str,
    observation: &str,
    extra: serde_json::Value,
) -> Result<Vec<u8>> {
    let info = ModelInfo {
        format: FORMAT.to_owned(),
        name: name.to_owned(),
        net: net.config().clone(),
        observation: observation.to_owned(),
        extra,
    };
    model_bytes(&net.flat()?, &net.layout().params, &info, Path::new(name))
}

/// Writes `net` (reading the paper's input) to `path` atomically (a temporary sibling,
/// then a rename).
pub fn save(net: &AttentionNet, name: &str, extra: serde_json::Value, path: &Path) -> Result<()> {
    save_reading(net, name, DEFAULT_OBSERVATION, extra, path)
}

/// [`save`] for a network reading the input layout `observation`.
pub fn save_reading(
    net: &AttentionNet,
    name: &str,
    observation: &str,
    extra: serde_json::Value,
    path: &Path,
) -> Result<()> {
    let bytes = to_bytes_reading(net, name, observation, extra)?;
    write_atomic(path, &bytes).map_err(|e| file_error(path, e.to_string()))
}

/// Reads a model from bytes; `path` names it in errors.
pub fn from_bytes(bytes: &[u8], path: &Path) -> Result<(AttentionNet, ModelInfo)> {
    let value = read_metadata(bytes, path)?;
    // The format first: another kind of groupnav model (e.g. a SAIL student) says so.
    let format = value.get("format").and_then(|f| f.as_str()).unwrap_or("");
    if format != FORMAT {
        return Err(file_error(
            path,
            format!("format `{format}`, this reader takes `{FORMAT}`"),
        ));
    }
    let info: ModelInfo = serde_json::from_value(value)
        .map_err(|e| file_error(path, format!("bad `{KEY}` metadata: {e}")))?;
    info.net
        .validate()
        .map_err(|e| file_error(path, e.to_string()))?;
    let layout = crate::Layout::new(&info.net);
    let flat = read_flat(bytes, &layout.params, layout.size, path)?;
    Ok((AttentionNet::from_flat(info.net.clone(), flat)?, info))
}

/// Reads a model file.
pub fn load(path: &Path) -> Result<(AttentionNet, ModelInfo)> {
    let bytes = std::fs::read(path).map_err(|e| file_error(path, e.to_string()))?;
    from_bytes(&bytes, path)
}

/// Reads a model file whose network must be `expected` (e.g. the observation size of the
/// environment it is to run in).
pub fn load_expecting(path: &Path, expected: &NetConfig) -> Result<(AttentionNet, ModelInfo)> {
    let (net, info) = load(path)?;
    if &info.net != expected {
        return Err(file_error(
            path,
            format!(
                "holds a network for {} rows of {} features ({} actions), expected {} rows of {} ({} actions)",
                info.net.max_humans,
                info.net.row_features,
                info.net.n_actions,
                expected.max_humans,
                expected.row_features,
                expected.n_actions
            ),
        ));
    }
    Ok((net, info))
}
