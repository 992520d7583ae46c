//! Social-NCE's event loss as one fused candle op: the event encoder on every positive and
//! (unmasked) negative sample, the similarities with the query and the InfoNCE loss, with a
//! hand-written backward pass into the query and the encoder's parameters. It equals
//! [`crate::sail::SailNet::key`] followed by [`crate::sail::info_nce`] (tested) at a
//! fraction of the cost: candle's generic ops spend most of their time on allocation and
//! dispatch for these 8-wide rows.
//!
//! Frames are processed in fixed chunks (independent of the thread count) and their
//! gradients summed in chunk order, so results do not depend on the number of threads.

use std::sync::Arc;

use candle_core::{CpuStorage, CustomOp2, Layout as TensorLayout, Shape, Tensor};
use rayon::prelude::*;

use crate::layers::Linear;
use crate::sail::SailConfig;
use crate::sail::fused::SailLayers;
use crate::storage::contiguous;
use crate::{Error, Result};

/// Frames per chunk of parallel work.
const CHUNK: usize = 16;

/// The samples of one batch (all relative to each frame's robot position).
#[derive(Debug, Clone, PartialEq)]
pub struct EventSamples {
    /// Frames.
    pub frames: usize,
    /// Horizon H (positives per frame).
    pub horizon: usize,
    /// Negatives per frame.
    pub negatives: usize,
    /// `frames × H × 2` positive positions.
    pub pos: Vec<f32>,
    /// `H` time values of the positives.
    pub pos_time: Vec<f32>,
    /// `frames × negatives × 2` negative positions.
    pub neg: Vec<f32>,
    /// `negatives` time values (the same for every frame).
    pub neg_time: Vec<f32>,
    /// `frames × negatives`: 1 for a real negative, 0 to leave it out.
    pub neg_mask: Vec<f32>,
}

/// The event encoder's layers in the flat parameter vector, named as their tensors are
/// (`event.temporal`, `event.spatial`, `event.encoder.0`, `event.encoder.1`), and its
/// widths.
#[derive(Debug, Clone, Copy)]
struct Offsets {
    temporal: Linear,
    spatial: Linear,
    encoder_0: Linear,
    encoder_1: Linear,
    e: usize,
    d: usize,
}

impl Offsets {
    fn new(cfg: &SailConfig) -> Self {
        let ly = SailLayers::new(cfg);
        Self {
            temporal: ly.event_temporal,
            spatial: ly.event_spatial,
            encoder_0: ly.event_encoder[0],
            encoder_1: ly.event_encoder[1],
            e: cfg.event_hidden,
            d: cfg.head_dim,
        }
    }
}

/// Widest event-encoder layer the op handles (its rows live on the stack).
pub(crate) const MAX_WIDTH: usize = 16;
type Row = [f32; MAX_WIDTH];

/// The activations of one key.
struct Key {
    te: Row,
    se: Row,
    z1: Row,
    norm: f32,
    k: Row,
}

fn encode(o: &Offsets, p: &[f32], x: [f32; 2], t: f32) -> Key {
    let (e, d) = (o.e, o.d);
    let (mut te, mut se, mut z1, mut z2) = (
        [0f32; MAX_WIDTH],
        [0f32; MAX_WIDTH],
        [0f32; MAX_WIDTH],
        [0f32; MAX_WIDTH],
    );
    for i in 0..e {
        te[i] = (p[o.temporal.w + i] * t + p[o.temporal.b + i]).max(0.0);
        se[i] = (p[o.spatial.w + 2 * i] * x[0]
            + p[o.spatial.w + 2 * i + 1] * x[1]
            + p[o.spatial.b + i])
            .max(0.0);
    }
    for i in 0..e {
        let w = &p[o.encoder_0.w + i * 2 * e..o.encoder_0.w + (i + 1) * 2 * e];
        let mut acc = p[o.encoder_0.b + i];
        for j in 0..e {
            acc += w[j] * te[j] + w[e + j] * se[j];
        }
        z1[i] = acc.max(0.0);
    }
    let mut sq = 0.0;
    for i in 0..d {
        let w = &p[o.encoder_1.w + i * e..o.encoder_1.w + (i + 1) * e];
        let mut acc = p[o.encoder_1.b + i];
        for j in 0..e {
            acc += w[j] * z1[j];
        }
        z2[i] = acc;
        sq += acc * acc;
    }
    let norm = sq.sqrt().max(1e-12);
    let mut k = [0f32; MAX_WIDTH];
    for i in 0..d {
        k[i] = z2[i] / norm;
    }
    Key {
        te,
        se,
        z1,
        norm,
        k,
    }
}

/// Backward of one key: `dk` into the parameter gradient `g` (event tensors only).
fn encode_back(o: &Offsets, p: &[f32], x: [f32; 2], t: f32, key: &Key, dk: &Row, g: &mut [f32]) {
    let (e, d) = (o.e, o.d);
    let kd: f32 = (0..d).map(|i| key.k[i] * dk[i]).sum();
    let clamped = key.norm <= 1e-12;
    let mut dz1 = [0f32; MAX_WIDTH];
    for i in 0..d {
        let dz2 = if clamped {
            dk[i] / key.norm
        } else {
            (dk[i] - key.k[i] * kd) / key.norm
        };
        g[o.encoder_1.b + i] += dz2;
        let row = o.encoder_1.w + i * e;
        for j in 0..e {
            g[row + j] += dz2 * key.z1[j];
            dz1[j] += p[row + j] * dz2;
        }
    }
    let (mut dte, mut dse) = ([0f32; MAX_WIDTH], [0f32; MAX_WIDTH]);
    for i in 0..e {
        if key.z1[i] <= 0.0 {
            continue;
        }
        let gi = dz1[i];
        g[o.encoder_0.b + i] += gi;
        let row = o.encoder_0.w + i * 2 * e;
        for j in 0..e {
            g[row + j] += gi * key.te[j];
            g[row + e + j] += gi * key.se[j];
            dte[j] += p[row + j] * gi;
            dse[j] += p[row + e + j] * gi;
        }
    }
    for i in 0..e {
        if key.te[i] > 0.0 {
            g[o.temporal.w + i] += dte[i] * t;
            g[o.temporal.b + i] += dte[i];
        }
        if key.se[i] > 0.0 {
            g[o.spatial.w + 2 * i] += dse[i] * x[0];
            g[o.spatial.w + 2 * i + 1] += dse[i] * x[1];
            g[o.spatial.b + i] += dse[i];
        }
    }
}

/// The loss of one frame, and with `back = Some(scale)` the gradient of `scale × loss` into
/// `dq` and `g`.
#[allow(clippy::too_many_arguments)]
fn frame(
    o: &Offsets,
    p: &[f32],
    s: &EventSamples,
    tau: f32,
    b: usize,
    q: &[f32],
    back: Option<f32>,
    dq: &mut [f32],
    g: &mut [f32],
) -> f64 {
    let (h, m) = (s.horizon, s.negatives);
    let pos_x = |k: usize| [s.pos[(b * h + k) * 2], s.pos[(b * h + k) * 2 + 1]];
    let neg_x = |j: usize| [s.neg[(b * m + j) * 2], s.neg[(b * m + j) * 2 + 1]];
    let real: Vec<usize> = (0..m).filter(|j| s.neg_mask[b * m + j] > 0.0).collect();
    let dot = |k: &Row| q.iter().zip(k).map(|(a, c)| a * c).sum::<f32>() / tau;
    let pos_keys: Vec<Key> = (0..h)
        .map(|k| encode(o, p, pos_x(k), s.pos_time[k]))
        .collect();
    let neg_keys: Vec<Key> = real
        .iter()
        .map(|&j| encode(o, p, neg_x(j), s.neg_time[j]))
        .collect();
    let sp: Vec<f32> = pos_keys.iter().map(|k| dot(&k.k)).collect();
    let sn: Vec<f32> = neg_keys.iter().map(|k| dot(&k.k)).collect();
    let mut loss = 0.0f64;
    let mut d_sn = vec![0f32; sn.len()];
    let mut d_sp = vec![0f32; h];
    for k in 0..h {
        let max = sn.iter().copied().fold(sp[k], f32::max);
        let sum: f32 = (sp[k] - max).exp() + sn.iter().map(|v| (v - max).exp()).sum::<f32>();
        let lse = sum.ln() + max;
        loss += (lse - sp[k]) as f64;
        if let Some(scale) = back {
            d_sp[k] = ((sp[k] - lse).exp() - 1.0) * scale;
            for (dj, v) in d_sn.iter_mut().zip(&sn) {
                *dj += (v - lse).exp() * scale;
            }
        }
    }
    if back.is_none() {
        return loss;
    }
    let keys = pos_keys
        .iter()
        .zip(&d_sp)
        .zip((0..h).map(|k| (pos_x(k), s.pos_time[k])))
        .chain(
            neg_keys
                .iter()
                .zip(&d_sn)
                .zip(real.iter().map(|&j| (neg_x(j), s.neg_time[j]))),
        );
    for ((key, dsim), (x, t)) in keys {
        let ds = dsim / tau;
        for (dqi, ki) in dq.iter_mut().zip(&key.k) {
            *dqi += ds * ki;
        }
        let mut dk = [0f32; MAX_WIDTH];
        for (dki, qi) in dk.iter_mut().zip(q) {
            *dki = ds * qi;
        }
        encode_back(o, p, x, t, key, &dk, g);
    }
    loss
}

/// The op: `query.apply_op2(params, EventNceOp)` is the mean InfoNCE loss over every frame
/// and horizon step.
struct EventNceOp {
    offsets: Offsets,
    samples: Arc<EventSamples>,
    tau: f32,
}

impl EventNceOp {
    /// Loss, and with `back` the gradients of `back × loss` (query rows, full parameters).
    fn run(&self, q: &[f32], p: &[f32], back: Option<f32>) -> (f64, Vec<f32>, Vec<f32>) {
        let s = &self.samples;
        let d = self.offsets.d;
        let chunks: Vec<(f64, Vec<f32>, Vec<f32>)> = (0..s.frames.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let (lo, hi) = (c * CHUNK, ((c + 1) * CHUNK).min(s.frames));
                let mut dq = vec![0f32; (hi - lo) * d];
                let mut g = if back.is_some() {
                    vec![0f32; p.len()]
                } else {
                    Vec::new()
                };
                let mut loss = 0.0;
                for b in lo..hi {
                    loss += frame(
                        &self.offsets,
                        p,
                        s,
                        self.tau,
                        b,
                        &q[b * d..(b + 1) * d],
                        back,
                        &mut dq[(b - lo) * d..(b - lo + 1) * d],
                        &mut g,
                    );
                }
                (loss, dq, g)
            })
            .collect();
        let mut loss = 0.0;
        let mut dq = Vec::with_capacity(s.frames * d);
        let mut g = if back.is_some() {
            vec![0f32; p.len()]
        } else {
            Vec::new()
        };
        for (l, q_part, g_part) in chunks {
            loss += l;
            dq.extend(q_part);
            for (a, b) in g.iter_mut().zip(g_part) {
                *a += b;
            }
        }
        (loss, dq, g)
    }
}

impl CustomOp2 for EventNceOp {
    fn name(&self) -> &'static str {
        "groupnav-social-nce-event-loss"
    }

    fn cpu_fwd(
        &self,
        s1: &CpuStorage,
        l1: &TensorLayout,
        s2: &CpuStorage,
        l2: &TensorLayout,
    ) -> candle_core::Result<(CpuStorage, Shape)> {
        let q = contiguous(s1, l1, "event NCE: query")?;
        let p = contiguous(s2, l2, "event NCE: parameters")?;
        let n = (self.samples.frames * self.samples.horizon).max(1) as f64;
        let (loss, _, _) = self.run(q, p, None);
        Ok((CpuStorage::F32(vec![(loss / n) as f32]), Shape::from(())))
    }

    fn bwd(
        &self,
        query: &Tensor,
        params: &Tensor,
        _res: &Tensor,
        grad_res: &Tensor,
    ) -> candle_core::Result<(Option<Tensor>, Option<Tensor>)> {
        let q: Vec<f32> = query.flatten_all()?.to_vec1()?;
        let p: Vec<f32> = params.to_vec1()?;
        let g_out = grad_res.flatten_all()?.to_vec1::<f32>()?[0];
        let n = (self.samples.frames * self.samples.horizon).max(1) as f32;
        let (_, dq, g) = self.run(&q, &p, Some(g_out / n));
        Ok((
            Some(Tensor::from_vec(dq, query.dims(), query.device())?),
            Some(Tensor::from_vec(g, p.len(), params.device())?),
        ))
    }
}

/// The Social-NCE event loss of normalised queries `query (frames, head_dim)` against the
/// samples, through the event encoder in `params` (the student's flat parameters), as one
/// differentiable scalar.
pub fn event_nce(
    cfg: &SailConfig,
    query: &Tensor,
    params: &Tensor,
    samples: EventSamples,
    tau: f64,
) -> Result<Tensor> {
    if cfg.event_hidden > MAX_WIDTH || cfg.head_dim > MAX_WIDTH {
        return Err(Error::InvalidConfig {
            field: "event_hidden",
            why: format!(
                "event_hidden {} and head_dim {} must be at most {MAX_WIDTH} for the fused loss",
                cfg.event_hidden, cfg.head_dim
            ),
        });
    }
    let s = &samples;
    let ok = query.dims() == [s.frames, cfg.head_dim]
        && s.pos.len() == s.frames * s.horizon * 2
        && s.pos_time.len() == s.horizon
        && s.neg.len() == s.frames * s.negatives * 2
        && s.neg_time.len() == s.negatives
        && s.neg_mask.len() == s.frames * s.negatives;
    if !ok {
        return Err(Error::Shape {
            what: "event NCE samples",
            expected: format!(
                "{} frames of {} positives and {} negatives",
                s.frames, s.horizon, s.negatives
            ),
            got: format!("query {:?}", query.dims()),
        });
    }
    let op = EventNceOp {
        offsets: Offsets::new(cfg),
        samples: Arc::new(samples),
        tau: tau as f32,
    };
    Ok(query.contiguous()?.apply_op2(params, op)?)
}
