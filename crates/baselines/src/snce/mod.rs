//! SocialNCE's trainer: demonstrations from a SARL expert, then epochs of behaviour cloning
//! of the SAIL student (MSE on the expert's velocity) plus, with a weight, the Social-NCE
//! contrastive loss with the authors' event sampling: the robot's true future positions
//! over the horizon are the positives, each pedestrian's future positions shifted by eight
//! offsets of `min_separation` the negatives, all relative to the robot's current position.

pub(crate) mod checkpoint;
pub(crate) mod config;
pub mod demos;
pub mod plateau;

use std::sync::Arc;

use crowdnav::EnvConfig;
use policy::AttentionNet;
use policy::adam::Adam;
use policy::sail::fused::{Events, Frames};
use policy::sail::{EventSamples, SailNet, sail_input};
use rand::RngExt;

use crate::sarl::config::setting_configs;
use crate::snce::config::SnceConfig;
use crate::snce::demos::{Demos, collect};
use crate::snce::plateau::{Plateau, PlateauParams};
use crate::{Error, Result};

/// The eight offsets around a pedestrian (the authors' `agent_zone`, unit length, diagonals
/// 0.707).
const ZONE: [[f32; 2]; 8] = [
    [1.0, 0.0],
    [-1.0, 0.0],
    [0.0, 1.0],
    [0.0, -1.0],
    [0.707, 0.707],
    [0.707, -0.707],
    [-0.707, 0.707],
    [-0.707, -0.707],
];

/// What one unit of training did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum SnceProgress {
    /// The demonstrations were collected and split.
    Demonstrations {
        /// Frames recorded.
        frames: usize,
        /// Training samples (value > 0, the first share).
        train: usize,
        /// Validation samples.
        validation: usize,
        /// Training samples whose horizon stays inside their episode.
        contrastive: usize,
    },
    /// One epoch.
    Epoch(EpochLog),
}

/// One epoch.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpochLog {
    /// Epochs done, this one included.
    pub epoch: u64,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Mean total loss over the minibatches.
    pub loss: f64,
    /// Mean behaviour-cloning (MSE) loss.
    pub bc_loss: f64,
    /// Mean contrastive loss (NaN without it).
    pub nce_loss: f64,
    /// MSE on the validation frames (every 5 epochs and the last, else NaN).
    pub validation_loss: f64,
}

/// The trainer's state.
pub struct SnceTrainer {
    pub(crate) cfg: SnceConfig,
    pub(crate) settings: Vec<EnvConfig>,
    expert: Option<(Arc<AttentionNet>, eval::LookaheadRule)>,
    pub(crate) net: SailNet,
    pub(crate) flat: Vec<f32>,
    pub(crate) adam: Adam,
    pub(crate) plateau: Plateau,
    pub(crate) demos: Option<Demos>,
    /// Demonstrations taken from another run (`take_demonstrations`), installed by the
    /// first unit in place of collecting them.
    pub(crate) preloaded: Option<Demos>,
    train: Vec<usize>,
    validation: Vec<usize>,
    pub(crate) epoch: u64,
}

/// One minibatch as plain rows.
struct Batch {
    robot: Vec<f32>,
    humans: Vec<f32>,
    mask: Vec<f32>,
    target: Vec<f32>,
    /// Rows (of the batch) whose horizon stays in their episode, and their samples.
    contrast: Option<(Vec<u32>, EventSamples)>,
}

impl Batch {
    fn frames(&self) -> Frames<'_> {
        Frames {
            frames: self.target.len() / 2,
            robot: &self.robot,
            humans: &self.humans,
            mask: &self.mask,
        }
    }
}

impl SnceTrainer {
    /// A fresh run in world `base` with `expert` (a SARL value network and the rule it acts
    /// by, from its model file); the expert is only needed until the demonstrations are
    /// collected.
    pub fn new(
        cfg: SnceConfig,
        base: &EnvConfig,
        expert: Option<(AttentionNet, eval::LookaheadRule)>,
    ) -> Result<Self> {
        cfg.validate(std::path::Path::new("(config)"))?;
        let expert_net = expert.as_ref().map(|(n, _)| n.config().clone());
        let net_cfg = expert_net.unwrap_or_else(|| policy::NetConfig {
            max_humans: cfg.net.max_humans,
            ..policy::NetConfig::default()
        });
        let settings = setting_configs(&cfg.world.settings, &cfg.world.reward, &net_cfg, base)?;
        if let Some(c) = settings
            .iter()
            .find(|c| c.humans.n_humans > cfg.net.max_humans)
        {
            return Err(Error::Config {
                path: "net.max_humans".into(),
                message: format!(
                    "= {} rows, but a setting has {} pedestrians",
                    cfg.net.max_humans, c.humans.n_humans
                ),
            });
        }
        let net = SailNet::new(
            cfg.net.clone(),
            crowdnav::seed::sub_seed(cfg.seed, "snce-init", 0),
        )?;
        let flat = net.flat()?;
        Ok(Self {
            adam: Adam::new(flat.len(), 0.9, 0.999, 1e-8),
            plateau: Plateau::new(cfg.bc.learning_rate),
            expert: expert.map(|(n, g)| (Arc::new(n), g)),
            demos: None,
            preloaded: None,
            train: Vec::new(),
            validation: Vec::new(),
            epoch: 0,
            cfg,
            settings,
            net,
            flat,
        })
    }

    /// The config.
    pub fn config(&self) -> &SnceConfig {
        &self.cfg
    }

    /// The student with the current parameters.
    pub fn network(&self) -> &SailNet {
        &self.net
    }

    /// Epochs done.
    pub fn epochs(&self) -> u64 {
        self.epoch
    }

    /// Units done and in all (the demonstrations, then each epoch).
    pub fn units(&self) -> (u64, u64) {
        (
            self.demos.is_some() as u64 + self.epoch,
            1 + self.cfg.bc.epochs,
        )
    }

    /// Whether training is done.
    pub fn finished(&self) -> bool {
        self.demos.is_some() && self.epoch >= self.cfg.bc.epochs
    }

    /// The next unit of work.
    pub fn advance(&mut self) -> Result<SnceProgress> {
        if self.demos.is_none() {
            return self.collect();
        }
        if self.epoch < self.cfg.bc.epochs {
            return self.train_epoch().map(SnceProgress::Epoch);
        }
        Err(Error::Config {
            path: "(run)".into(),
            message: "training is already finished".into(),
        })
    }

    fn collect(&mut self) -> Result<SnceProgress> {
        let d = match self.preloaded.take() {
            Some(d) => d,
            None => self.collect_from_expert()?,
        };
        self.set_demos(d);
        let d = self.demos.as_ref().expect("just set");
        Ok(SnceProgress::Demonstrations {
            frames: d.len(),
            train: self.train.len(),
            validation: self.validation.len(),
            contrastive: self.train.iter().filter(|t| self.horizon_ok(**t)).count(),
        })
    }

    fn collect_from_expert(&self) -> Result<Demos> {
        let (expert, rule) = self.expert.clone().ok_or_else(|| Error::Config {
            path: "data.expert".into(),
            message: "the demonstrations need the expert model".into(),
        })?;
        collect(
            &self.settings,
            crowdnav::seed::sub_seed(self.cfg.seed, "snce-demo-scenes", 0),
            self.cfg.seed,
            self.cfg.data.episodes,
            expert,
            &rule,
            self.cfg.data.noise,
            self.cfg.data.gamma,
            self.cfg.net.max_humans,
        )
    }

    /// Installs the demonstrations and splits them as the authors do: frames of value ≤ 0
    /// dropped, the last `validation` share held out, the first `percent_label` of the rest
    /// trained on, in order.
    pub(crate) fn set_demos(&mut self, d: Demos) {
        let samples: Vec<usize> = (0..d.len()).filter(|t| d.value[*t] > 0.0).collect();
        let n = samples.len();
        let cut = ((1.0 - self.cfg.data.validation) * n as f64) as usize;
        let train =
            ((1.0 - self.cfg.data.validation) * n as f64 * self.cfg.data.percent_label) as usize;
        self.train = samples[..train.min(cut)].to_vec();
        self.validation = samples[cut..].to_vec();
        self.demos = Some(d);
    }

    /// Whether frame `t`'s horizon stays inside its episode.
    fn horizon_ok(&self, t: usize) -> bool {
        let d = self.demos.as_ref().expect("demonstrations collected");
        let h = self.cfg.contrast.horizon;
        t + h < d.len() && d.episode[t + h] == d.episode[t]
    }

    fn batch(&self, idx: &[usize], rng: &mut impl rand::Rng, contrast: bool) -> Result<Batch> {
        let d = self.demos.as_ref().expect("demonstrations collected");
        let cfg = &self.cfg.net;
        let (n, w) = (cfg.max_humans, cfg.human_features());
        let b = idx.len();
        let (mut robot, mut humans, mut mask) =
            (vec![0f32; b * 6], vec![0f32; b * n * w], vec![0f32; b * n]);
        let mut target = Vec::with_capacity(2 * b);
        for (k, &t) in idx.iter().enumerate() {
            sail_input(
                cfg,
                d.robot_state(t),
                &d.human_states(t),
                &mut robot[6 * k..6 * k + 6],
                &mut humans[k * n * w..(k + 1) * n * w],
                &mut mask[k * n..(k + 1) * n],
            );
            target.extend_from_slice(&d.action[2 * t..2 * t + 2]);
        }
        let mut out = Batch {
            robot,
            humans,
            mask,
            target,
            contrast: None,
        };
        if !contrast {
            return Ok(out);
        }
        let c = &self.cfg.contrast;
        let h = c.horizon;
        let m = h * n * ZONE.len();
        let rows: Vec<u32> = (0..b)
            .filter(|k| self.horizon_ok(idx[*k]))
            .map(|k| k as u32)
            .collect();
        if rows.is_empty() {
            return Ok(out);
        }
        let nv = rows.len();
        let noise = c.noise_local as f32;
        let mut jitter = |x: f32| x + (rng.random::<f32>() - 0.5) * noise;
        let (mut pos, mut neg, mut neg_mask) = (
            Vec::with_capacity(nv * h * 2),
            Vec::with_capacity(nv * m * 2),
            Vec::with_capacity(nv * m),
        );
        let sep = c.min_separation as f32;
        for &k in &rows {
            let t = idx[k as usize];
            let here = d.robot_position(t);
            for s in 1..=h {
                let p = d.robot_position(t + s);
                pos.push(jitter(p[0]) - here[0]);
                pos.push(jitter(p[1]) - here[1]);
            }
            let real = d.n_real[t] as usize;
            for s in 1..=h {
                for j in 0..n {
                    let q = d.human_position(t + s, j);
                    for z in ZONE {
                        neg.push(jitter(q[0] + sep * z[0]) - here[0]);
                        neg.push(jitter(q[1] + sep * z[1]) - here[1]);
                        neg_mask.push((j < real) as u8 as f32);
                    }
                }
            }
        }
        let half = (h as f32 - 1.0) / 2.0;
        let pos_time: Vec<f32> = (0..h).map(|s| s as f32 - half).collect();
        let neg_time: Vec<f32> = (0..h)
            .flat_map(|s| std::iter::repeat_n(s as f32 - half, n * ZONE.len()))
            .collect();
        out.contrast = Some((
            rows,
            EventSamples {
                frames: nv,
                horizon: h,
                negatives: m,
                pos,
                pos_time,
                neg,
                neg_time,
                neg_mask,
            },
        ));
        Ok(out)
    }

    fn train_epoch(&mut self) -> Result<EpochLog> {
        let epoch = self.epoch;
        let mut order = self.train.clone();
        let mut rng = crowdnav::seed::stream_rng(self.cfg.seed, "snce-epoch", epoch);
        rand::seq::SliceRandom::shuffle(order.as_mut_slice(), &mut rng);
        let mut noise = crowdnav::seed::stream_rng(self.cfg.seed, "snce-noise", epoch);
        let weight = self.cfg.contrast.weight;
        let lr = self.plateau.lr;
        let (mut sum, mut sum_bc, mut sum_nce, mut k, mut k_nce) = (0.0, 0.0, 0.0, 0usize, 0usize);
        let at = || format!("epoch {}", epoch + 1);
        let mut g = vec![0f32; self.flat.len()];
        for idx in order.chunks(self.cfg.bc.batch_size) {
            let batch = self.batch(idx, &mut noise, weight > 0.0)?;
            let events = batch.contrast.as_ref().map(|(rows, samples)| Events {
                rows,
                samples,
                tau: self.cfg.contrast.temperature as f32,
                weight: weight as f32,
            });
            let step = self.net.fused().train_step(
                &self.flat,
                batch.frames(),
                &batch.target,
                events,
                &mut g,
            );
            let mut value = step.bc;
            if batch.contrast.is_some() {
                sum_nce += step.nce;
                k_nce += 1;
                value += weight * step.nce;
            }
            if !value.is_finite() {
                return Err(Error::NonFinite {
                    at: at(),
                    what: "loss",
                });
            }
            if g.iter().any(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    at: at(),
                    what: "gradient",
                });
            }
            self.adam.step(&mut self.flat, &g, lr);
            if self.flat.iter().any(|x| !x.is_finite()) {
                return Err(Error::NonFinite {
                    at: at(),
                    what: "parameter vector",
                });
            }
            sum += value;
            sum_bc += step.bc;
            k += 1;
        }
        self.net.set_flat(&self.flat)?;
        let mean = |s: f64, n: usize| if n > 0 { s / n as f64 } else { f64::NAN };
        let loss = mean(sum, k);
        let b = &self.cfg.bc;
        self.plateau.step(
            loss,
            &PlateauParams {
                factor: b.plateau_factor,
                patience: b.plateau_patience,
                threshold: b.plateau_threshold,
                cooldown: b.plateau_cooldown,
                min_lr: b.min_learning_rate,
            },
        );
        self.epoch += 1;
        let validation_loss = if self.epoch.is_multiple_of(5) || self.epoch == self.cfg.bc.epochs {
            self.validation_loss()?
        } else {
            f64::NAN
        };
        Ok(EpochLog {
            epoch: self.epoch,
            learning_rate: lr,
            loss,
            bc_loss: mean(sum_bc, k),
            nce_loss: mean(sum_nce, k_nce),
            validation_loss,
        })
    }

    /// Behaviour-cloning MSE on the validation frames.
    pub fn validation_loss(&self) -> Result<f64> {
        let mut rng = crowdnav::seed::stream_rng(0, "unused", 0);
        let (mut sum, mut n) = (0.0, 0usize);
        for idx in self.validation.chunks(1024) {
            let batch = self.batch(idx, &mut rng, false)?;
            let action = self.net.fused().actions(&self.flat, batch.frames());
            sum += action
                .iter()
                .zip(&batch.target)
                .map(|(a, t)| ((a - t) * (a - t)) as f64)
                .sum::<f64>();
            n += 2 * idx.len();
        }
        Ok(if n > 0 { sum / n as f64 } else { f64::NAN })
    }

    /// Greedy evaluation on `log.eval_seed`: per setting (successes, collisions, group
    /// intersections).
    pub fn evaluate(&self) -> Result<Vec<eval::ValidationRow>> {
        let net = Arc::new(self.net.clone());
        Ok(eval::validate(
            &self.settings,
            self.cfg.log.eval_seed,
            self.cfg.log.eval_trials,
            &self.cfg.name,
            || eval::SailPolicy::new(net.clone()),
        )?)
    }

    /// Writes the student as a model file named by the config.
    pub fn save_model(&self, path: &std::path::Path, extra: serde_json::Value) -> Result<()> {
        let mut meta = serde_json::json!({
            "train_config": self.cfg,
            "epoch": self.epoch,
        });
        if let (Some(m), serde_json::Value::Object(e)) = (meta.as_object_mut(), extra) {
            m.extend(e);
        }
        policy::sail::file::save(&self.net, &self.cfg.name, meta, path)?;
        Ok(())
    }
}
