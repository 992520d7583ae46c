//! The network: its configuration, layout and flat parameter `Var`, the candle forward pass
//! with its fused backward, and a graph-free forward for acting.

use std::sync::Arc;

use candle_core::{Device, Tensor, Var};

use crate::attention::Layout;
use crate::attention::fused;
use crate::attention::op::AttentionOp;
use crate::{Error, NetConfig, Result};

/// The attention actor-critic.
#[derive(Debug, Clone)]
pub struct AttentionNet {
    cfg: Arc<NetConfig>,
    layout: Arc<Layout>,
    params: Var,
}

/// One forward pass for a batch, as plain values.
#[derive(Debug, Clone, PartialEq)]
pub struct Output {
    /// `b × n_actions` logits.
    pub logits: Vec<f32>,
    /// `b` values.
    pub values: Vec<f32>,
    /// `b × rows` attention weights, pedestrian slots then wall slots (0 for masked rows).
    pub attention: Vec<f32>,
}

impl AttentionNet {
    /// A network with weights drawn from `seed` (see [`Layout::init`]).
    pub fn new(cfg: NetConfig, seed: u64) -> Result<Self> {
        cfg.validate()?;
        let layout = Layout::new(&cfg);
        let flat = layout.init(seed);
        Self::from_flat(cfg, flat)
    }

    /// A network with the given flat parameters (in [`Layout`] order).
    pub fn from_flat(cfg: NetConfig, flat: Vec<f32>) -> Result<Self> {
        cfg.validate()?;
        let layout = Layout::new(&cfg);
        if flat.len() != layout.size {
            return Err(Error::Shape {
                what: "flat parameters",
                expected: layout.size.to_string(),
                got: flat.len().to_string(),
            });
        }
        let n = flat.len();
        let params = Var::from_tensor(&Tensor::from_vec(flat, n, &Device::Cpu)?)?;
        Ok(Self {
            cfg: Arc::new(cfg),
            layout: Arc::new(layout),
            params,
        })
    }

    /// The configuration.
    pub fn config(&self) -> &NetConfig {
        &self.cfg
    }

    /// Where each tensor lives in the flat parameters.
    pub fn layout(&self) -> &Layout {
        &self.layout
    }

    /// The flat parameter `Var` (what an optimiser updates).
    pub fn params(&self) -> &Var {
        &self.params
    }

    /// The parameters as values.
    pub fn flat(&self) -> Result<Vec<f32>> {
        Ok(self.params.as_tensor().to_vec1()?)
    }

    /// Replaces the parameters.
    pub fn set_flat(&self, flat: &[f32]) -> Result<()> {
        if flat.len() != self.layout.size {
            return Err(Error::Shape {
                what: "flat parameters",
                expected: self.layout.size.to_string(),
                got: flat.len().to_string(),
            });
        }
        self.params
            .set(&Tensor::from_slice(flat, flat.len(), &Device::Cpu)?)?;
        Ok(())
    }

    /// The forward pass as a candle op with a backward pass into [`AttentionNet::params`]:
    /// `input (b, rows, row_features + 1)` (features, then the mask; `rows` =
    /// [`NetConfig::rows`]) gives `(b, n_actions + 1 + rows)`: logits, value, attention
    /// weights.
    pub fn forward(&self, input: &Tensor) -> Result<Tensor> {
        let op = AttentionOp::new(self.cfg.clone(), self.layout.clone());
        Ok(input.apply_op2(self.params.as_tensor(), op)?)
    }

    /// The same forward pass without a candle graph, for acting: `input` holds
    /// `b × rows × (row_features + 1)` values.
    pub fn forward_values(&self, input: &[f32], b: usize) -> Result<Output> {
        let want = b * self.cfg.rows() * self.cfg.input_width();
        if input.len() != want {
            return Err(Error::Shape {
                what: "network input",
                expected: format!("{want} values (batch {b})"),
                got: input.len().to_string(),
            });
        }
        let flat = self.flat()?;
        Ok(self.forward_with(&flat, input, b))
    }

    /// [`AttentionNet::forward_values`] with the parameters already read out.
    pub fn forward_with(&self, flat: &[f32], input: &[f32], b: usize) -> Output {
        let parts = fused::forward_split(&self.cfg, &self.layout, flat, input, b);
        let rows = fused::joined_output(&parts);
        let (a, ow, n) = (self.cfg.n_actions, self.cfg.output_width(), self.cfg.rows());
        let mut out = Output {
            logits: Vec::with_capacity(b * a),
            values: Vec::with_capacity(b),
            attention: Vec::with_capacity(b * n),
        };
        for row in rows.chunks_exact(ow) {
            out.logits.extend_from_slice(&row[..a]);
            out.values.push(row[a]);
            out.attention.extend_from_slice(&row[a + 1..]);
        }
        out
    }
}
