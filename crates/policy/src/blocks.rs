//! The candle building blocks that the networks' reference twins share, written once.

use candle_core::{D, Result, Tensor};

/// What a masked entry's logit is lowered by before the softmax: far below any real logit,
/// so that it never sets the row's maximum (its weight is then zeroed by the mask).
pub const MASKED_LOGIT: f64 = 1e9;

/// Softmax over the last dimension where `mask` is 1 (0 where it is 0, and a row of zeros
/// for an all-masked row), built from differentiable ops; `mask` broadcasts against
/// `logit`.
pub fn masked_softmax(logit: &Tensor, mask: &Tensor) -> Result<Tensor> {
    let big = ((mask.ones_like()? - mask)? * MASKED_LOGIT)?;
    let shifted = logit.broadcast_sub(&big)?;
    let max = shifted.max_keepdim(D::Minus1)?.detach();
    let e = shifted.broadcast_sub(&max)?.exp()?.broadcast_mul(mask)?;
    let sum = (e.sum_keepdim(D::Minus1)? + 1e-30)?;
    e.broadcast_div(&sum)
}
