//! One regression step of a value network: MSE between its value head and targets on a
//! minibatch, gradients through the network's candle op, SGD with momentum.

use candle_core::{Device, Tensor};
use policy::AttentionNet;

use crate::sarl::sgd::Sgd;
use crate::{Error, Result};

/// Fits `net` (whose parameters are `flat`) one step towards `targets` on `inputs` (`m`
/// network inputs); returns the loss before the step. `at` names the step in errors.
pub(crate) fn value_step(
    net: &AttentionNet,
    flat: &mut [f32],
    sgd: &mut Sgd,
    inputs: &[f32],
    targets: &[f32],
    lr: f64,
    at: &dyn Fn() -> String,
) -> Result<f64> {
    let cfg = net.config();
    let m = targets.len();
    let dev = Device::Cpu;
    let x = Tensor::from_slice(inputs, (m, cfg.max_humans, cfg.input_width()), &dev)?;
    let out = net.forward(&x)?;
    let value = out.narrow(1, cfg.n_actions, 1)?.squeeze(1)?;
    let y = Tensor::from_slice(targets, m, &dev)?;
    let loss = (&value - &y)?.sqr()?.mean_all()?;
    let loss_value = loss.to_scalar::<f32>()? as f64;
    if !loss_value.is_finite() {
        return Err(Error::NonFinite {
            at: at(),
            what: "loss",
        });
    }
    let grads = loss.backward()?;
    let g: Vec<f32> = grads
        .get(net.params())
        .ok_or(Error::NonFinite {
            at: at(),
            what: "gradient (none reached the parameters)",
        })?
        .to_vec1()?;
    if g.iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFinite {
            at: at(),
            what: "gradient",
        });
    }
    sgd.step(flat, &g, lr);
    if flat.iter().any(|x| !x.is_finite()) {
        return Err(Error::NonFinite {
            at: at(),
            what: "parameter vector",
        });
    }
    net.set_flat(flat)?;
    Ok(loss_value)
}
