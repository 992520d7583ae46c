//! SocialNCE checkpoints: the student's parameters, Adam's moments and the demonstrations
//! as safetensors; config, counters and the scheduler in the metadata. Each epoch's random
//! draws depend on its number alone, so resuming is exact.

use std::collections::HashMap;
use std::path::Path;

use policy::file::{f32_from_le_bytes, f32_to_le_bytes, write_atomic};
use safetensors::tensor::{Dtype, TensorView};
use serde::{Deserialize, Serialize};

use crate::demos::Demos;
use crate::plateau::Plateau;
use crate::snce::SnceTrainer;
use crate::{Error, Result, SnceConfig};

const KEY: &str = "groupnav-checkpoint";
const FORMAT: &str = "groupnav-socialnce-checkpoint/1";

#[derive(Serialize, Deserialize)]
struct Meta {
    format: String,
    config: SnceConfig,
    epoch: u64,
    adam_t: u64,
    plateau: Plateau,
    demos: bool,
}

fn bad(path: &Path, why: impl Into<String>) -> Error {
    Error::Checkpoint {
        path: path.to_path_buf(),
        why: why.into(),
    }
}

fn as_f32(xs: &[u32]) -> Vec<f32> {
    xs.iter().map(|x| *x as f32).collect()
}

impl SnceTrainer {
    /// The checkpoint's bytes.
    pub fn checkpoint_bytes(&self) -> Result<Vec<u8>> {
        let meta = Meta {
            format: FORMAT.to_owned(),
            config: self.cfg.clone(),
            epoch: self.epoch,
            adam_t: self.adam.t,
            plateau: self.plateau.clone(),
            demos: self.demos.is_some(),
        };
        let mut parts = vec![
            ("adam.m", f32_to_le_bytes(&self.adam.m)),
            ("adam.v", f32_to_le_bytes(&self.adam.v)),
            ("params", f32_to_le_bytes(&self.flat)),
        ];
        if let Some(d) = &self.demos {
            parts.extend([
                ("demos.action", f32_to_le_bytes(&d.action)),
                ("demos.episode", f32_to_le_bytes(&as_f32(&d.episode))),
                ("demos.humans", f32_to_le_bytes(&d.humans)),
                ("demos.n_real", f32_to_le_bytes(&as_f32(&d.n_real))),
                ("demos.robot", f32_to_le_bytes(&d.robot)),
                ("demos.value", f32_to_le_bytes(&d.value)),
            ]);
        }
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

    /// Resumes a run with exactly the config `cfg` in world `base` from a checkpoint file;
    /// `expert` is needed only if the demonstrations were not collected yet.
    pub fn resume(
        cfg: SnceConfig,
        base: &crowdnav::EnvConfig,
        expert: Option<(policy::Network, f64)>,
        path: &Path,
    ) -> Result<Self> {
        let bytes = std::fs::read(path).map_err(|e| bad(path, e.to_string()))?;
        Self::resume_from_bytes(cfg, base, expert, &bytes, path)
    }

    /// [`SnceTrainer::resume`] from bytes; `path` names them in errors.
    pub fn resume_from_bytes(
        cfg: SnceConfig,
        base: &crowdnav::EnvConfig,
        expert: Option<(policy::Network, f64)>,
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
        let mut t = Self::new(cfg, base, expert)?;
        let n = t.flat.len();
        let (params, m, v) = (read("params")?, read("adam.m")?, read("adam.v")?);
        if params.len() != n || m.len() != n || v.len() != n {
            return Err(bad(path, format!("parameter tensors are not {n} long")));
        }
        if params.iter().any(|x| !x.is_finite()) {
            return Err(bad(path, "holds non-finite parameters"));
        }
        t.flat = params;
        t.net.set_flat(&t.flat)?;
        t.adam.m = m;
        t.adam.v = v;
        t.adam.t = meta.adam_t;
        t.plateau = meta.plateau;
        t.epoch = meta.epoch;
        if meta.demos {
            let max_humans = t.cfg.net.max_humans;
            let to_u32 = |xs: Vec<f32>| xs.into_iter().map(|x| x as u32).collect::<Vec<u32>>();
            let d = Demos {
                max_humans,
                robot: read("demos.robot")?,
                humans: read("demos.humans")?,
                n_real: to_u32(read("demos.n_real")?),
                action: read("demos.action")?,
                value: read("demos.value")?,
                episode: to_u32(read("demos.episode")?),
            };
            let f = d.value.len();
            if d.robot.len() != 6 * f
                || d.humans.len() != 4 * max_humans * f
                || d.n_real.len() != f
                || d.action.len() != 2 * f
                || d.episode.len() != f
            {
                return Err(bad(path, "the demonstrations' tensors disagree in length"));
            }
            t.set_demos(d);
        }
        Ok(t)
    }
}
