//! The same network built from plain candle ops (any float dtype), for tests: the fused op
//! must give its outputs and, through candle's autograd, its gradients.

use candle_core::{D, Result, Tensor};

use crate::NetConfig;
use crate::layout::{Layout, Linear};

fn linear(x: &Tensor, params: &Tensor, l: Linear) -> Result<Tensor> {
    let w = params
        .narrow(0, l.w, l.output * l.input)?
        .reshape((l.output, l.input))?;
    let b = params.narrow(0, l.b, l.output)?;
    x.broadcast_matmul(&w.t()?)?.broadcast_add(&b)
}

fn mlp(x: &Tensor, params: &Tensor, layers: &[Linear], last_linear: bool) -> Result<Tensor> {
    let mut h = x.clone();
    for (k, l) in layers.iter().enumerate() {
        h = linear(&h, params, *l)?;
        if !(last_linear && k + 1 == layers.len()) {
            h = h.relu()?;
        }
    }
    Ok(h)
}

/// The output rows `(b, n_actions + 1 + n)` for `input (b, n, f + 1)` and flat `params`.
pub fn reference_forward(
    cfg: &NetConfig,
    layout: &Layout,
    input: &Tensor,
    params: &Tensor,
) -> Result<Tensor> {
    let (f, s, n) = (cfg.row_features, cfg.self_features, cfg.max_humans);
    let x = input.narrow(2, 0, f)?;
    let mask = input.narrow(2, f, 1)?; // (b, n, 1)
    let e = mlp(&x, params, &layout.embedding, false)?;
    let count = mask.sum_keepdim(1)?.maximum(1.0)?; // (b, 1, 1)
    let mean = e
        .broadcast_mul(&mask)?
        .sum_keepdim(1)?
        .broadcast_div(&count)?;
    let att_in = Tensor::cat(&[&e, &mean.broadcast_as(e.shape())?], 2)?;
    let scores = mlp(&att_in, params, &layout.attention, true)?.squeeze(2)?; // (b, n)
    let mask2 = mask.squeeze(2)?;
    let masked = (scores.broadcast_mul(&mask2)? + (mask2.affine(1e4, -1e4))?)?;
    let max = masked.max_keepdim(D::Minus1)?.detach();
    let ex = masked.broadcast_sub(&max)?.exp()?.broadcast_mul(&mask2)?;
    let alpha = ex.broadcast_div(&ex.sum_keepdim(D::Minus1)?.maximum(1e-30)?)?;
    let g = mlp(&e, params, &layout.interaction, true)?;
    let crowd = g.broadcast_mul(&alpha.unsqueeze(2)?)?.sum(1)?;
    let me = x.narrow(1, 0, 1)?.narrow(2, 0, s)?.squeeze(1)?;
    let z = mlp(
        &Tensor::cat(&[&me, &crowd], 1)?,
        params,
        &layout.joint,
        false,
    )?;
    let logits = linear(&z, params, layout.policy)?;
    let value = linear(&z, params, layout.value)?;
    debug_assert_eq!(alpha.dims()[1], n);
    Tensor::cat(&[&logits, &value, &alpha], 1)
}
