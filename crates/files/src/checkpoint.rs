//! Training checkpoints as safetensors, shared by every trainer: named F32 tensors, and one
//! JSON metadata entry holding a format tag, the run's config and whatever counters the
//! trainer adds. Reading checks the format, then that the checkpoint's config is the one
//! being resumed (naming the first field that differs), then hands out the tensors by name.
//! What each trainer stores is said in its own checkpoint module.
//!
//! Errors are plain reasons (`String`); each trainer wraps them with the file's path in its
//! own error type.

use std::collections::HashMap;

use safetensors::SafeTensors;
use safetensors::tensor::{Dtype, TensorView};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::{f32_from_le_bytes, f32_to_le_bytes};

/// The metadata key under which a checkpoint's JSON is stored.
pub const KEY: &str = "groupnav-checkpoint";

/// The bytes of a checkpoint: `meta` as JSON under [`KEY`] (it must hold a `format` field)
/// and every `(name, values)` as a 1-D F32 tensor.
pub fn to_bytes<M: Serialize>(meta: &M, parts: &[(&str, &[f32])]) -> Result<Vec<u8>, String> {
    let data: Vec<(&str, Vec<u8>)> = parts
        .iter()
        .map(|(name, values)| (*name, f32_to_le_bytes(values)))
        .collect();
    let tensors = data
        .iter()
        .map(|(name, bytes)| {
            TensorView::new(Dtype::F32, vec![bytes.len() / 4], bytes)
                .map(|v| (name.to_string(), v))
                .map_err(|e| format!("tensor `{name}`: {e}"))
        })
        .collect::<Result<Vec<_>, _>>()?;
    let json = serde_json::to_string(meta).map_err(|e| format!("metadata: {e}"))?;
    let info = HashMap::from([(KEY.to_owned(), json)]);
    safetensors::serialize(tensors, Some(info)).map_err(|e| e.to_string())
}

/// A checkpoint's tensors, read back.
pub struct Tensors<'a> {
    tensors: SafeTensors<'a>,
}

impl Tensors<'_> {
    /// The F32 tensor `name` as values.
    pub fn f32(&self, name: &str) -> Result<Vec<f32>, String> {
        let t = self
            .tensors
            .tensor(name)
            .map_err(|_| format!("tensor `{name}` missing"))?;
        if t.dtype() != Dtype::F32 {
            return Err(format!("tensor `{name}` is not F32"));
        }
        Ok(f32_from_le_bytes(t.data()))
    }
}

/// Reads a checkpoint of format `format` whose config (`config_of` its metadata) must equal
/// `want`: its metadata and its tensors.
pub fn read<'a, M, C>(
    bytes: &'a [u8],
    format: &str,
    config_of: impl Fn(&M) -> &C,
    want: &C,
) -> Result<(M, Tensors<'a>), String>
where
    M: DeserializeOwned,
    C: Serialize + PartialEq,
{
    let (meta, tensors) = read_any_config(bytes, format)?;
    let config = config_of(&meta);
    if config != want {
        let ours = serde_json::to_value(want).map_err(|e| e.to_string())?;
        let theirs = serde_json::to_value(config).map_err(|e| e.to_string())?;
        let diff = first_difference(&ours, &theirs, String::new()).unwrap_or_default();
        return Err(format!(
            "was written by a run with another config (first difference: {diff}); resume with the run's own config (runs/NAME/config.toml)"
        ));
    }
    Ok((meta, tensors))
}

/// [`read`] without comparing configs (for a run forked from another's checkpoint, whose
/// caller checks what must agree).
pub fn read_any_config<'a, M>(bytes: &'a [u8], format: &str) -> Result<(M, Tensors<'a>), String>
where
    M: DeserializeOwned,
{
    let (_, header) =
        SafeTensors::read_metadata(bytes).map_err(|e| format!("not a checkpoint ({e})"))?;
    let json = header
        .metadata()
        .as_ref()
        .and_then(|m| m.get(KEY))
        .ok_or("no groupnav checkpoint metadata")?;
    let value: serde_json::Value =
        serde_json::from_str(json).map_err(|e| format!("bad metadata: {e}"))?;
    let got = value["format"].as_str().unwrap_or("(none)");
    if got != format {
        return Err(format!("format `{got}`, this build reads `{format}`"));
    }
    let meta: M = serde_json::from_value(value).map_err(|e| format!("bad metadata: {e}"))?;
    let tensors = SafeTensors::deserialize(bytes).map_err(|e| format!("corrupt ({e})"))?;
    Ok((meta, Tensors { tensors }))
}

/// The path of the first field where two JSON values differ, with both values.
fn first_difference(a: &serde_json::Value, b: &serde_json::Value, at: String) -> Option<String> {
    use serde_json::Value;
    match (a, b) {
        (Value::Object(x), Value::Object(y)) => {
            let mut keys: Vec<&String> = x.keys().chain(y.keys()).collect();
            keys.sort();
            keys.dedup();
            keys.into_iter().find_map(|k| {
                let (va, vb) = (
                    x.get(k).unwrap_or(&Value::Null),
                    y.get(k).unwrap_or(&Value::Null),
                );
                let path = if at.is_empty() {
                    k.clone()
                } else {
                    format!("{at}.{k}")
                };
                first_difference(va, vb, path)
            })
        }
        _ if a == b => None,
        _ => Some(format!("`{at}` is {a} here, {b} in the checkpoint")),
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use serde::Deserialize;

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Cfg {
        lr: f64,
        name: String,
    }

    #[derive(Debug, PartialEq, Serialize, Deserialize)]
    struct Meta {
        format: String,
        config: Cfg,
        step: u64,
    }

    fn meta(lr: f64) -> Meta {
        Meta {
            format: "test/1".into(),
            config: Cfg {
                lr,
                name: "a".into(),
            },
            step: 7,
        }
    }

    #[test]
    fn round_trips_and_refuses_another_format_config_or_missing_tensor() {
        let bytes = to_bytes(&meta(0.1), &[("b", &[1.0, 2.0]), ("a", &[3.0])]).unwrap();
        let (m, t) = read(&bytes, "test/1", |m: &Meta| &m.config, &meta(0.1).config).unwrap();
        assert_eq!(m, meta(0.1));
        assert_eq!(t.f32("b").unwrap(), vec![1.0, 2.0]);
        assert_eq!(t.f32("a").unwrap(), vec![3.0]);
        assert!(t.f32("c").unwrap_err().contains("`c` missing"));
        let err = read(&bytes, "test/2", |m: &Meta| &m.config, &meta(0.1).config)
            .err()
            .unwrap();
        assert!(err.contains("format `test/1`"), "{err}");
        let err = read(&bytes, "test/1", |m: &Meta| &m.config, &meta(0.2).config)
            .err()
            .unwrap();
        assert!(
            err.contains("another config") && err.contains("`lr` is 0.2 here, 0.1"),
            "{err}"
        );
        let err = read(
            &bytes[..bytes.len() / 2],
            "test/1",
            |m: &Meta| &m.config,
            &meta(0.1).config,
        )
        .err()
        .unwrap();
        assert!(
            err.contains("not a checkpoint") || err.contains("corrupt"),
            "{err}"
        );
    }
}
