//! The student network of Social-NCE's CrowdNav experiments ("SAIL", Liu et al. 2021), a
//! continuous (vx, vy) regressor, and the heads of the Social-NCE contrastive loss (a
//! projection head for the query and an event encoder for the keys), all on candle ops
//! over one flat parameter `Var` in name order.
//!
//! Pedestrians are padded to `max_humans` rows with a mask (the authors' network has a
//! fixed count): a padded row gets no attention and is left out of every other row's
//! relative states.

pub mod file;
pub mod fused;
mod nce_op;
mod reference;
pub mod synthetic;

use std::collections::HashMap;

use candle_core::{D, Device, Tensor, Var};
use rand::RngExt;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

use crate::layers::{ParamSpec, lay_out, spec};
use crate::{Error, Result};
use fused::SailFused;
pub use nce_op::{EventSamples, event_nce};
pub use reference::SailReference;

/// Sizes of the student and its contrastive heads (default: the authors').
#[derive(Debug, Clone, PartialEq, Eq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SailConfig {
    /// Pedestrian rows (default: 10; the authors' network was built for 5).
    pub max_humans: usize,
    /// Hidden and embedding width (default: 64).
    pub hidden: usize,
    /// Width of the robot and pedestrian encodings (default: 32).
    pub local: usize,
    /// Projection head's hidden width (default: 16).
    pub head_hidden: usize,
    /// Width of the contrastive embedding (default: 8).
    pub head_dim: usize,
    /// Event encoder's hidden width (default: 8).
    pub event_hidden: usize,
}

impl Default for SailConfig {
    fn default() -> Self {
        Self {
            max_humans: 10,
            hidden: 64,
            local: 32,
            head_hidden: 16,
            head_dim: 8,
            event_hidden: 8,
        }
    }
}

impl SailConfig {
    /// Checks the sizes.
    pub fn validate(&self) -> Result<()> {
        for (field, v) in [
            ("max_humans", self.max_humans),
            ("hidden", self.hidden),
            ("local", self.local),
            ("head_hidden", self.head_hidden),
            ("head_dim", self.head_dim),
            ("event_hidden", self.event_hidden),
        ] {
            if v == 0 {
                return Err(Error::InvalidConfig {
                    field,
                    why: "must be at least 1".into(),
                });
            }
        }
        Ok(())
    }

    /// Features of one pedestrian row: its own (px, py, vx, vy), then every other slot's
    /// state relative to it.
    pub fn human_features(&self) -> usize {
        4 * self.max_humans
    }

    /// Every linear layer as (name, input, output), sorted by name.
    pub fn layers(&self) -> Vec<(String, usize, usize)> {
        let (h, l, n) = (self.hidden, self.local, self.human_features());
        let mut v: Vec<(String, usize, usize)> = [
            ("attention.0", h, h),
            ("attention.1", h, 1),
            ("event.encoder.0", 2 * self.event_hidden, self.event_hidden),
            ("event.encoder.1", self.event_hidden, self.head_dim),
            ("event.spatial", 2, self.event_hidden),
            ("event.temporal", 1, self.event_hidden),
            ("head.0", h, self.head_hidden),
            ("head.1", self.head_hidden, self.head_dim),
            ("human_encoder.0", n, h),
            ("human_encoder.1", h, h),
            ("human_head", h, l),
            ("joint_embedding", 2 * l, h),
            ("joint_encoder", 2 * h, h),
            ("pairwise.0", h, h),
            ("pairwise.1", h, h),
            ("planner", h, 2),
            ("robot_encoder.0", 4, l),
            ("robot_encoder.1", l, l),
            ("task_encoder.0", 4, h),
            ("task_encoder.1", h, h),
        ]
        .into_iter()
        .map(|(name, i, o)| (name.to_owned(), i, o))
        .collect();
        v.sort();
        v
    }

    /// Every tensor and its place in the flat vector, in name order, and the total length.
    pub fn tensors(&self) -> (Vec<ParamSpec>, usize) {
        let mut named: Vec<(String, Vec<usize>)> = Vec::new();
        for (name, i, o) in self.layers() {
            named.push((format!("{name}.bias"), vec![o]));
            named.push((format!("{name}.weight"), vec![o, i]));
        }
        lay_out(named)
    }
}

/// Writes one observation's network input: the robot's `[px, py, vx, vy, gx, gy]` (world
/// frame), each pedestrian row (its `[px, py, vx, vy]`, then every other slot's state minus
/// its own, zeros for padded slots) and the mask. `humans` holds the real pedestrians.
pub fn sail_input(
    cfg: &SailConfig,
    robot: [f32; 6],
    humans: &[[f32; 4]],
    robot_out: &mut [f32],
    human_out: &mut [f32],
    mask_out: &mut [f32],
) {
    let (n, w) = (cfg.max_humans, cfg.human_features());
    robot_out[..6].copy_from_slice(&robot);
    let real = humans.len().min(n);
    for i in 0..n {
        let row = &mut human_out[i * w..(i + 1) * w];
        row.fill(0.0);
        mask_out[i] = (i < real) as u8 as f32;
        if i >= real {
            continue;
        }
        row[..4].copy_from_slice(&humans[i]);
        // Others in slot order, skipping itself (the authors' MultiAgentTransform).
        let mut k = 1;
        for (j, other) in humans.iter().enumerate().take(real) {
            if j == i {
                continue;
            }
            for d in 0..4 {
                row[4 * k + d] = other[d] - humans[i][d];
            }
            k += 1;
        }
    }
}

/// The student and its contrastive heads.
#[derive(Debug, Clone)]
pub struct SailNet {
    tensors: Vec<ParamSpec>,
    size: usize,
    params: Var,
    /// The same parameters as plain values, for the hand-written forward pass.
    values: Vec<f32>,
    /// The configuration and the hand-written pass built from it.
    fused: SailFused,
}

/// What a forward pass gives.
#[derive(Debug, Clone)]
pub struct SailOutput {
    /// `(b, 2)` velocities.
    pub action: Tensor,
    /// `(b, hidden)` joint feature (the contrastive loss's query comes from it).
    pub feat_joint: Tensor,
}

impl SailNet {
    /// A network with PyTorch's default initialisation (uniform in ±1/√fan_in for weights
    /// and biases), drawn from `seed`.
    pub fn new(cfg: SailConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let (tensors, size) = cfg.tensors();
        let mut flat = vec![0f32; size];
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(seed);
        for t in &tensors {
            let fan_in = if t.name.ends_with(".weight") {
                t.shape[1]
            } else {
                // A bias's fan-in is its layer's input width.
                let w = t.name.trim_end_matches(".bias").to_owned() + ".weight";
                spec(&tensors, &w).shape[1]
            };
            let bound = 1.0 / (fan_in as f32).sqrt();
            for x in &mut flat[t.offset..t.offset + t.len()] {
                *x = rng.random_range(-bound..bound);
            }
        }
        Self::from_flat(cfg, flat)
    }

    /// A network with the given flat parameters.
    pub fn from_flat(cfg: SailConfig, flat: Vec<f32>) -> Result<Self> {
        cfg.validate()?;
        let (tensors, size) = cfg.tensors();
        if flat.len() != size {
            return Err(Error::Shape {
                what: "SAIL parameters",
                expected: size.to_string(),
                got: flat.len().to_string(),
            });
        }
        let params = Var::from_tensor(&Tensor::from_slice(&flat, size, &Device::Cpu)?)?;
        Ok(Self {
            fused: SailFused::new(&cfg),
            tensors,
            size,
            params,
            values: flat,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SailConfig {
        self.fused.config()
    }

    /// The hand-written step and forward pass for this configuration.
    pub fn fused(&self) -> &SailFused {
        &self.fused
    }

    /// Tensor names, shapes and offsets in name order.
    pub fn tensors(&self) -> &[ParamSpec] {
        &self.tensors
    }

    /// Number of parameters.
    pub fn size(&self) -> usize {
        self.size
    }

    /// The flat parameter `Var`.
    pub fn params(&self) -> &Var {
        &self.params
    }

    /// The parameters as values.
    pub fn flat(&self) -> Result<Vec<f32>> {
        Ok(self.values.clone())
    }

    /// Replaces the parameters.
    pub fn set_flat(&mut self, flat: &[f32]) -> Result<()> {
        if flat.len() != self.size {
            return Err(Error::Shape {
                what: "SAIL parameters",
                expected: self.size.to_string(),
                got: flat.len().to_string(),
            });
        }
        self.params
            .set(&Tensor::from_slice(flat, flat.len(), &Device::Cpu)?)?;
        self.values.copy_from_slice(flat);
        Ok(())
    }

    /// The candle-nn twin of the network over these parameters (gradients flow back into
    /// [`SailNet::params`]).
    pub fn reference(&self) -> Result<SailReference> {
        let mut tensors = HashMap::new();
        let flat = self.params.as_tensor();
        for t in &self.tensors {
            let x = flat
                .narrow(0, t.offset, t.len())?
                .reshape(t.shape.as_slice())?;
            tensors.insert(t.name.clone(), x);
        }
        let vb = candle_nn::VarBuilder::from_tensors(tensors, flat.dtype(), flat.device());
        SailReference::new(self.config(), vb)
    }

    /// The forward pass on candle ops: `robot (b, 6)`, `humans (b, max_humans,
    /// 4·max_humans)`, `mask (b, max_humans)` (see [`sail_input`]).
    pub fn forward(&self, robot: &Tensor, humans: &Tensor, mask: &Tensor) -> Result<SailOutput> {
        self.reference()?.forward(robot, humans, mask)
    }

    /// The normalised query of the contrastive loss: `feat (b, hidden)` → `(b, head_dim)`.
    pub fn query(&self, feat: &Tensor) -> Result<Tensor> {
        self.reference()?.query(feat)
    }

    /// The normalised keys of events: `space (.., 2)` and `time (.., 1)` → `(.., head_dim)`.
    pub fn key(&self, space: &Tensor, time: &Tensor) -> Result<Tensor> {
        self.reference()?.key(space, time)
    }

    /// Velocities for a batch of plain inputs (acting), by the hand-written forward pass
    /// ([`SailFused::actions`], equal to [`Self::forward`]; tested).
    pub fn act(&self, robot: &[f32], humans: &[f32], mask: &[f32]) -> Result<Vec<f32>> {
        let (n, w) = (self.config().max_humans, self.config().human_features());
        let b = robot.len() / 6;
        if robot.len() != 6 * b || humans.len() != b * n * w || mask.len() != b * n {
            return Err(Error::Shape {
                what: "SAIL inputs",
                expected: format!("{b} frames of 6, {n}×{w} and {n} values"),
                got: format!("{}, {} and {}", robot.len(), humans.len(), mask.len()),
            });
        }
        Ok(self.fused.actions(
            &self.values,
            fused::Frames {
                frames: b,
                robot,
                humans,
                mask,
            },
        ))
    }
}

/// Softmax over the last dimension where `mask` is 1 (rows of zeros for an all-masked row),
/// built from differentiable ops.
pub fn masked_softmax(logit: &Tensor, mask: &Tensor) -> Result<Tensor> {
    let big = ((mask.ones_like()? - mask)? * 1e9)?;
    let shifted = (logit - &big)?;
    let max = shifted.max_keepdim(D::Minus1)?.detach();
    let e = (shifted.broadcast_sub(&max)?.exp()? * mask)?;
    let sum = (e.sum_keepdim(D::Minus1)? + 1e-30)?;
    Ok(e.broadcast_div(&sum)?)
}

/// `x / max(‖x‖, 1e-12)` over the last dimension.
pub fn l2_normalise(x: &Tensor) -> Result<Tensor> {
    let norm = x
        .sqr()?
        .sum_keepdim(D::Minus1)?
        .sqrt()?
        .clamp(1e-12, f64::MAX)?;
    Ok(x.broadcast_div(&norm)?)
}

/// The InfoNCE loss of Social-NCE's event sampling: for every frame b and horizon step k,
/// cross-entropy with label 0 over `[q_b·k⁺_{b,k}, q_b·k⁻_{b,m} for every m]/τ`, negatives
/// with `neg_mask` 0 left out; the mean over every (b, k).
///
/// `query (b, d)`, `pos (b, h, d)`, `neg (b, m, d)`, `neg_mask (b, m)` (all keys normalised).
pub fn info_nce(
    query: &Tensor,
    pos: &Tensor,
    neg: &Tensor,
    neg_mask: &Tensor,
    tau: f64,
) -> Result<Tensor> {
    let q = query.unsqueeze(1)?;
    let sim_pos = (pos.broadcast_mul(&q)?.sum(2)? / tau)?; // (b, h)
    let sim_neg = (neg.broadcast_mul(&q)?.sum(2)? / tau)?; // (b, m)
    let big = ((neg_mask.ones_like()? - neg_mask)? * 1e9)?;
    let sim_neg = (sim_neg - big)?;
    let (b, h) = sim_pos.dims2()?;
    let m = sim_neg.dims()[1];
    let neg_all = sim_neg.unsqueeze(1)?.broadcast_as((b, h, m))?;
    let logits = Tensor::cat(&[&sim_pos.unsqueeze(2)?, &neg_all.contiguous()?], 2)?; // (b, h, 1 + m)
    let max = logits.max_keepdim(2)?.detach();
    let lse = (logits.broadcast_sub(&max)?.exp()?.sum_keepdim(2)?.log()? + &max)?.squeeze(2)?;
    Ok((lse - sim_pos)?.mean_all()?)
}
