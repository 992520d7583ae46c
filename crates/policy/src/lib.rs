//! `policy`: the paper's attention actor-critic (Section IV.B, Table II, Fig. 3) on candle.
//!
//! Layer 0 of groupnav (beside `crowd-geom`): it depends on no workspace crate;
//! observations come in as `f32` rows (SARL's 13 robot-centric features per pedestrian,
//! then a mask value).
//!
//! - [`Network`]: the flat parameter `Var`, a candle forward pass whose backward pass is
//!   hand-written (`kernel.rs`, checked against the same network built from candle ops,
//!   [`reference_forward`]), and a graph-free forward for acting.
//! - [`act`]: argmax and seeded sampling.
//! - [`sail`]: Social-NCE's student network (continuous velocities) and its contrastive
//!   heads and loss, on candle ops; [`sail_kernel`]: its training step (behaviour cloning
//!   plus the event loss) and forward pass hand-written on `gemm`, checked against them;
//!   [`sail_synthetic`]: a random minibatch for its tests and benchmark.
//! - [`file`]: safetensors model files with the config and name in their metadata.
//!
//! Weights are initialised from our own seeded RNG; parameters live in one vector in name
//! order; results do not depend on the thread count (tested).
#![warn(missing_docs)]

pub mod act;
pub mod adam;
pub mod checkpoint;
mod config;
mod error;
pub mod file;
mod kernel;
mod layout;
mod matmul;
mod nce_op;
mod network;
mod op;
mod reference;
pub mod sail;
pub mod sail_file;
pub mod sail_kernel;
pub mod sail_synthetic;

pub use config::NetConfig;
pub use error::{Error, Result};
pub use layout::{Layout, ParamSpec};
pub use network::{Network, Output};
pub use reference::reference_forward;
