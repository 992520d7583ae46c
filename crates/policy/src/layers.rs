//! The building blocks both networks are made of: where a tensor lives in the one flat
//! parameter vector ([`ParamSpec`], [`Linear`]), and a dense layer and a chain of them with
//! their backward passes, each one `gemm` call with the bias and ReLU fused around it.

use crate::matmul::{View, gemm};

/// One named tensor of the network.
#[derive(Debug, Clone, PartialEq, Eq)]
pub struct ParamSpec {
    /// E.g. `embedding.0.weight`.
    pub name: String,
    /// `[out, in]` for a weight, `[out]` for a bias.
    pub shape: Vec<usize>,
    /// Offset in the flat vector.
    pub offset: usize,
}

impl ParamSpec {
    /// Number of values.
    pub fn len(&self) -> usize {
        self.shape.iter().product()
    }

    /// Whether it holds no value.
    pub fn is_empty(&self) -> bool {
        self.len() == 0
    }
}

/// A linear layer's place in the flat vector.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Linear {
    /// Offset of the `[out, in]` row-major weight.
    pub(crate) w: usize,
    /// Offset of the bias.
    pub(crate) b: usize,
    pub(crate) input: usize,
    pub(crate) output: usize,
}

/// Lays `named` tensors (name, shape) out one after another in name order.
pub(crate) fn lay_out(mut named: Vec<(String, Vec<usize>)>) -> (Vec<ParamSpec>, usize) {
    named.sort();
    let mut offset = 0;
    let specs = named
        .into_iter()
        .map(|(name, shape)| {
            let spec = ParamSpec {
                name,
                shape,
                offset,
            };
            offset += spec.len();
            spec
        })
        .collect();
    (specs, offset)
}

/// The tensor `name` of a layout.
///
/// # Panics
/// If the layout has no such tensor: every name asked for is one of the layout's own.
pub(crate) fn spec<'a>(specs: &'a [ParamSpec], name: &str) -> &'a ParamSpec {
    specs
        .iter()
        .find(|s| s.name == name)
        .unwrap_or_else(|| panic!("{name} is not in the layout"))
}

/// The linear layer `name` (its `name.weight` and `name.bias`) of a layout.
///
/// # Panics
/// If the layout has no such layer (see [`spec`]).
pub(crate) fn linear_of(specs: &[ParamSpec], name: &str) -> Linear {
    let (w, b) = (
        spec(specs, &format!("{name}.weight")),
        spec(specs, &format!("{name}.bias")),
    );
    Linear {
        w: w.offset,
        b: b.offset,
        input: w.shape[1],
        output: w.shape[0],
    }
}

/// `y = x·Wᵀ + b` for `rows` rows, then ReLU if asked.
pub(crate) fn dense(
    x: &[f32],
    rows: usize,
    l: Linear,
    params: &[f32],
    relu: bool,
    y: &mut Vec<f32>,
) {
    y.clear();
    y.reserve(rows * l.output);
    let bias = &params[l.b..l.b + l.output];
    for _ in 0..rows {
        y.extend_from_slice(bias);
    }
    let w = View::rows(&params[l.w..l.w + l.output * l.input], l.output, l.input);
    gemm(y, true, View::rows(x, rows, l.input), w.t());
    if relu {
        y.iter_mut().for_each(|v| *v = v.max(0.0));
    }
}

/// Back through [`dense`]: turns `dy` into the pre-activation gradient, adds the weight and
/// bias gradients into `grads`, and writes `dx = dy·W` when asked.
#[allow(clippy::too_many_arguments)]
pub(crate) fn dense_back(
    x: &[f32],
    y: &[f32],
    rows: usize,
    l: Linear,
    params: &[f32],
    relu: bool,
    dy: &mut [f32],
    grads: &mut [f32],
    dx: Option<&mut Vec<f32>>,
) {
    if relu {
        dy.iter_mut().zip(y).for_each(|(d, v)| {
            // A select, not a conditional store, so that the loop vectorises.
            *d = if *v <= 0.0 { 0.0 } else { *d };
        });
    }
    let dyv = View::rows(dy, rows, l.output);
    gemm(
        &mut grads[l.w..l.w + l.output * l.input],
        true,
        dyv.t(),
        View::rows(x, rows, l.input),
    );
    let db = &mut grads[l.b..l.b + l.output];
    for r in 0..rows {
        for (g, d) in db.iter_mut().zip(&dy[r * l.output..(r + 1) * l.output]) {
            *g += d;
        }
    }
    if let Some(dx) = dx {
        dx.clear();
        dx.resize(rows * l.input, 0.0);
        let w = View::rows(&params[l.w..l.w + l.output * l.input], l.output, l.input);
        gemm(dx, false, dyv, w);
    }
}

/// Runs a chain of layers (ReLU after each one but, when `last_linear`, the last),
/// keeping every layer's output in `outs`.
pub(crate) fn chain(
    x: &[f32],
    rows: usize,
    layers: &[Linear],
    params: &[f32],
    last_linear: bool,
    outs: &mut Vec<Vec<f32>>,
) {
    outs.resize_with(layers.len(), Vec::new);
    for (k, l) in layers.iter().enumerate() {
        let relu = !(last_linear && k + 1 == layers.len());
        let (done, rest) = outs.split_at_mut(k);
        let input: &[f32] = if k == 0 { x } else { &done[k - 1] };
        dense(input, rows, *l, params, relu, &mut rest[0]);
    }
}

/// Back through [`chain`] from the gradient of its output; returns the gradient of its
/// input when `want_dx`.
#[allow(clippy::too_many_arguments)]
pub(crate) fn chain_back(
    x: &[f32],
    rows: usize,
    layers: &[Linear],
    params: &[f32],
    last_linear: bool,
    outs: &[Vec<f32>],
    mut d: Vec<f32>,
    grads: &mut [f32],
    want_dx: bool,
) -> Vec<f32> {
    for k in (0..layers.len()).rev() {
        let relu = !(last_linear && k + 1 == layers.len());
        let input: &[f32] = if k == 0 { x } else { &outs[k - 1] };
        let mut dx = Vec::new();
        let need = k > 0 || want_dx;
        dense_back(
            input,
            &outs[k],
            rows,
            layers[k],
            params,
            relu,
            &mut d,
            grads,
            need.then_some(&mut dx),
        );
        d = dx;
    }
    d
}
