//! The paper's attention actor-critic (Section IV.B, Table II, Fig. 3).
//!
//! - `config.rs`: [`NetConfig`], the layer widths (Table II's MLP1–MLP4);
//! - `layout.rs`: [`Layout`], where each tensor lives in the flat vector, and the seeded
//!   orthogonal initialisation;
//! - `net.rs`: [`AttentionNet`], the parameters and both forward passes;
//! - `fused.rs`: the hand-written forward and backward pass on `gemm`;
//! - `op.rs`: that pass as a candle `CustomOp2`, so candle's autograd trains through it;
//! - `profile.rs`: opt-in timers of the fused pass by layer group (benchmarks);
//! - `reference.rs`: the same network as candle-nn layers, one per line, which the fused
//!   pass is tested against (values and gradients). Read it first to learn the network.
//!
//! One vocabulary: Table II's MLP1, MLP2, MLP3 and MLP4 (the config's `mlp1`…`mlp4`) are the
//! embedding, interaction, attention and joint layers (tensors `embedding.k`,
//! `interaction.k`, `attention.k`, `joint.k`; the heads are `policy` and `value`).

mod config;
pub mod file;
pub(crate) mod fused;
mod layout;
mod net;
pub(crate) mod op;
pub mod profile;
mod reference;

pub use config::{NetConfig, WallFrame};
pub use layout::Layout;
pub use net::{AttentionNet, Output};
pub use reference::{AttentionReference, reference_forward};
