//! The fused network as a candle op: `input.apply_op2(params, AttentionOp)` gives the output
//! rows with a backward pass into the flat parameter vector, so a loss built from candle ops
//! on the logits and values trains the network through candle's autograd.

use std::sync::{Arc, Mutex};

use candle_core::{CpuStorage, CustomOp2, Layout as TensorLayout, Shape, Tensor};

use crate::NetConfig;
use crate::attention::Layout;
use crate::attention::fused::{self, Activations};
use crate::storage::contiguous;

/// The op; it keeps its forward pass's activations for its backward pass.
pub(crate) struct AttentionOp {
    pub(crate) cfg: Arc<NetConfig>,
    pub(crate) layout: Arc<Layout>,
    cache: Mutex<Option<Vec<Activations>>>,
}

impl AttentionOp {
    pub(crate) fn new(cfg: Arc<NetConfig>, layout: Arc<Layout>) -> Self {
        Self {
            cfg,
            layout,
            cache: Mutex::new(None),
        }
    }
}

impl CustomOp2 for AttentionOp {
    fn name(&self) -> &'static str {
        "groupnav-attention-actor-critic"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &TensorLayout,
        s2: &CpuStorage,
        l2: &TensorLayout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let input = contiguous(s1, l1, "groupnav network: input")?;
        let params = contiguous(s2, l2, "groupnav network: parameters")?;
        let dims = l1.dims();
        let (n, w) = (self.cfg.rows(), self.cfg.input_width());
        if dims.len() != 3 || dims[1] != n || dims[2] != w {
            return Err(candle_core::Error::Msg(format!(
                "groupnav network: input shape {dims:?}, expected (batch, {n}, {w})"
            )));
        }
        if params.len() != self.layout.size {
            return Err(candle_core::Error::Msg(format!(
                "groupnav network: {} parameters, expected {}",
                params.len(),
                self.layout.size
            )));
        }
        let b = dims[0];
        let parts = fused::forward_split(&self.cfg, &self.layout, params, input, b);
        let out = fused::joined_output(&parts);
        *self.cache.lock().expect("cache lock") = Some(parts);
        Ok((
            CpuStorage::F32(out),
            Shape::from((b, self.cfg.output_width())),
        ))
    }

    fn bwd(
        &self,
        input: &Tensor,
        params: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let p: Vec<f32> = params.to_vec1()?;
        let grad: Vec<f32> = grad_res.flatten_all()?.to_vec1()?;
        let cached = self.cache.lock().expect("cache lock").take();
        let fw = match cached {
            Some(fw) => fw,
            None => {
                let x: Vec<f32> = input.flatten_all()?.to_vec1()?;
                fused::forward_split(&self.cfg, &self.layout, &p, &x, input.dims()[0])
            }
        };
        let g = fused::backward_split(&self.cfg, &self.layout, &p, &fw, &grad);
        Ok((None, Some(Tensor::from_vec(g, p.len(), params.device())?)))
    }
}
