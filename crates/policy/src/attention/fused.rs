//! The fused forward and backward pass of the attention actor-critic on plain `f32` slices.
//!
//! Why a hand-written pass: candle's generic CPU path spends most of a PPO update in
//! per-op allocation, gradient accumulation and reductions for this small network
//! (measured in `docs/policy.md`). Here every layer is one `gemm` call
//! with the bias and ReLU fused around it, only the real (unmasked) pedestrian rows are
//! computed, and the mean embedding's share of the attention MLP's first layer is computed
//! once per sample instead of once per row. `reference.rs` builds the same network from
//! candle-nn layers; the tests hold the two (values and gradients) together.
//!
//! Input: `b` samples of `n` rows of `f + 1` values (the `f` features, then the mask):
//! `max_humans` pedestrian rows, then `max_walls` wall rows (none in the paper's network).
//! Output: per sample `n_actions` logits, the value, then the attention weight of each of
//! the `n` rows (0 for masked rows). A wall row's embedding comes from the walls' own MLP;
//! from there on every real row of a sample is one member of the same attention pool.

use crate::NetConfig;
use crate::attention::Layout;
use crate::attention::profile::Laps;
use crate::layers::{chain, chain_back, dense, dense_back};
use crate::matmul::{View, gemm};

/// Everything the backward pass needs from the forward pass.
#[derive(Debug, Clone, Default)]
pub(crate) struct Activations {
    b: usize,
    n: usize,
    /// Sample of each compacted real row.
    row_sample: Vec<usize>,
    /// Slot (row index within its sample) of each compacted row.
    row_slot: Vec<usize>,
    /// Per sample, its range of compacted rows.
    seg: Vec<(usize, usize)>,
    x: Vec<f32>,
    selfs: Vec<f32>,
    embedding: Vec<Vec<f32>>,
    /// Wall rows only: the compacted rows that are pedestrians and walls (indices into the
    /// rows above), the wall rows' features and their embedding chain, and every row's
    /// embedding in row order.
    ped_rows: Vec<usize>,
    wall_rows: Vec<usize>,
    xw: Vec<f32>,
    wall_embedding: Vec<Vec<f32>>,
    joined: Vec<f32>,
    mean: Vec<f32>,
    mean_proj: Vec<f32>,
    attention: Vec<Vec<f32>>,
    alpha: Vec<f32>,
    interaction: Vec<Vec<f32>>,
    joint_in: Vec<f32>,
    joint: Vec<Vec<f32>>,
    /// The output rows (logits, value, attention per slot).
    pub(crate) out: Vec<f32>,
}

impl Activations {
    /// Every real row's embedding, in row order (pedestrians', then walls', per sample).
    fn e(&self) -> &[f32] {
        if self.wall_rows.is_empty() {
            self.embedding.last().expect("mlp1 has a layer")
        } else {
            &self.joined
        }
    }
}

/// The forward pass; `input` holds `b × n × (f + 1)` values.
pub(crate) fn forward(
    cfg: &NetConfig,
    layout: &Layout,
    params: &[f32],
    input: &[f32],
    b: usize,
) -> Activations {
    let (nh, n, f, s) = (
        cfg.max_humans,
        cfg.rows(),
        cfg.row_features,
        cfg.self_features,
    );
    let width = f + 1;
    assert_eq!(input.len(), b * n * width, "input length");
    assert_eq!(params.len(), layout.size, "parameter count");
    let mut fw = Activations {
        b,
        n,
        ..Activations::default()
    };
    let mut laps = Laps::start();
    // Compact the real rows; the robot's own state comes from each sample's first row.
    for sample in 0..b {
        let start = fw.row_sample.len();
        let base = sample * n * width;
        fw.selfs.extend_from_slice(&input[base..base + s]);
        for slot in 0..n {
            let row = &input[base + slot * width..base + (slot + 1) * width];
            if row[f] > 0.5 {
                if slot < nh {
                    fw.ped_rows.push(fw.row_sample.len());
                    fw.x.extend_from_slice(&row[..f]);
                } else {
                    fw.wall_rows.push(fw.row_sample.len());
                    fw.xw.extend_from_slice(&row[..f]);
                }
                fw.row_sample.push(sample);
                fw.row_slot.push(slot);
            }
        }
        fw.seg.push((start, fw.row_sample.len()));
    }
    let rows = fw.row_sample.len();
    let d = cfg.embed();
    laps.lap(0);
    chain(
        &fw.x,
        fw.ped_rows.len(),
        &layout.embedding,
        params,
        false,
        &mut fw.embedding,
    );
    if !fw.wall_rows.is_empty() {
        chain(
            &fw.xw,
            fw.wall_rows.len(),
            &layout.walls,
            params,
            false,
            &mut fw.wall_embedding,
        );
        fw.joined = vec![0.0; rows * d];
        let parts = [
            (&fw.ped_rows, fw.embedding.last().expect("mlp1 has a layer")),
            (
                &fw.wall_rows,
                fw.wall_embedding.last().expect("walls have a layer"),
            ),
        ];
        for (at, e) in parts {
            for (k, &r) in at.iter().enumerate() {
                fw.joined[r * d..(r + 1) * d].copy_from_slice(&e[k * d..(k + 1) * d]);
            }
        }
    }
    laps.lap(1);
    // As `Activations::e`, field by field (the fields below are written while it is read).
    let e: &[f32] = if fw.wall_rows.is_empty() {
        fw.embedding.last().expect("mlp1 has a layer")
    } else {
        &fw.joined
    };
    // Mean embedding per sample (zero for a sample without pedestrians).
    fw.mean = vec![0.0; b * d];
    for (sample, &(lo, hi)) in fw.seg.iter().enumerate() {
        if hi > lo {
            let m = &mut fw.mean[sample * d..(sample + 1) * d];
            for r in lo..hi {
                m.iter_mut()
                    .zip(&e[r * d..(r + 1) * d])
                    .for_each(|(a, x)| *a += x);
            }
            let k = 1.0 / (hi - lo) as f32;
            m.iter_mut().for_each(|a| *a *= k);
        }
    }
    // Attention MLP: the first layer on [e, mean] split into its two halves.
    let a0 = layout.attention[0];
    let h = a0.output;
    let w0 = View::rows(&params[a0.w..a0.w + h * 2 * d], h, 2 * d);
    fw.mean_proj = vec![0.0; b * h];
    gemm(
        &mut fw.mean_proj,
        false,
        View::rows(&fw.mean, b, d),
        w0.cols(d, d).t(),
    );
    let mut first = Vec::with_capacity(rows * h);
    let bias = &params[a0.b..a0.b + h];
    for &sample in &fw.row_sample {
        let mp = &fw.mean_proj[sample * h..(sample + 1) * h];
        first.extend(bias.iter().zip(mp).map(|(x, y)| x + y));
    }
    gemm(&mut first, true, View::rows(e, rows, d), w0.cols(0, d).t());
    let last_attention = layout.attention.len() - 1;
    if last_attention > 0 {
        first.iter_mut().for_each(|v| *v = v.max(0.0));
    }
    fw.attention = vec![first];
    for k in 1..layout.attention.len() {
        let mut out = Vec::new();
        dense(
            &fw.attention[k - 1],
            rows,
            layout.attention[k],
            params,
            k < last_attention,
            &mut out,
        );
        fw.attention.push(out);
    }
    let scores = fw.attention.last().expect("attention has a layer");
    // Softmax over each sample's real rows.
    fw.alpha = vec![0.0; rows];
    for &(lo, hi) in &fw.seg {
        if hi > lo {
            let max = scores[lo..hi]
                .iter()
                .copied()
                .fold(f32::NEG_INFINITY, f32::max);
            let mut sum = 0.0;
            for (a, s) in fw.alpha[lo..hi].iter_mut().zip(&scores[lo..hi]) {
                *a = (s - max).exp();
                sum += *a;
            }
            fw.alpha[lo..hi].iter_mut().for_each(|a| *a /= sum);
        }
    }
    laps.lap(2);
    // Interaction vectors and the crowd feature.
    chain(
        e,
        rows,
        &layout.interaction,
        params,
        true,
        &mut fw.interaction,
    );
    let g = fw.interaction.last().expect("mlp2 has a layer");
    let c = cfg.interaction();
    let jw = s + c;
    fw.joint_in = vec![0.0; b * jw];
    for (sample, &(lo, hi)) in fw.seg.iter().enumerate() {
        let row = &mut fw.joint_in[sample * jw..(sample + 1) * jw];
        row[..s].copy_from_slice(&fw.selfs[sample * s..(sample + 1) * s]);
        for r in lo..hi {
            let a = fw.alpha[r];
            row[s..]
                .iter_mut()
                .zip(&g[r * c..(r + 1) * c])
                .for_each(|(o, x)| *o += a * x);
        }
    }
    laps.lap(3);
    chain(&fw.joint_in, b, &layout.joint, params, false, &mut fw.joint);
    let z = fw.joint.last().expect("mlp4 has a layer");
    let (mut logits, mut value) = (Vec::new(), Vec::new());
    dense(z, b, layout.policy, params, false, &mut logits);
    dense(z, b, layout.value, params, false, &mut value);
    let (a, ow) = (cfg.n_actions, cfg.output_width());
    fw.out = vec![0.0; b * ow];
    for sample in 0..b {
        let o = &mut fw.out[sample * ow..(sample + 1) * ow];
        o[..a].copy_from_slice(&logits[sample * a..(sample + 1) * a]);
        o[a] = value[sample];
    }
    for r in 0..rows {
        fw.out[fw.row_sample[r] * ow + a + 1 + fw.row_slot[r]] = fw.alpha[r];
    }
    laps.lap(4);
    fw
}

/// The gradient of a loss with respect to every parameter, given its gradient with respect
/// to the output (the attention columns are not differentiated).
pub(crate) fn backward(
    cfg: &NetConfig,
    layout: &Layout,
    params: &[f32],
    fw: &Activations,
    grad_out: &[f32],
) -> Vec<f32> {
    let (b, a, ow) = (fw.b, cfg.n_actions, cfg.output_width());
    assert_eq!(fw.n, cfg.rows());
    assert_eq!(grad_out.len(), b * ow, "output gradient length");
    let mut laps = Laps::start();
    let mut grads = vec![0f32; layout.size];
    let z = fw.joint.last().expect("mlp4 has a layer");
    let j = cfg.joint();
    let mut dlogits = Vec::with_capacity(b * a);
    let mut dvalue = Vec::with_capacity(b);
    for sample in 0..b {
        let g = &grad_out[sample * ow..(sample + 1) * ow];
        dlogits.extend_from_slice(&g[..a]);
        dvalue.push(g[a]);
    }
    // Heads: logits = W_p·z + b_p and value = W_v·z + b_v, so dz = d_logits·W_p + d_value·W_v.
    let mut dz = Vec::new();
    dense_back(
        z,
        &[],
        b,
        layout.policy,
        params,
        false,
        &mut dlogits,
        &mut grads,
        Some(&mut dz),
    );
    let mut dz_value = Vec::new();
    dense_back(
        z,
        &[],
        b,
        layout.value,
        params,
        false,
        &mut dvalue,
        &mut grads,
        Some(&mut dz_value),
    );
    dz.iter_mut().zip(&dz_value).for_each(|(x, y)| *x += y);
    debug_assert_eq!(dz.len(), b * j);
    // MLP4 (joint): a chain of ReLU layers on [robot state, crowd].
    let djoint = chain_back(
        &fw.joint_in,
        b,
        &layout.joint,
        params,
        false,
        &fw.joint,
        dz,
        &mut grads,
        true,
    );
    laps.lap(5);
    // Crowd feature → attention weights and interaction vectors: crowd = Σ_r α_r·g_r with
    // α = softmax(score) over the sample's rows, so d_g_r = α_r·d_crowd and, with
    // dα_r = g_r·d_crowd, the softmax backward d_score_r = α_r·(dα_r − Σ_q α_q·dα_q).
    let (s, c, d) = (cfg.self_features, cfg.interaction(), cfg.embed());
    let jw = s + c;
    let rows = fw.row_sample.len();
    let g = fw.interaction.last().expect("mlp2 has a layer");
    let mut dg = vec![0f32; rows * c];
    let mut dscore = vec![0f32; rows];
    for (sample, &(lo, hi)) in fw.seg.iter().enumerate() {
        let dc = &djoint[sample * jw + s..(sample + 1) * jw];
        let mut weighted = 0.0;
        for r in lo..hi {
            let gr = &g[r * c..(r + 1) * c];
            let dalpha: f32 = gr.iter().zip(dc).map(|(x, y)| x * y).sum();
            dscore[r] = dalpha;
            weighted += fw.alpha[r] * dalpha;
            dg[r * c..(r + 1) * c]
                .iter_mut()
                .zip(dc)
                .for_each(|(o, y)| *o = fw.alpha[r] * y);
        }
        for (ds, a) in dscore[lo..hi].iter_mut().zip(&fw.alpha[lo..hi]) {
            *ds = a * (*ds - weighted);
        }
    }
    laps.lap(6);
    // MLP2 (interaction) on e: its chain backward gives the first part of d_e.
    let e = fw.e();
    let mut de = chain_back(
        e,
        rows,
        &layout.interaction,
        params,
        true,
        &fw.interaction,
        dg,
        &mut grads,
        true,
    );
    laps.lap(7);
    // MLP3 (attention), down to its split first layer: pre_r = W_e·e_r + W_m·mean_s + b,
    // so dW_e = Σ_r d_r·e_rᵀ, d_e_r += d_r·W_e, and the mean's half gets the per-sample sums
    // (d_mean_s = (Σ_r∈s d_r)·W_m, spread back as d_e_r += d_mean_s/count_s).
    let n_att = layout.attention.len();
    let mut d_att = dscore;
    for k in (1..n_att).rev() {
        let mut dx = Vec::new();
        dense_back(
            &fw.attention[k - 1],
            &fw.attention[k],
            rows,
            layout.attention[k],
            params,
            k + 1 < n_att,
            &mut d_att,
            &mut grads,
            Some(&mut dx),
        );
        d_att = dx;
    }
    let a0 = layout.attention[0];
    let h = a0.output;
    if n_att > 1 {
        d_att.iter_mut().zip(&fw.attention[0]).for_each(|(dd, v)| {
            // A select, not a conditional store, so that the loop vectorises.
            *dd = if *v <= 0.0 { 0.0 } else { *dd };
        });
    }
    let mut dmean_proj = vec![0f32; b * h];
    for (r, &sample) in fw.row_sample.iter().enumerate() {
        dmean_proj[sample * h..(sample + 1) * h]
            .iter_mut()
            .zip(&d_att[r * h..(r + 1) * h])
            .for_each(|(o, x)| *o += x);
    }
    let mut dw_e = vec![0f32; h * d];
    gemm(
        &mut dw_e,
        false,
        View::rows(&d_att, rows, h).t(),
        View::rows(e, rows, d),
    );
    let mut dw_m = vec![0f32; h * d];
    gemm(
        &mut dw_m,
        false,
        View::rows(&dmean_proj, b, h).t(),
        View::rows(&fw.mean, b, d),
    );
    for o in 0..h {
        let row = &mut grads[a0.w + o * 2 * d..a0.w + (o + 1) * 2 * d];
        row[..d]
            .iter_mut()
            .zip(&dw_e[o * d..(o + 1) * d])
            .for_each(|(g, x)| *g += x);
        row[d..]
            .iter_mut()
            .zip(&dw_m[o * d..(o + 1) * d])
            .for_each(|(g, x)| *g += x);
    }
    let db0 = &mut grads[a0.b..a0.b + h];
    for r in 0..rows {
        db0.iter_mut()
            .zip(&d_att[r * h..(r + 1) * h])
            .for_each(|(g, x)| *g += x);
    }
    let w0 = View::rows(&params[a0.w..a0.w + h * 2 * d], h, 2 * d);
    gemm(&mut de, true, View::rows(&d_att, rows, h), w0.cols(0, d));
    let mut dmean = vec![0f32; b * d];
    gemm(
        &mut dmean,
        false,
        View::rows(&dmean_proj, b, h),
        w0.cols(d, d),
    );
    for (sample, &(lo, hi)) in fw.seg.iter().enumerate() {
        if hi > lo {
            let k = 1.0 / (hi - lo) as f32;
            let dm = &dmean[sample * d..(sample + 1) * d];
            for r in lo..hi {
                de[r * d..(r + 1) * d]
                    .iter_mut()
                    .zip(dm)
                    .for_each(|(o, x)| *o += k * x);
            }
        }
    }
    laps.lap(8);
    // MLP1 (embedding) on the rows' features (and the walls' own on theirs): nothing flows
    // further back.
    let de = if fw.wall_rows.is_empty() {
        de
    } else {
        let gather = |at: &[usize]| -> Vec<f32> {
            at.iter()
                .flat_map(|&r| de[r * d..(r + 1) * d].iter().copied())
                .collect()
        };
        let de_walls = gather(&fw.wall_rows);
        chain_back(
            &fw.xw,
            fw.wall_rows.len(),
            &layout.walls,
            params,
            false,
            &fw.wall_embedding,
            de_walls,
            &mut grads,
            false,
        );
        gather(&fw.ped_rows)
    };
    chain_back(
        &fw.x,
        fw.ped_rows.len(),
        &layout.embedding,
        params,
        false,
        &fw.embedding,
        de,
        &mut grads,
        false,
    );
    laps.lap(9);
    grads
}

/// Batches at least this large are split in two halves computed on two threads.
const SPLIT_BATCH: usize = 32;

/// The forward pass of a batch as fixed parts: two halves from [`SPLIT_BATCH`] samples on
/// (run in parallel when rayon has a second thread), else one. The split depends only on
/// the batch size, so results are the same on any number of threads.
pub(crate) fn forward_split(
    cfg: &NetConfig,
    layout: &Layout,
    params: &[f32],
    input: &[f32],
    b: usize,
) -> Vec<Activations> {
    if b < SPLIT_BATCH {
        return vec![forward(cfg, layout, params, input, b)];
    }
    let half = b / 2;
    let at = half * cfg.rows() * cfg.input_width();
    let (lo, hi) = input.split_at(at);
    let (a, c) = rayon::join(
        || forward(cfg, layout, params, lo, half),
        || forward(cfg, layout, params, hi, b - half),
    );
    vec![a, c]
}

/// The output rows of [`forward_split`]'s parts, in order.
pub(crate) fn joined_output(parts: &[Activations]) -> Vec<f32> {
    parts.iter().flat_map(|p| p.out.iter().copied()).collect()
}

/// The backward pass of [`forward_split`]'s parts: each part's gradient (in parallel), then
/// their sum in part order.
pub(crate) fn backward_split(
    cfg: &NetConfig,
    layout: &Layout,
    params: &[f32],
    parts: &[Activations],
    grad_out: &[f32],
) -> Vec<f32> {
    let ow = cfg.output_width();
    match parts {
        [one] => backward(cfg, layout, params, one, grad_out),
        [a, c] => {
            let (ga, gc) = grad_out.split_at(a.b * ow);
            let (mut x, y) = rayon::join(
                || backward(cfg, layout, params, a, ga),
                || backward(cfg, layout, params, c, gc),
            );
            x.iter_mut().zip(&y).for_each(|(p, q)| *p += q);
            x
        }
        _ => unreachable!("forward_split makes one or two parts"),
    }
}
