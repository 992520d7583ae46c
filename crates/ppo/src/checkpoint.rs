//! Checkpoints: the parameters and Adam's moments as safetensors, and in the metadata the
//! config, the counters and, per environment, its episode and the actions taken in it so
//! far, from which the environment is rebuilt exactly on resume (the simulation is
//! deterministic, so replaying the actions restores its state to the last bit).

use std::collections::HashMap;
use std::path::Path;

use crowdnav::{Action, Env};
use policy::file::{f32_from_le_bytes, f32_to_le_bytes, write_atomic};
use safetensors::tensor::{Dtype, TensorView};
use serde::{Deserialize, Serialize};

use crate::adam::Adam;
use crate::trainer::{Slot, Trainer};
use crate::{Error, Result, TrainConfig};

const KEY: &str = "groupnav-checkpoint";
const FORMAT: &str = "groupnav-checkpoint/1";

#[derive(Serialize, Deserialize)]
struct Meta {
    format: String,
    config: TrainConfig,
    iteration: u64,
    env_steps: u64,
    adam_t: u64,
    envs: Vec<EnvState>,
}

#[derive(Serialize, Deserialize)]
struct EnvState {
    episode: u64,
    actions: Vec<u8>,
}

fn bad(path: &Path, why: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

impl Trainer {
    /// The checkpoint's bytes.
    pub fn checkpoint_bytes(&self) -> Result<Vec<u8>> {
        let meta = Meta {
            format: FORMAT.to_owned(),
            config: self.cfg.clone(),
            iteration: self.iteration,
            env_steps: self.env_steps,
            adam_t: self.adam.t,
            envs: self
                .slots
                .iter()
                .map(|s| EnvState {
                    episode: s.env.episode(),
                    actions: s.actions.clone(),
                })
                .collect(),
        };
        let (p, m, v) = (
            f32_to_le_bytes(&self.flat),
            f32_to_le_bytes(&self.adam.m),
            f32_to_le_bytes(&self.adam.v),
        );
        let n = self.flat.len();
        fn view(data: &[u8], n: usize) -> TensorView<'_> {
            TensorView::new(Dtype::F32, vec![n], data).expect("sizes match")
        }
        let tensors = vec![
            ("adam.m".to_owned(), view(&m, n)),
            ("adam.v".to_owned(), view(&v, n)),
            ("params".to_owned(), view(&p, n)),
        ];
        let mut info = HashMap::new();
        info.insert(
            KEY.to_owned(),
            serde_json::to_string(&meta).expect("checkpoint metadata serialises"),
        );
        safetensors::serialize(tensors, Some(info))
            .map_err(|e| bad(Path::new("(memory)"), e.to_string()))
    }

    /// Writes a checkpoint atomically (a temporary sibling, then a rename).
    pub fn save_checkpoint(&self, path: &Path) -> Result<()> {
        let bytes = self.checkpoint_bytes()?;
        write_atomic(path, &bytes).map_err(|source| Error::Io {
            path: path.to_path_buf(),
            source,
        })
    }

    /// Resumes from a checkpoint of a run with exactly the config `cfg` in world `base`.
    pub fn resume(cfg: TrainConfig, base: &crowdnav::EnvConfig, path: &Path) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| bad(path, e.to_string()))?;
        Self::resume_from_bytes(cfg, base, &bytes, path)
    }

    /// [`Trainer::resume`] from bytes; `path` names them in errors.
    pub fn resume_from_bytes(
        cfg: TrainConfig,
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
            let ours = serde_json::to_value(&cfg).expect("config serialises");
            let theirs = serde_json::to_value(&meta.config).expect("config serialises");
            let diff = first_difference(&ours, &theirs, String::new()).unwrap_or_default();
            return Err(bad(
                path,
                format!(
                    "was written by a run with another config (first difference: {diff}); resume with the run's own config"
                ),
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
        let mut trainer = Trainer::new(cfg, base)?;
        let (params, m, v) = (read("params")?, read("adam.m")?, read("adam.v")?);
        let n = trainer.flat.len();
        if params.len() != n || m.len() != n || v.len() != n {
            return Err(bad(
                path,
                format!("holds {} parameters, the network has {n}", params.len()),
            ));
        }
        if params.iter().chain(&m).chain(&v).any(|x| !x.is_finite()) {
            return Err(bad(path, "holds non-finite values"));
        }
        if meta.envs.len() != trainer.slots.len() {
            return Err(bad(
                path,
                format!(
                    "holds {} environments, the config has {}",
                    meta.envs.len(),
                    trainer.slots.len()
                ),
            ));
        }
        trainer.net.set_flat(&params)?;
        trainer.flat = params;
        trainer.adam = Adam {
            m,
            v,
            t: meta.adam_t,
            ..trainer.adam
        };
        trainer.iteration = meta.iteration;
        trainer.env_steps = meta.env_steps;
        for (k, (slot, state)) in trainer.slots.iter_mut().zip(&meta.envs).enumerate() {
            let mut env = Env::new(trainer.env_cfgs[k].clone(), trainer.scene_seed)?;
            env.reset(state.episode)?;
            let mut ret = 0.0;
            for &a in &state.actions {
                let step = env.step(Action::Discrete(a as usize))?;
                ret += step.reward;
                if step.outcome.is_some() {
                    return Err(bad(
                        path,
                        format!("environment {k}: its recorded episode ends early on replay"),
                    ));
                }
            }
            *slot = Slot::rebuilt(env, state.actions.clone(), ret);
        }
        Ok(trainer)
    }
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
