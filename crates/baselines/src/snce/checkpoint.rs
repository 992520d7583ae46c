//! SocialNCE checkpoints: the student's parameters, Adam's moments and the demonstrations
//! as safetensors; config, counters and the scheduler in the metadata. Each epoch's random
//! draws depend on its number alone, so resuming is exact.

use std::path::Path;

use groupnav_files::checkpoint;
use serde::{Deserialize, Serialize};
use trainer::checkpoint::bad;

use crate::snce::SnceTrainer;
use crate::snce::demos::Demos;
use crate::snce::plateau::Plateau;
use crate::{Result, SnceConfig};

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

fn as_f32(xs: &[u32]) -> Vec<f32> {
    xs.iter().map(|x| *x as f32).collect()
}

impl trainer::Saves for SnceTrainer {
    fn checkpoint_bytes(&self) -> Result<Vec<u8>> {
        let meta = Meta {
            format: FORMAT.to_owned(),
            config: self.cfg.clone(),
            epoch: self.epoch,
            adam_t: self.adam.t,
            plateau: self.plateau.clone(),
            demos: self.demos.is_some(),
        };
        let mut parts: Vec<(&str, Vec<f32>)> = vec![
            ("adam.m", self.adam.m.clone()),
            ("adam.v", self.adam.v.clone()),
            ("params", self.flat.clone()),
        ];
        if let Some(d) = &self.demos {
            parts.extend([
                ("demos.action", d.action.clone()),
                ("demos.episode", as_f32(&d.episode)),
                ("demos.humans", d.humans.clone()),
                ("demos.n_real", as_f32(&d.n_real)),
                ("demos.robot", d.robot.clone()),
                ("demos.value", d.value.clone()),
            ]);
        }
        let views: Vec<(&str, &[f32])> = parts.iter().map(|(n, v)| (*n, v.as_slice())).collect();
        checkpoint::to_bytes(&meta, &views).map_err(|why| bad(Path::new("(memory)"), why))
    }

    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()> {
        SnceTrainer::save_model(self, path, extra)
    }
}

impl SnceTrainer {
    /// Resumes a run with exactly the config `cfg` in world `base` from a checkpoint file;
    /// `expert` is needed only if the demonstrations were not collected yet.
    pub fn resume(
        cfg: SnceConfig,
        base: &crowdnav::EnvConfig,
        expert: Option<(policy::AttentionNet, eval::LookaheadRule)>,
        path: &Path,
    ) -> Result<Self> {
        let bytes = trainer::checkpoint::read(path)?;
        Self::resume_from_bytes(cfg, base, expert, &bytes, path)
    }

    /// [`SnceTrainer::resume`] from bytes; `path` names them in errors.
    pub fn resume_from_bytes(
        cfg: SnceConfig,
        base: &crowdnav::EnvConfig,
        expert: Option<(policy::AttentionNet, eval::LookaheadRule)>,
        bytes: &[u8],
        path: &Path,
    ) -> Result<Self> {
        let (meta, tensors) = checkpoint::read(bytes, FORMAT, |m: &Meta| &m.config, &cfg)
            .map_err(|w| bad(path, w))?;
        let read = |name: &str| tensors.f32(name).map_err(|w| bad(path, w));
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
            t.set_demos(read_demos(&tensors, t.cfg.net.max_humans, path)?);
        }
        Ok(t)
    }

    /// Takes the demonstrations of another SocialNCE run's checkpoint (`bytes`, read from
    /// `path`) instead of collecting them: the first unit installs them, so the run's log,
    /// counters and every result are those of a run that collected them itself. The other
    /// run must collect exactly what this one would: the same seed, world, expert, number
    /// of episodes, noise, discount and pedestrian slots (its training, contrastive loss,
    /// split and name may differ). Not once the demonstrations are in.
    pub fn take_demonstrations(&mut self, bytes: &[u8], path: &Path) -> Result<()> {
        if self.demos.is_some() {
            return Err(bad(path, "this run already has its demonstrations"));
        }
        let (meta, tensors): (Meta, _) =
            checkpoint::read_any_config(bytes, FORMAT).map_err(|w| bad(path, w))?;
        if !meta.demos {
            return Err(bad(path, "holds no demonstrations yet"));
        }
        let (a, b) = (&meta.config, &self.cfg);
        let differs = [
            ("seed", a.seed != b.seed),
            ("world", a.world != b.world),
            ("data.expert", a.data.expert != b.data.expert),
            ("data.episodes", a.data.episodes != b.data.episodes),
            ("data.noise", a.data.noise != b.data.noise),
            ("data.gamma", a.data.gamma != b.data.gamma),
            ("net.max_humans", a.net.max_humans != b.net.max_humans),
        ];
        if let Some((field, _)) = differs.iter().find(|(_, d)| *d) {
            return Err(bad(
                path,
                format!(
                    "its demonstrations are not this run's: `{field}` differs (run `{}` against `{}`)",
                    a.name, b.name
                ),
            ));
        }
        self.preloaded = Some(read_demos(&tensors, b.net.max_humans, path)?);
        Ok(())
    }
}

/// The demonstrations of a checkpoint, their lengths checked.
fn read_demos(tensors: &checkpoint::Tensors<'_>, max_humans: usize, path: &Path) -> Result<Demos> {
    let read = |name: &str| tensors.f32(name).map_err(|w| bad(path, w));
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
    Ok(d)
}
