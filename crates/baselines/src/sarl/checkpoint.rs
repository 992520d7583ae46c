//! SARL checkpoints: parameters, target network, momentum and the replay memory as
//! safetensors; the config and the counters in the metadata. Written only between units
//! of work, whose random draws depend on their counters alone, so resuming is exact.

use std::path::Path;

use groupnav_files::checkpoint;
use serde::{Deserialize, Serialize};
use trainer::checkpoint::bad;

use crate::sarl::SarlTrainer;
use crate::{Result, SarlConfig};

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

impl trainer::Saves for SarlTrainer {
    fn checkpoint_bytes(&self) -> Result<Vec<u8>> {
        let meta = Meta {
            format: FORMAT.to_owned(),
            config: self.cfg.clone(),
            il_collected: self.il_collected,
            il_epochs: self.il_epochs,
            rl_episodes: self.rl_episodes,
            memory_position: self.memory.position,
        };
        checkpoint::to_bytes(
            &meta,
            &[
                ("memory.inputs", &self.memory.inputs),
                ("memory.targets", &self.memory.targets),
                ("params", &self.flat),
                ("sgd.buf", &self.sgd.buf),
                ("target", &self.target),
            ],
        )
        .map_err(|why| bad(Path::new("(memory)"), why))
    }

    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()> {
        SarlTrainer::save_model(self, path, extra)
    }
}

impl trainer::Resumes for SarlTrainer {
    type Config = SarlConfig;

    fn resume_from_bytes(
        cfg: Self::Config,
        base: &crowdnav::EnvConfig,
        bytes: &[u8],
        path: &Path,
    ) -> Result<Self> {
        let (meta, tensors) = checkpoint::read(bytes, FORMAT, |m: &Meta| &m.config, &cfg)
            .map_err(|w| bad(path, w))?;
        let read = |name: &str| tensors.f32(name).map_err(|w| bad(path, w));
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

impl SarlTrainer {}
