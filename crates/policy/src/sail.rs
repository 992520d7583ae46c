//! The student network of Social-NCE's CrowdNav experiments ("SAIL", Liu et al. 2021), a
//! continuous (vx, vy) regressor, and the heads of the Social-NCE contrastive loss (a
//! projection head for the query and an event encoder for the keys), all on candle ops
//! over one flat parameter `Var` in name order.
//!
//! Pedestrians are padded to `max_humans` rows with a mask (the authors' network has a
//! fixed count): a padded row gets no attention and is left out of every other row's
//! relative states.

use candle_core::{D, Device, Tensor, Var};
use rand::RngExt;
use rand::SeedableRng;
use serde::{Deserialize, Serialize};

pub use crate::nce_op::{EventSamples, event_nce};
use crate::sail_kernel::SailKernel;
use crate::{Error, Result};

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

    /// Every tensor as (name, shape, offset) in the flat vector, in name order, and the
    /// total length.
    pub fn tensors(&self) -> (Vec<(String, Vec<usize>, usize)>, usize) {
        let mut named: Vec<(String, Vec<usize>)> = Vec::new();
        for (name, i, o) in self.layers() {
            named.push((format!("{name}.bias"), vec![o]));
            named.push((format!("{name}.weight"), vec![o, i]));
        }
        named.sort();
        let mut offset = 0;
        let out = named
            .into_iter()
            .map(|(name, shape)| {
                let at = offset;
                offset += shape.iter().product::<usize>();
                (name, shape, at)
            })
            .collect();
        (out, offset)
    }
}

/// The entry named `name` of a [`SailConfig::tensors`] list.
///
/// # Panics
/// If there is none: every name asked for is one of the layout's own.
pub(crate) fn tensor<'a>(
    tensors: &'a [(String, Vec<usize>, usize)],
    name: &str,
) -> &'a (String, Vec<usize>, usize) {
    tensors
        .iter()
        .find(|t| t.0 == name)
        .unwrap_or_else(|| panic!("{name} is not in the SAIL layout"))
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
    tensors: Vec<(String, Vec<usize>, usize)>,
    size: usize,
    params: Var,
    /// The same parameters as plain values, for the hand-written forward pass.
    values: Vec<f32>,
    /// The configuration and the hand-written pass built from it.
    kernel: SailKernel,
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
        for (name, shape, at) in &tensors {
            let fan_in = if name.ends_with(".weight") {
                shape[1]
            } else {
                // A bias's fan-in is its layer's input width.
                let w = name.trim_end_matches(".bias").to_owned() + ".weight";
                tensor(&tensors, &w).1[1]
            };
            let bound = 1.0 / (fan_in as f32).sqrt();
            let len: usize = shape.iter().product();
            for x in &mut flat[*at..at + len] {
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
            kernel: SailKernel::new(&cfg),
            tensors,
            size,
            params,
            values: flat,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &SailConfig {
        self.kernel.config()
    }

    /// The hand-written step and forward pass for this configuration.
    pub fn kernel(&self) -> &SailKernel {
        &self.kernel
    }

    /// Tensor names, shapes and offsets in name order.
    pub fn tensors(&self) -> &[(String, Vec<usize>, usize)] {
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

    fn slice(&self, name: &str) -> Result<Tensor> {
        let (_, shape, at) = tensor(&self.tensors, name);
        let len: usize = shape.iter().product();
        Ok(self
            .params
            .as_tensor()
            .narrow(0, *at, len)?
            .reshape(shape.as_slice())?)
    }

    /// `x · Wᵀ + b` over the last dimension of `x` (any leading dimensions).
    fn linear(&self, x: &Tensor, name: &str) -> Result<Tensor> {
        let w = self.slice(&format!("{name}.weight"))?;
        let b = self.slice(&format!("{name}.bias"))?;
        let dims = x.dims().to_vec();
        let last = *dims.last().expect("at least one dimension");
        let rows: usize = dims[..dims.len() - 1].iter().product();
        let y = x
            .reshape((rows, last))?
            .matmul(&w.t()?)?
            .broadcast_add(&b)?;
        let mut out = dims;
        *out.last_mut().expect("at least one dimension") = w.dims()[0];
        Ok(y.reshape(out)?)
    }

    fn relu_linear(&self, x: &Tensor, name: &str) -> Result<Tensor> {
        Ok(self.linear(x, name)?.relu()?)
    }

    /// The forward pass: `robot (b, 6)`, `humans (b, max_humans, 4·max_humans)`, `mask (b,
    /// max_humans)` (see [`sail_input`]).
    pub fn forward(&self, robot: &Tensor, humans: &Tensor, mask: &Tensor) -> Result<SailOutput> {
        let n = self.config().max_humans;
        let b = robot.dims()[0];
        let r4 = robot.narrow(1, 0, 4)?;
        let emb_robot = self.relu_linear(
            &self.relu_linear(&r4, "robot_encoder.0")?,
            "robot_encoder.1",
        )?;
        let feat_human = self.relu_linear(
            &self.relu_linear(humans, "human_encoder.0")?,
            "human_encoder.1",
        )?;
        let emb_human = self.relu_linear(&feat_human, "human_head")?;
        let emb_robot = emb_robot
            .unsqueeze(1)?
            .broadcast_as((b, n, self.config().local))?
            .contiguous()?;
        let emb_concat = Tensor::cat(&[&emb_robot, &emb_human], 2)?;
        let emb_pairwise = self.relu_linear(&emb_concat, "joint_embedding")?;
        let feat_pairwise = self.linear(
            &self.relu_linear(&emb_pairwise, "pairwise.0")?,
            "pairwise.1",
        )?;
        let logit = self
            .linear(
                &self.relu_linear(&emb_pairwise, "attention.0")?,
                "attention.1",
            )?
            .squeeze(2)?;
        let score = masked_softmax(&logit, mask)?;
        let feat_crowd = feat_pairwise.broadcast_mul(&score.unsqueeze(2)?)?.sum(1)?;
        let goal_rel = (robot.narrow(1, 4, 2)? - robot.narrow(1, 0, 2)?)?;
        let task_in = Tensor::cat(&[&goal_rel, &robot.narrow(1, 2, 2)?], 1)?;
        let feat_task = self.relu_linear(
            &self.relu_linear(&task_in, "task_encoder.0")?,
            "task_encoder.1",
        )?;
        let feat_joint = self.relu_linear(
            &Tensor::cat(&[&feat_task, &feat_crowd], 1)?,
            "joint_encoder",
        )?;
        let action = self.linear(&feat_joint, "planner")?;
        Ok(SailOutput { action, feat_joint })
    }

    /// The normalised query of the contrastive loss: `feat (b, hidden)` → `(b, head_dim)`.
    pub fn query(&self, feat: &Tensor) -> Result<Tensor> {
        l2_normalise(&self.linear(&self.relu_linear(feat, "head.0")?, "head.1")?)
    }

    /// The normalised keys of events: `space (.., 2)` and `time (.., 1)` → `(.., head_dim)`
    /// (the authors' EventEncoder: time and space embedded apart, then joined).
    pub fn key(&self, space: &Tensor, time: &Tensor) -> Result<Tensor> {
        let t = self.relu_linear(time, "event.temporal")?;
        let s = self.relu_linear(space, "event.spatial")?;
        let last = t.dims().len() - 1;
        let joined = Tensor::cat(&[&t, &s], last)?;
        l2_normalise(&self.linear(
            &self.relu_linear(&joined, "event.encoder.0")?,
            "event.encoder.1",
        )?)
    }

    /// Velocities for a batch of plain inputs (acting), by the hand-written forward pass
    /// ([`SailKernel::actions`], equal to [`Self::forward`]; tested).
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
        Ok(self.kernel.actions(
            &self.values,
            crate::sail_kernel::Frames {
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
