//! The student network of Social-NCE's CrowdNav experiments ("SAIL", Liu et al. 2021), a
//! continuous (vx, vy) regressor, and the heads of the Social-NCE contrastive loss (a
//! projection head for the query and an event encoder for the keys), all on candle ops
//! over one flat parameter `Var` in name order.
//!
//! Pedestrians are padded to `max_humans` rows with a mask (the authors' network has a
//! fixed count): a padded row gets no attention and is left out of every other row's
//! relative states.

mod config;
pub mod file;
pub mod fused;
mod layout;
mod nce_op;
mod net;
mod reference;
pub mod synthetic;

use candle_core::{D, Tensor};

use crate::Result;
pub use crate::blocks::masked_softmax;
pub use config::SailConfig;
pub use nce_op::{EventSamples, event_nce};
pub use net::{SailNet, SailOutput, sail_input};
pub use reference::SailReference;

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
