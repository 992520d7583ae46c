//! `SailNet`, the one model type of the student: its parameters as one candle `Var` in
//! name order (for autograd in the reference twin's tests) and as plain values (for the
//! fused passes of `fused.rs`, which training and acting use), and its input rows.

use std::collections::HashMap;

use candle_core::{Device, Tensor, Var};
use rand::RngExt;
use rand::SeedableRng;

use super::fused::{self, SailFused};
use super::{SailConfig, SailReference};
use crate::layers::{ParamSpec, spec};
use crate::{Error, Result};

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
