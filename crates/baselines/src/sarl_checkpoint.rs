//! SARL checkpoints: parameters, target network, momentum and the replay memory as
//! safetensors; the config and the counters in the metadata. Written only between units
//! of work, whose random draws depend on their counters alone, so resuming is exact.

use std::collections::HashMap;
use std::path::Path;

use policy::file::{f32_from_le_bytes, f32_to_le_bytes, write_atomic};
use safetensors::tensor::{Dtype, TensorView};
use serde::{Deserialize, Serialize};

use crate::sarl::SarlTrainer;
use crate::{Error, Result, SarlConfig};

const KEY: &str = "groupnav-checkpoint";
const FORMAT: &str = "groupnav-sarl-checkpoint/1";

#[derive(Serialize, Deserialize)]
struct Meta {
    format: String,
    config: SarlConfig,
    il_collected: bool,
    il_epochs: u64,
    rl_episodes: u64,
    memory_position: usize,
}

fn bad(path: &Path, why: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

impl SarlTrainer {
    /// The checkpoint's bytes.
    pub fn checkpoint_bytes(&self) -> Result<Vec<u8>> {
        let meta = Meta {
            format: FORMAT.to_owned(),
            config: self.cfg.clone(),
            il_collected: self.il_collected,
            il_epochs: self.il_epochs,
            rl_episodes: self.rl_episodes,
            memory_position: self.memory.position,
        };
        let parts = [
            ("memory.inputs", f32_to_le_bytes(&self.memory.inputs)),
            ("memory.targets", f32_to_le_bytes(&self.memory.targets)),
            ("params", f32_to_le_bytes(&self.flat)),
            ("sgd.buf", f32_to_le_bytes(&self.sgd.buf)),
            ("target", f32_to_le_bytes(&self.target)),
        ];
        let tensors: Vec<(String, TensorView<'_>)> = parts
            .iter()
            .map(|(name, data)| {
                let view =
                    TensorView::new(Dtype::F32, vec![data.len() / 4], data).expect("sizes match");
                (name.to_string(), view)
            })
            .collect();
        let mut info = HashMap::new();
        info.insert(
            KEY.to_owned(),
            serde_json::to_string(&meta).expect("checkpoint metadata serialises"),
        );
        safetensors::serialize(tensors, Some(info))
            .map_err(|e| bad(Path::new("(memory)"), e.to_string()))
    }

    /// Writes a checkpoint atomically.
    pub fn save_checkpoint(&self, path: &Path) -> Result<()> {
        let bytes = self.checkpoint_bytes()?;
        write_atomic(path, &bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Resumes a run with exactly the config `cfg` in world `base` from a checkpoint file.
    pub fn resume(cfg: SarlConfig, base: &crowdnav::EnvConfig, path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| bad(path, e.to_string()))?;
        Self::resume_from_bytes(cfg, base, &bytes, path)
    }

    /// [`SarlTrainer::resume`] from bytes; `path` names them in errors.
    pub fn resume_from_bytes(
        cfg: SarlConfig,
        base: &crowdnav::EnvConfig,
        bytes: &[u8],
        path: &Path,
    ) -> Result<Self> {
        let (_, header) = safetensors::SafeTensors::read_metadata(bytes)
            .map_err(|e| bad(path, format!("not a checkpoint ({e})")))?;
        let json = header
            .metadata()
            .as_ref()
            .and_then(|m| m.get(KEY))
            .ok_or_else(|| bad(path, "no groupnav checkpoint metadata"))?;
        let meta: Meta =
            serde_json::from_str(json).map_err(|e| bad(path, format!("bad metadata: {e}")))?;
        if meta.format != FORMAT {
            return Err(bad(
                path,
                format!("format `{}`, this build reads `{FORMAT}`", meta.format),
            ));
        }
        if meta.config != cfg {
            return Err(bad(
                path,
                "was written by a run with another config; resume with the run's own config (runs/NAME/config.toml)",
            ));
        }
        let tensors = safetensors::SafeTensors::deserialize(bytes)
            .map_err(|e| bad(path, format!("corrupt ({e})")))?;
        let read = |name: &str| -> Result<Vec<f32>> {
            let t = tensors
                .tensor(name)
                .map_err(|_| bad(path, format!("tensor `{name}` missing")))?;
            if t.dtype() != Dtype::F32 {
                return Err(bad(path, format!("tensor `{name}` is not F32")));
            }
            Ok(f32_from_le_bytes(t.data()))
        };
        let mut t = Self::new(cfg, base)?;
        let n = t.flat.len();
        let (params, target, buf) = (read("params")?, read("target")?, read("sgd.buf")?);
        if params.len() != n || target.len() != n || buf.len() != n {
            return Err(bad(path, format!("parameter tensors are not {n} long")));
        }
        let (inputs, targets) = (read("memory.inputs")?, read("memory.targets")?);
        if inputs.len() != targets.len() * t.memory.width
            || targets.len() > t.memory.capacity
            || meta.memory_position >= t.memory.capacity
        {
            return Err(bad(path, "the replay memory's sizes do not fit the config"));
        }
        if params.iter().chain(&target).any(|x| !x.is_finite()) {
            return Err(bad(path, "holds non-finite parameters"));
        }
        t.flat = params;
        t.net.set_flat(&t.flat)?;
        t.target = target;
        t.sgd.buf = buf;
        if meta.il_epochs >= t.cfg.il.epochs {
            t.sgd.momentum = t.cfg.rl.momentum as f32;
        }
        t.memory.inputs = inputs;
        t.memory.targets = targets;
        t.memory.position = meta.memory_position;
        t.il_collected = meta.il_collected;
        t.il_epochs = meta.il_epochs;
        t.rl_episodes = meta.rl_episodes;
        Ok(t)
    }
}
