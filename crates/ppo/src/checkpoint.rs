//! Checkpoints: the parameters and Adam's moments as safetensors, and in the metadata the
//! config, the counters and, per environment, its episode and the actions taken in it so
//! far, from which the environment is rebuilt exactly on resume (the simulation is
//! deterministic, so replaying the actions restores its state to the last bit).

use std::path::Path;

use crowdnav::{Action, Autoreset, Env, VecEnv};
use groupnav_files::checkpoint;
use serde::{Deserialize, Serialize};
use trainer::checkpoint::bad;

use crate::adam::Adam;
use crate::rollout::Track;
use crate::trainer::Trainer;
use crate::{Result, TrainConfig};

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

impl trainer::Saves for Trainer {
    fn checkpoint_bytes(&self) -> Result<Vec<u8>> {
        let meta = Meta {
            format: FORMAT.to_owned(),
            config: self.cfg.clone(),
            iteration: self.iteration,
            env_steps: self.env_steps,
            adam_t: self.adam.t,
            envs: self
                .venv
                .envs()
                .iter()
                .zip(&self.tracks)
                .map(|(env, track)| EnvState {
                    episode: env.episode(),
                    actions: track.actions.clone(),
                })
                .collect(),
        };
        checkpoint::to_bytes(
            &meta,
            &[
                ("adam.m", &self.adam.m),
                ("adam.v", &self.adam.v),
                ("params", &self.net.flat()?),
            ],
        )
        .map_err(|why| bad(Path::new("(memory)"), why))
    }

    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()> {
        Trainer::save_model(self, path, extra)
    }
}

impl trainer::Resumes for Trainer {
    type Config = TrainConfig;

    fn resume_from_bytes(
        cfg: Self::Config,
        base: &crowdnav::EnvConfig,
        bytes: &[u8],
        path: &Path,
    ) -> Result<Self> {
        let (meta, tensors) = checkpoint::read(bytes, FORMAT, |m: &Meta| &m.config, &cfg)
            .map_err(|w| bad(path, w))?;
        Self::restore(cfg, base, meta, tensors, path)
    }
}

impl Trainer {
    /// A new run under `cfg` that starts from another run's checkpoint: its network, Adam
    /// state, iteration counter and environments. `cfg` may differ from that run's config in
    /// anything but the network and the number of environments: the way to see what one
    /// change does from the same state (e.g. from just before a divergence). Not a resume:
    /// nothing says the forked run equals any uninterrupted one.
    pub fn fork(cfg: TrainConfig, base: &crowdnav::EnvConfig, path: &Path) -> Result<Self> {
        let bytes = trainer::checkpoint::read(path)?;
        let (meta, tensors) =
            checkpoint::read_any_config::<Meta>(&bytes, FORMAT).map_err(|w| bad(path, w))?;
        if meta.config.net != cfg.net {
            return Err(bad(path, "holds another network ([net] differs)"));
        }
        if meta.config.ppo.n_envs != cfg.ppo.n_envs || meta.config.ppo.n_steps != cfg.ppo.n_steps {
            return Err(bad(
                path,
                "was written with another batch shape (ppo.n_envs or ppo.n_steps differs)",
            ));
        }
        Self::restore(cfg, base, meta, tensors, path)
    }

    /// The trainer `cfg` builds, with the state of a checkpoint's `meta` and `tensors`.
    fn restore(
        cfg: TrainConfig,
        base: &crowdnav::EnvConfig,
        meta: Meta,
        tensors: checkpoint::Tensors<'_>,
        path: &Path,
    ) -> Result<Self> {
        let read = |name: &str| tensors.f32(name).map_err(|w| bad(path, w));
        let mut trainer = Trainer::new(cfg, base)?;
        let (params, m, v) = (read("params")?, read("adam.m")?, read("adam.v")?);
        let n = trainer.net.layout().size;
        if params.len() != n || m.len() != n || v.len() != n {
            return Err(bad(
                path,
                format!("holds {} parameters, the network has {n}", params.len()),
            ));
        }
        if params.iter().chain(&m).chain(&v).any(|x| !x.is_finite()) {
            return Err(bad(path, "holds non-finite values"));
        }
        let n = trainer.venv.len();
        if meta.envs.len() != n {
            return Err(bad(
                path,
                format!("holds {} environments, the config has {n}", meta.envs.len(),),
            ));
        }
        trainer.net.set_flat(&params)?;
        trainer.adam = Adam {
            m,
            v,
            t: meta.adam_t,
            ..trainer.adam
        };
        trainer.iteration = meta.iteration;
        trainer.env_steps = meta.env_steps;
        let mut envs = Vec::with_capacity(n);
        for (k, (track, state)) in trainer.tracks.iter_mut().zip(&meta.envs).enumerate() {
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
            envs.push(env);
            *track = Track::new(state.actions.clone(), ret);
        }
        trainer.venv = VecEnv::from_envs(envs, n as u64, Autoreset::SameStep);
        Ok(trainer)
    }
}
