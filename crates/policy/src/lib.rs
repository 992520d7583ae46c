//! `policy`: the networks of groupnav on candle: the paper's attention actor-critic
//! (Section IV.B, Table II, Fig. 3) and Social-NCE's SAIL student.
//!
//! Layer 1 of groupnav (beside `socialforce`): it depends on `groupnav-files` (model files
//! are written atomically) and no other workspace crate;
//! observations come in as `f32` rows (SARL's 13 robot-centric features per pedestrian,
//! then a mask value).
//!
//! - [`attention`]: [`AttentionNet`], the flat parameter `Var`, a candle forward pass whose
//!   backward pass is hand-written (`attention/fused.rs`, checked against the same network
//!   written as candle-nn layers, [`reference_forward`]), and a graph-free forward for
//!   acting.
//! - [`sail`]: Social-NCE's student network (continuous velocities) and its contrastive
//!   heads and loss, on candle ops; [`sail::fused`]: its training step (behaviour cloning
//!   plus the event loss) and forward pass hand-written on `gemm`, checked against them;
//!   [`sail::synthetic`]: a random minibatch for its tests and benchmark; [`sail::file`]:
//!   its model files.
//! - `layers.rs`: what both are built of (where a tensor lives in the flat vector, a dense
//!   layer and a chain of them, with their backward passes).
//! - [`act`]: argmax and seeded sampling; [`adam`]: Adam on a flat vector;
//!   [`checkpoint`]: the trainers' checkpoint format; [`file`]: the actor-critic's model
//!   files (the config and name in their metadata).
//!
//! Weights are initialised from our own seeded RNG; parameters live in one vector in name
//! order; results do not depend on the thread count (tested). `docs/policy.md` says what to
//! change to add a layer or a network.
#![warn(missing_docs)]

pub mod act;
pub mod adam;
pub mod attention;
pub mod blocks;
mod error;
mod layers;
mod matmul;
mod model_file;
pub mod sail;
mod storage;

pub use attention::file;
pub use attention::{AttentionNet, Layout, NetConfig, Output, WallFrame, reference_forward};
pub use error::{Error, Result};
pub use layers::ParamSpec;
