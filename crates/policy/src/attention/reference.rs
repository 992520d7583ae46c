//! The attention actor-critic written as candle's own model files are written: structs of
//! `candle_nn::Linear` built from a `VarBuilder` whose prefixes are the tensor names, and a
//! `forward` with one layer per line. This is the network to read; the fused pass
//! (`fused.rs`) must give its outputs and, through candle's autograd, its gradients
//! (tested in any float dtype).

use std::collections::HashMap;

use candle_core::{Module, Result, Tensor};
use candle_nn::{Linear, VarBuilder, linear};

use crate::NetConfig;
use crate::attention::Layout;
use crate::blocks::masked_softmax;

/// Linear layers `prefix.0`, `prefix.1`, … with ReLU between them (and after the last
/// unless `last_linear`).
struct Mlp {
    layers: Vec<Linear>,
    last_linear: bool,
}

impl Mlp {
    fn new(input: usize, widths: &[usize], last_linear: bool, vb: VarBuilder) -> Result<Self> {
        let mut layers = Vec::with_capacity(widths.len());
        let mut i = input;
        for (k, &o) in widths.iter().enumerate() {
            layers.push(linear(i, o, vb.pp(k.to_string()))?);
            i = o;
        }
        Ok(Self {
            layers,
            last_linear,
        })
    }
}

impl Module for Mlp {
    fn forward(&self, x: &Tensor) -> Result<Tensor> {
        let mut h = x.clone();
        for (k, layer) in self.layers.iter().enumerate() {
            h = layer.forward(&h)?;
            if !(self.last_linear && k + 1 == self.layers.len()) {
                h = h.relu()?;
            }
        }
        Ok(h)
    }
}

/// The network (Table II): MLP1 `embedding`, MLP2 `interaction`, MLP3 `attention` (to one
/// score), MLP4 `joint`, and the `policy` and `value` heads; a wall-aware network also has
/// the wall rows' embedding `walls`.
pub struct AttentionReference {
    cfg: NetConfig,
    embedding: Mlp,
    walls: Option<Mlp>,
    interaction: Mlp,
    attention: Mlp,
    joint: Mlp,
    policy: Linear,
    value: Linear,
}

impl AttentionReference {
    /// The layers of `cfg`, with their tensors from `vb` (`embedding.0.weight`, …).
    pub fn new(cfg: &NetConfig, vb: VarBuilder) -> Result<Self> {
        let (e, z) = (cfg.embed(), cfg.joint());
        let mut scores = cfg.mlp3.clone();
        scores.push(1);
        Ok(Self {
            embedding: Mlp::new(cfg.row_features, &cfg.mlp1, false, vb.pp("embedding"))?,
            walls: if cfg.sees_walls() {
                Some(Mlp::new(
                    cfg.row_features,
                    &cfg.mlp_walls,
                    false,
                    vb.pp("walls"),
                )?)
            } else {
                None
            },
            interaction: Mlp::new(e, &cfg.mlp2, true, vb.pp("interaction"))?,
            attention: Mlp::new(2 * e, &scores, true, vb.pp("attention"))?,
            joint: Mlp::new(
                cfg.self_features + cfg.interaction(),
                &cfg.mlp4,
                false,
                vb.pp("joint"),
            )?,
            policy: linear(z, cfg.n_actions, vb.pp("policy"))?,
            value: linear(z, 1, vb.pp("value"))?,
            cfg: cfg.clone(),
        })
    }

    /// `input (b, n, f + 1)` (the features of every row, then its mask; the pedestrian rows,
    /// then the wall rows) to the output rows `(b, n_actions + 1 + n)`: logits, value,
    /// attention weights.
    pub fn forward(&self, input: &Tensor) -> Result<Tensor> {
        let (f, s) = (self.cfg.row_features, self.cfg.self_features);
        let (nh, nw) = (self.cfg.max_humans, self.cfg.max_walls);
        let x = input.narrow(2, 0, f)?; // (b, n, f)
        let mask = input.narrow(2, f, 1)?; // (b, n, 1)
        let e = match &self.walls {
            None => self.embedding.forward(&x)?, // (b, n, e)
            Some(walls) => {
                let people = self.embedding.forward(&x.narrow(1, 0, nh)?)?; // (b, nh, e)
                let walls = walls.forward(&x.narrow(1, nh, nw)?)?; // (b, nw, e)
                Tensor::cat(&[&people, &walls], 1)? // (b, n, e)
            }
        };
        let count = mask.sum_keepdim(1)?.maximum(1.0)?; // (b, 1, 1)
        let mean = e
            .broadcast_mul(&mask)?
            .sum_keepdim(1)?
            .broadcast_div(&count)?;
        let pair = Tensor::cat(&[&e, &mean.broadcast_as(e.shape())?], 2)?; // (b, n, 2e)
        let scores = self.attention.forward(&pair)?.squeeze(2)?; // (b, n)
        let alpha = masked_softmax(&scores, &mask.squeeze(2)?)?; // (b, n)
        let g = self.interaction.forward(&e)?; // (b, n, i)
        let crowd = g.broadcast_mul(&alpha.unsqueeze(2)?)?.sum(1)?; // (b, i)
        let me = x.narrow(1, 0, 1)?.narrow(2, 0, s)?.squeeze(1)?; // (b, s)
        let z = self.joint.forward(&Tensor::cat(&[&me, &crowd], 1)?)?; // (b, z)
        let logits = self.policy.forward(&z)?; // (b, n_actions)
        let value = self.value.forward(&z)?; // (b, 1)
        Tensor::cat(&[&logits, &value, &alpha], 1)
    }
}

/// The output rows `(b, n_actions + 1 + n)` for `input (b, n, f + 1)` and flat `params`
/// (in `layout` order): [`AttentionReference`] with every tensor a slice of `params`, so
/// that gradients flow back into the flat vector.
pub fn reference_forward(
    cfg: &NetConfig,
    layout: &Layout,
    input: &Tensor,
    params: &Tensor,
) -> Result<Tensor> {
    let mut tensors = HashMap::new();
    for p in &layout.params {
        let t = params
            .narrow(0, p.offset, p.len())?
            .reshape(p.shape.as_slice())?;
        tensors.insert(p.name.clone(), t);
    }
    let vb = VarBuilder::from_tensors(tensors, params.dtype(), params.device());
    AttentionReference::new(cfg, vb)?.forward(input)
}
