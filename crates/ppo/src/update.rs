//! The PPO update: `epochs` passes over the rollout in shuffled minibatches, each a clipped
//! surrogate policy loss, a (clipped) value loss and an entropy bonus, back-propagated
//! through the network's candle op, clipped to `max_grad_norm` and applied with Adam.

use std::time::Instant;

use candle_core::{Device, Tensor};
use rand::seq::SliceRandom;

use crate::rollout::Rollout;
use crate::trainer::Trainer;
use crate::{Error, Result};

/// Where the update's time went, in seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq, serde::Serialize)]
pub struct UpdateParts {
    /// Gathering and normalising the minibatches.
    pub gather_s: f64,
    /// The network's forward pass (the fused op).
    pub forward_s: f64,
    /// The losses on candle ops, from the network's output to the scalar loss.
    pub loss_s: f64,
    /// The backward pass (candle's autograd through the losses and the fused op).
    pub backward_s: f64,
    /// Gradient norm and clipping, Adam, writing the parameters back.
    pub optimizer_s: f64,
}

impl std::ops::AddAssign for UpdateParts {
    fn add_assign(&mut self, o: Self) {
        self.gather_s += o.gather_s;
        self.forward_s += o.forward_s;
        self.loss_s += o.loss_s;
        self.backward_s += o.backward_s;
        self.optimizer_s += o.optimizer_s;
    }
}

/// Declares the update's statistics once: the struct, its sum and mean over minibatches,
/// and its log form (each value, or an empty cell where it is not finite). A number added
/// here reaches `IterationLog`, every run's `log.csv` (its column, named after the field)
/// and the curve's readers with no other edit.
macro_rules! update_stats {
    ($($(#[doc = $doc:literal])* $field:ident,)*) => {
        /// What the minibatch updates of one iteration measured, averaged over them.
        #[derive(Debug, Clone, Copy, Default, PartialEq)]
        pub struct UpdateStats {
            $($(#[doc = $doc])* pub $field: f64,)*
        }

        impl UpdateStats {
            /// The column names of the log form, in order.
            pub const COLUMNS: &'static [&'static str] = &[$(stringify!($field),)*];

            fn add(&mut self, o: &Self) {
                $(self.$field += o.$field;)*
            }

            fn divided(self, k: f64) -> Self {
                Self { $($field: self.$field / k,)* }
            }
        }

        impl serde::Serialize for UpdateStats {
            fn serialize<S: serde::Serializer>(&self, s: S) -> Result<S::Ok, S::Error> {
                use serde::ser::SerializeStruct;
                let mut st = s.serialize_struct("UpdateStats", Self::COLUMNS.len())?;
                $(st.serialize_field(stringify!($field), &self.$field.is_finite().then_some(self.$field))?;)*
                st.end()
            }
        }
    };
}

update_stats! {
    /// Clipped-surrogate policy loss.
    policy_loss,
    /// Value loss (½ mean squared error).
    value_loss,
    /// Entropy of the policy.
    entropy,
    /// Approximate KL divergence between the rollout policy and the updated one.
    approx_kl,
    /// Share of samples whose ratio was clipped.
    clip_fraction,
    /// Global gradient norm before clipping.
    grad_norm,
}

/// One minibatch, gathered from the rollout.
struct Minibatch {
    len: usize,
    obs: Vec<f32>,
    actions: Vec<u32>,
    logps: Vec<f32>,
    values: Vec<f32>,
    advantages: Vec<f32>,
    returns: Vec<f32>,
}

impl Minibatch {
    fn gather(r: &Rollout, advantages: &[f32], returns: &[f32], idx: &[usize]) -> Self {
        let w = r.width;
        let mut obs = Vec::with_capacity(idx.len() * w);
        for &i in idx {
            obs.extend_from_slice(&r.obs[i * w..(i + 1) * w]);
        }
        let pick = |v: &[f32]| idx.iter().map(|&i| v[i]).collect::<Vec<f32>>();
        Self {
            len: idx.len(),
            obs,
            actions: idx.iter().map(|&i| r.actions[i]).collect(),
            logps: pick(&r.logps),
            values: pick(&r.values),
            advantages: pick(advantages),
            returns: pick(returns),
        }
    }

    /// Normalises the advantages to zero mean and unit (sample) standard deviation.
    fn normalise_advantages(&mut self) {
        let m = self.len;
        if m < 2 {
            return;
        }
        let adv = &mut self.advantages;
        let mean = adv.iter().map(|x| *x as f64).sum::<f64>() / m as f64;
        let var = adv.iter().map(|x| (*x as f64 - mean).powi(2)).sum::<f64>() / (m - 1) as f64;
        let sd = var.sqrt() + 1e-8;
        adv.iter_mut()
            .for_each(|x| *x = ((*x as f64 - mean) / sd) as f32);
    }
}

impl Trainer {
    /// `epochs` passes of minibatch updates over `rollout` with learning rate `lr` and clip
    /// `clip`.
    pub(crate) fn update(
        &mut self,
        rollout: &Rollout,
        advantages: &[f32],
        returns: &[f32],
        lr: f64,
        clip: f64,
        parts: &mut UpdateParts,
    ) -> Result<UpdateStats> {
        let p = self.cfg.ppo.clone();
        let mut order: Vec<usize> = (0..rollout.len()).collect();
        let mut shuffle = crowdnav::seed::stream_rng(self.cfg.seed, "minibatches", self.iteration);
        let (mut sum, mut updates) = (UpdateStats::default(), 0usize);
        for _ in 0..p.epochs {
            order.shuffle(&mut shuffle);
            for idx in order.chunks(p.minibatch_size) {
                let start = Instant::now();
                let mut mb = Minibatch::gather(rollout, advantages, returns, idx);
                if p.norm_adv {
                    mb.normalise_advantages();
                }
                parts.gather_s += start.elapsed().as_secs_f64();
                sum.add(&self.minibatch(&mb, lr, clip, parts)?);
                updates += 1;
            }
        }
        Ok(sum.divided(updates.max(1) as f64))
    }

    /// One gradient step on one minibatch.
    fn minibatch(
        &mut self,
        mb: &Minibatch,
        lr: f64,
        clip: f64,
        parts: &mut UpdateParts,
    ) -> Result<UpdateStats> {
        let m = mb.len;
        let l = self.losses(mb, clip, parts)?;
        let norm = self.gradient_step(&l.loss, lr, parts)?;

        // Diagnostics.
        let log_ratio: Vec<f32> = l.log_ratio.to_vec1()?;
        let ratio: Vec<f32> = l.ratio.to_vec1()?;
        let approx_kl = log_ratio
            .iter()
            .zip(&ratio)
            .map(|(l, r)| ((r - 1.0) - l) as f64)
            .sum::<f64>()
            / m as f64;
        let clipped = ratio
            .iter()
            .filter(|r| ((**r as f64) - 1.0).abs() > clip)
            .count();
        Ok(UpdateStats {
            policy_loss: l.pg_loss.to_scalar::<f32>()? as f64,
            value_loss: l.v_loss.to_scalar::<f32>()? as f64,
            entropy: l.entropy.to_scalar::<f32>()? as f64,
            approx_kl,
            clip_fraction: clipped as f64 / m as f64,
            grad_norm: norm,
        })
    }

    /// The non-finite error of this iteration's update.
    fn non_finite(&self, what: &'static str) -> Error {
        Error::NonFinite {
            at: format!("iteration {}", self.iteration + 1),
            what,
        }
    }

    /// The forward pass and the losses of one minibatch (CleanRL's order of operations).
    fn losses(&self, mb: &Minibatch, clip: f64, parts: &mut UpdateParts) -> Result<Losses> {
        let p = &self.cfg.ppo;
        let net_cfg = &self.cfg.net;
        let (a, m) = (net_cfg.n_actions, mb.len);
        let dev = Device::Cpu;

        // Forward: logits, value, log-probabilities.
        let clock = Instant::now();
        let shape = (m, net_cfg.rows(), net_cfg.input_width());
        let x = Tensor::from_vec(mb.obs.clone(), shape, &dev)?;
        let out = self.net.forward(&x)?;
        parts.forward_s += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let logits = out.narrow(1, 0, a)?;
        let value = out.narrow(1, a, 1)?.squeeze(1)?;
        let max = logits.max_keepdim(1)?.detach();
        let shifted = logits.broadcast_sub(&max)?;
        let lse = shifted.exp()?.sum_keepdim(1)?.log()?;
        let logp_all = shifted.broadcast_sub(&lse)?;
        let act = Tensor::from_vec(mb.actions.clone(), (m, 1), &dev)?;
        let new_logp = logp_all.gather(&act, 1)?.squeeze(1)?;
        let entropy = (logp_all.exp()? * &logp_all)?.sum(1)?.neg()?.mean_all()?;

        // Policy loss: the clipped surrogate.
        let old_logp = Tensor::from_vec(mb.logps.clone(), m, &dev)?;
        let log_ratio = (&new_logp - &old_logp)?;
        let ratio = log_ratio.exp()?;
        let adv = Tensor::from_vec(mb.advantages.clone(), m, &dev)?;
        let pg1 = (ratio.neg()? * &adv)?;
        let pg2 = (ratio.clamp(1.0 - clip, 1.0 + clip)?.neg()? * &adv)?;
        let pg_loss = pg1.maximum(&pg2)?.mean_all()?;

        // Value loss, clipped around the rollout's values if asked.
        let ret = Tensor::from_vec(mb.returns.clone(), m, &dev)?;
        let v_loss = if p.clip_value_loss {
            let old_v = Tensor::from_vec(mb.values.clone(), m, &dev)?;
            let clipped = (&old_v + (&value - &old_v)?.clamp(-clip, clip)?)?;
            let a1 = (&value - &ret)?.sqr()?;
            let a2 = (clipped - &ret)?.sqr()?;
            (a1.maximum(&a2)?.mean_all()? * 0.5)?
        } else {
            ((&value - &ret)?.sqr()?.mean_all()? * 0.5)?
        };

        // Total loss.
        let loss = ((&pg_loss - (&entropy * p.ent_coef)?)? + (&v_loss * p.vf_coef)?)?;
        if !loss.to_scalar::<f32>()?.is_finite() {
            return Err(self.non_finite("loss"));
        }
        parts.loss_s += clock.elapsed().as_secs_f64();
        Ok(Losses {
            pg_loss,
            v_loss,
            entropy,
            loss,
            log_ratio,
            ratio,
        })
    }

    /// Backward from `loss`, gradient clipping and Adam on the parameters; the gradient's
    /// norm before clipping.
    fn gradient_step(&mut self, loss: &Tensor, lr: f64, parts: &mut UpdateParts) -> Result<f64> {
        let p = &self.cfg.ppo;
        let clock = Instant::now();
        let grads = loss.backward()?;
        let mut g: Vec<f32> = grads
            .get(self.net.params())
            .ok_or_else(|| self.non_finite("gradient (none reached the parameters)"))?
            .to_vec1()?;
        parts.backward_s += clock.elapsed().as_secs_f64();
        let clock = Instant::now();
        let norm = g
            .iter()
            .map(|x| (*x as f64) * (*x as f64))
            .sum::<f64>()
            .sqrt();
        if !norm.is_finite() {
            return Err(self.non_finite("gradient"));
        }
        if norm > p.max_grad_norm {
            let k = (p.max_grad_norm / (norm + 1e-6)) as f32;
            g.iter_mut().for_each(|x| *x *= k);
        }
        let mut flat = self.net.flat()?;
        self.adam.step(&mut flat, &g, lr);
        if flat.iter().any(|x| !x.is_finite()) {
            return Err(self.non_finite("parameter vector"));
        }
        self.net.set_flat(&flat)?;
        parts.optimizer_s += clock.elapsed().as_secs_f64();
        Ok(norm)
    }
}

/// The losses of one minibatch, and the probability ratios behind the diagnostics.
struct Losses {
    pg_loss: Tensor,
    v_loss: Tensor,
    entropy: Tensor,
    loss: Tensor,
    log_ratio: Tensor,
    ratio: Tensor,
}
