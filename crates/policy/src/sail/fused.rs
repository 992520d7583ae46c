//! The SAIL student's forward pass and its whole training step (behaviour-cloning MSE plus
//! the weighted Social-NCE event loss, and the gradient of both) on plain `f32` slices.
//!
//! Why a hand-written step: on candle's generic ops an epoch of SocialNCE spent most of its
//! time in per-op allocation and dispatch for this small network (64-wide rows), and the
//! fused loss op encoded every key twice. Here every layer is one `gemm` call with bias and
//! ReLU around it ([`crate::layers`]'s `dense`), only the real (unmasked) pedestrian rows are
//! computed (a padded row has zero attention, so it adds nothing to any value or gradient),
//! the robot's half of `joint_embedding` is computed once per frame instead of once per row,
//! and all keys of a batch go through the event encoder as one matrix. The candle version
//! ([`crate::sail::SailNet::forward`], `query`, [`crate::sail::event_nce`]) stays as the
//! reference: the tests hold values and gradients together.
//!
//! Batches of [`SPLIT`] frames or more are split into two fixed halves computed on two
//! threads and summed in order, so results do not depend on the thread count.

use crate::layers::{Linear, chain, chain_back, dense, dense_back, linear_of};
use crate::matmul::{View, gemm};
use crate::sail::SailConfig;

/// Batches at least this large are split in two halves.
pub const SPLIT: usize = 32;

/// Every layer of the student and its heads in the flat vector, each field named as its
/// tensors are (a chain `robot_encoder` is `robot_encoder.0`, `robot_encoder.1`, …).
#[derive(Debug, Clone)]
pub(crate) struct SailLayers {
    robot_encoder: Vec<Linear>,
    /// `human_encoder.0`, `human_encoder.1`, then `human_head`.
    human_encoder: Vec<Linear>,
    joint_embedding: Linear,
    pairwise: Vec<Linear>,
    attention: Vec<Linear>,
    task_encoder: Vec<Linear>,
    joint_encoder: Linear,
    planner: Linear,
    head: Vec<Linear>,
    pub(crate) event_temporal: Linear,
    pub(crate) event_spatial: Linear,
    pub(crate) event_encoder: Vec<Linear>,
}

impl SailLayers {
    pub(crate) fn new(cfg: &SailConfig) -> Self {
        let (specs, _) = cfg.tensors();
        let l = |name: &str| linear_of(&specs, name);
        let chain = |names: &[&str]| names.iter().map(|n| l(n)).collect();
        Self {
            robot_encoder: chain(&["robot_encoder.0", "robot_encoder.1"]),
            human_encoder: chain(&["human_encoder.0", "human_encoder.1", "human_head"]),
            joint_embedding: l("joint_embedding"),
            pairwise: chain(&["pairwise.0", "pairwise.1"]),
            attention: chain(&["attention.0", "attention.1"]),
            task_encoder: chain(&["task_encoder.0", "task_encoder.1"]),
            joint_encoder: l("joint_encoder"),
            planner: l("planner"),
            head: chain(&["head.0", "head.1"]),
            event_temporal: l("event.temporal"),
            event_spatial: l("event.spatial"),
            event_encoder: chain(&["event.encoder.0", "event.encoder.1"]),
        }
    }
}

/// The output of a chain of layers (its last layer's activations).
fn out(chain: &[Vec<f32>]) -> &[f32] {
    chain.last().expect("every chain has a layer")
}

/// One batch of frames as plain rows (see [`crate::sail::sail_input`]).
#[derive(Debug, Clone, Copy)]
pub struct Frames<'a> {
    /// Frames.
    pub frames: usize,
    /// `frames × 6`.
    pub robot: &'a [f32],
    /// `frames × max_humans × 4·max_humans`.
    pub humans: &'a [f32],
    /// `frames × max_humans` (real rows first).
    pub mask: &'a [f32],
}

/// The contrastive part of a batch: which frames take part, and their samples.
#[derive(Debug, Clone, Copy)]
pub struct Events<'a> {
    /// Frames (indices into the batch, increasing) with samples.
    pub rows: &'a [u32],
    /// The samples of those frames, in the same order.
    pub samples: &'a crate::sail::EventSamples,
    /// Temperature τ.
    pub tau: f32,
    /// Weight of the loss in the total.
    pub weight: f32,
}

/// The losses of a training step.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct StepLoss {
    /// Behaviour-cloning MSE (mean over frames and both components).
    pub bc: f64,
    /// Mean event InfoNCE loss (NaN without contrastive frames).
    pub nce: f64,
}

/// The activations of one forward pass.
#[derive(Debug, Default)]
struct Activations {
    b: usize,
    /// Per frame, its range of compacted real rows.
    seg: Vec<(usize, usize)>,
    /// The robot's (px, py, vx, vy) per frame, and what `robot_encoder` makes of them.
    r4: Vec<f32>,
    robot_encoder: Vec<Vec<f32>>,
    /// The real pedestrian rows, and what `human_encoder` makes of them.
    x: Vec<f32>,
    human_encoder: Vec<Vec<f32>>,
    /// `joint_embedding` of [robot, human] per real row (after its ReLU).
    emb_pw: Vec<f32>,
    pairwise: Vec<Vec<f32>>,
    attention: Vec<Vec<f32>>,
    /// The attention weight of each real row (softmax over its frame).
    score: Vec<f32>,
    /// [goal − position, velocity] per frame, and what `task_encoder` makes of it.
    task_in: Vec<f32>,
    task_encoder: Vec<Vec<f32>>,
    /// [task, crowd] per frame, and `joint_encoder` of it (the contrastive feature).
    joint_in: Vec<f32>,
    joint: Vec<f32>,
    action: Vec<f32>,
}

fn forward_pass(cfg: &SailConfig, ly: &SailLayers, p: &[f32], f: Frames<'_>) -> Activations {
    let (n, w, h, l) = (cfg.max_humans, cfg.human_features(), cfg.hidden, cfg.local);
    let b = f.frames;
    let mut s = Activations {
        b,
        ..Activations::default()
    };
    for k in 0..b {
        s.r4.extend_from_slice(&f.robot[6 * k..6 * k + 4]);
        let goal = [
            f.robot[6 * k + 4] - f.robot[6 * k],
            f.robot[6 * k + 5] - f.robot[6 * k + 1],
        ];
        s.task_in
            .extend_from_slice(&[goal[0], goal[1], f.robot[6 * k + 2], f.robot[6 * k + 3]]);
        let lo = s.x.len() / w;
        for i in 0..n {
            if f.mask[k * n + i] > 0.0 {
                s.x.extend_from_slice(&f.humans[(k * n + i) * w..(k * n + i + 1) * w]);
            }
        }
        s.seg.push((lo, s.x.len() / w));
    }
    let rows = s.x.len() / w;
    chain(&s.r4, b, &ly.robot_encoder, p, false, &mut s.robot_encoder);
    chain(
        &s.x,
        rows,
        &ly.human_encoder,
        p,
        false,
        &mut s.human_encoder,
    );
    // joint_embedding on [robot, human]: the robot's half once per frame.
    let je = ly.joint_embedding;
    let wje = View::rows(&p[je.w..je.w + h * 2 * l], h, 2 * l);
    let mut robot_part = vec![0f32; b * h];
    gemm(
        &mut robot_part,
        false,
        View::rows(out(&s.robot_encoder), b, l),
        wje.cols(0, l).t(),
    );
    s.emb_pw = vec![0f32; rows * h];
    for (k, &(lo, hi)) in s.seg.iter().enumerate() {
        for r in lo..hi {
            for j in 0..h {
                s.emb_pw[r * h + j] = robot_part[k * h + j] + p[je.b + j];
            }
        }
    }
    gemm(
        &mut s.emb_pw,
        true,
        View::rows(out(&s.human_encoder), rows, l),
        wje.cols(l, l).t(),
    );
    s.emb_pw.iter_mut().for_each(|v| *v = v.max(0.0));
    chain(&s.emb_pw, rows, &ly.pairwise, p, true, &mut s.pairwise);
    chain(&s.emb_pw, rows, &ly.attention, p, true, &mut s.attention);
    let logit = out(&s.attention);
    s.score = vec![0f32; rows];
    let mut crowd = vec![0f32; b * h];
    for (k, &(lo, hi)) in s.seg.iter().enumerate() {
        if lo == hi {
            continue;
        }
        let max = logit[lo..hi].iter().copied().fold(f32::MIN, f32::max);
        let mut sum = 0.0;
        for (sc, l) in s.score[lo..hi].iter_mut().zip(&logit[lo..hi]) {
            *sc = (l - max).exp();
            sum += *sc;
        }
        for r in lo..hi {
            s.score[r] /= sum + 1e-30;
            let fp = &out(&s.pairwise)[r * h..(r + 1) * h];
            for (c, v) in crowd[k * h..(k + 1) * h].iter_mut().zip(fp) {
                *c += s.score[r] * v;
            }
        }
    }
    chain(
        &s.task_in,
        b,
        &ly.task_encoder,
        p,
        false,
        &mut s.task_encoder,
    );
    s.joint_in = Vec::with_capacity(b * 2 * h);
    for k in 0..b {
        s.joint_in
            .extend_from_slice(&out(&s.task_encoder)[k * h..(k + 1) * h]);
        s.joint_in.extend_from_slice(&crowd[k * h..(k + 1) * h]);
    }
    dense(&s.joint_in, b, ly.joint_encoder, p, true, &mut s.joint);
    dense(&s.joint, b, ly.planner, p, false, &mut s.action);
    s
}

/// Back through [`forward_pass`] from the gradients of the action and of the joint feature.
fn backward_pass(
    cfg: &SailConfig,
    ly: &SailLayers,
    p: &[f32],
    s: &Activations,
    mut d_action: Vec<f32>,
    mut d_joint: Vec<f32>,
    g: &mut [f32],
) {
    let (h, l, b) = (cfg.hidden, cfg.local, s.b);
    // planner: action = W·joint + b, so d_joint += d_action·W, dW += d_actionᵀ·joint.
    let mut dj = Vec::new();
    dense_back(
        &s.joint,
        &s.action,
        b,
        ly.planner,
        p,
        false,
        &mut d_action,
        g,
        Some(&mut dj),
    );
    d_joint.iter_mut().zip(&dj).for_each(|(a, c)| *a += c);
    // joint_encoder: joint = relu(W·[task, crowd] + b); d_pre = d_joint ⊙ [joint > 0].
    let mut d_joint_in = Vec::new();
    dense_back(
        &s.joint_in,
        &s.joint,
        b,
        ly.joint_encoder,
        p,
        true,
        &mut d_joint,
        g,
        Some(&mut d_joint_in),
    );
    let (mut d_task, mut d_crowd) = (Vec::with_capacity(b * h), Vec::with_capacity(b * h));
    for k in 0..b {
        d_task.extend_from_slice(&d_joint_in[k * 2 * h..k * 2 * h + h]);
        d_crowd.extend_from_slice(&d_joint_in[k * 2 * h + h..(k + 1) * 2 * h]);
    }
    // task_encoder: a chain of ReLU layers on [goal − position, velocity].
    chain_back(
        &s.task_in,
        b,
        &ly.task_encoder,
        p,
        false,
        &s.task_encoder,
        d_task,
        g,
        false,
    );
    // Attention pooling: crowd = Σ_r α_r·pw_r with α = softmax(logit) over the frame's rows,
    // so d_pw_r = α_r·d_crowd and, with ds_r = pw_r·d_crowd, the softmax backward
    // d_logit_r = α_r·(ds_r − Σ_q α_q·ds_q).
    let rows = s.score.len();
    let (mut d_pw, mut d_logit) = (vec![0f32; rows * h], vec![0f32; rows]);
    for (k, &(lo, hi)) in s.seg.iter().enumerate() {
        let dc = &d_crowd[k * h..(k + 1) * h];
        let mut mean = 0.0;
        for r in lo..hi {
            let fp = &out(&s.pairwise)[r * h..(r + 1) * h];
            let ds: f32 = fp.iter().zip(dc).map(|(a, c)| a * c).sum();
            d_logit[r] = ds;
            mean += s.score[r] * ds;
            for (d, c) in d_pw[r * h..(r + 1) * h].iter_mut().zip(dc) {
                *d = s.score[r] * c;
            }
        }
        for (dl, sc) in d_logit[lo..hi].iter_mut().zip(&s.score[lo..hi]) {
            *dl = sc * (*dl - mean);
        }
    }
    let mut d_emb = chain_back(
        &s.emb_pw,
        rows,
        &ly.pairwise,
        p,
        true,
        &s.pairwise,
        d_pw,
        g,
        true,
    );
    let d_att = chain_back(
        &s.emb_pw,
        rows,
        &ly.attention,
        p,
        true,
        &s.attention,
        d_logit,
        g,
        true,
    );
    // emb_pw feeds both chains: its gradient is their sum, through its ReLU.
    d_emb.iter_mut().zip(&d_att).for_each(|(a, c)| *a += c);
    d_emb.iter_mut().zip(&s.emb_pw).for_each(|(d, v)| {
        // A select, not a conditional store, so that the loop vectorises.
        *d = if *v <= 0.0 { 0.0 } else { *d };
    });
    // joint_embedding: pre_r = W_robot·robot_k + W_human·human_r + b for the rows r of frame
    // k, so db = Σ_r d_r, dW_human = Σ_r d_r·human_rᵀ, dW_robot = Σ_k (Σ_r∈k d_r)·robot_kᵀ,
    // d_human_r = d_r·W_human, d_robot_k = (Σ_r∈k d_r)·W_robot: the robot half on the
    // per-frame sums.
    let je = ly.joint_embedding;
    let mut d_sum = vec![0f32; b * h];
    for (k, &(lo, hi)) in s.seg.iter().enumerate() {
        for r in lo..hi {
            for j in 0..h {
                d_sum[k * h + j] += d_emb[r * h + j];
                g[je.b + j] += d_emb[r * h + j];
            }
        }
    }
    let mut gw = vec![0f32; h * l];
    for (half, x, dy, m) in [
        (1, out(&s.human_encoder), &d_emb[..], rows),
        (0, out(&s.robot_encoder), &d_sum[..], b),
    ] {
        gemm(
            &mut gw,
            false,
            View::rows(dy, m, h).t(),
            View::rows(x, m, l),
        );
        for i in 0..h {
            for j in 0..l {
                g[je.w + i * 2 * l + half * l + j] += gw[i * l + j];
            }
        }
    }
    let wje = View::rows(&p[je.w..je.w + h * 2 * l], h, 2 * l);
    let mut d_human = vec![0f32; rows * l];
    gemm(
        &mut d_human,
        false,
        View::rows(&d_emb, rows, h),
        wje.cols(l, l),
    );
    let mut d_robot = vec![0f32; b * l];
    gemm(
        &mut d_robot,
        false,
        View::rows(&d_sum, b, h),
        wje.cols(0, l),
    );
    // The encoders: chains of ReLU layers on the pedestrian rows and the robot's state.
    chain_back(
        &s.x,
        rows,
        &ly.human_encoder,
        p,
        false,
        &s.human_encoder,
        d_human,
        g,
        false,
    );
    chain_back(
        &s.r4,
        b,
        &ly.robot_encoder,
        p,
        false,
        &s.robot_encoder,
        d_robot,
        g,
        false,
    );
}

/// `x / max(‖x‖, 1e-12)` per row of width `d`, returning the norms.
fn normalise_rows(x: &mut [f32], d: usize) -> Vec<f32> {
    x.chunks_mut(d)
        .map(|row| {
            let norm = row.iter().map(|v| v * v).sum::<f32>().sqrt().max(1e-12);
            row.iter_mut().for_each(|v| *v /= norm);
            norm
        })
        .collect()
}

/// Back through [`normalise_rows`]: `dy` (of the normalised rows `y`) into the gradient of
/// the raw rows, in place.
fn normalise_rows_back(y: &[f32], norms: &[f32], d: usize, dy: &mut [f32]) {
    for ((row, dr), norm) in y.chunks(d).zip(dy.chunks_mut(d)).zip(norms) {
        let dot: f32 = row.iter().zip(dr.iter()).map(|(a, c)| a * c).sum();
        let clamped = *norm <= 1e-12;
        for (dv, v) in dr.iter_mut().zip(row) {
            *dv = if clamped {
                *dv / norm
            } else {
                (*dv - v * dot) / norm
            };
        }
    }
}

/// The event loss of the contrastive frames `lo..hi` (positions in `ev.rows`) of this part:
/// its sum over (frame, horizon step), and with `scale` the gradient of `scale × sum` into
/// `d_joint` (rows of the part's frames, offset `first`) and `g`.
#[allow(clippy::too_many_arguments)]
fn events(
    cfg: &SailConfig,
    ly: &SailLayers,
    p: &[f32],
    joint: &[f32],
    ev: Events<'_>,
    range: (usize, usize),
    first: usize,
    scale: Option<f32>,
    d_joint: &mut [f32],
    g: &mut [f32],
) -> f64 {
    let (lo, hi) = range;
    let (h, d, e) = (cfg.hidden, cfg.head_dim, cfg.event_hidden);
    let s = ev.samples;
    let (hz, m) = (s.horizon, s.negatives);
    let nr = hi - lo;
    if nr == 0 {
        return 0.0;
    }
    // The query head.
    let mut fj = Vec::with_capacity(nr * h);
    for &r in &ev.rows[lo..hi] {
        let r = r as usize - first;
        fj.extend_from_slice(&joint[r * h..(r + 1) * h]);
    }
    let mut head = Vec::new();
    chain(&fj, nr, &ly.head, p, true, &mut head);
    let mut q = out(&head).to_vec();
    let q_norm = normalise_rows(&mut q, d);
    // Every key of these frames as one matrix: the positives, then the real negatives.
    let (mut xs, mut ts, mut seg) = (Vec::new(), Vec::new(), Vec::with_capacity(nr));
    for f in lo..hi {
        let start = ts.len();
        for k in 0..hz {
            xs.extend_from_slice(&s.pos[(f * hz + k) * 2..(f * hz + k) * 2 + 2]);
            ts.push(s.pos_time[k]);
        }
        for j in 0..m {
            if s.neg_mask[f * m + j] > 0.0 {
                xs.extend_from_slice(&s.neg[(f * m + j) * 2..(f * m + j) * 2 + 2]);
                ts.push(s.neg_time[j]);
            }
        }
        seg.push((start, ts.len()));
    }
    let nk = ts.len();
    let (mut te, mut se) = (Vec::new(), Vec::new());
    dense(&ts, nk, ly.event_temporal, p, true, &mut te);
    dense(&xs, nk, ly.event_spatial, p, true, &mut se);
    let mut joined = Vec::with_capacity(nk * 2 * e);
    for k in 0..nk {
        joined.extend_from_slice(&te[k * e..(k + 1) * e]);
        joined.extend_from_slice(&se[k * e..(k + 1) * e]);
    }
    let mut enc = Vec::new();
    chain(&joined, nk, &ly.event_encoder, p, true, &mut enc);
    let mut keys = out(&enc).to_vec();
    let k_norm = normalise_rows(&mut keys, d);
    // Similarities and InfoNCE per frame.
    let mut loss = 0.0f64;
    let mut d_sim = vec![0f32; if scale.is_some() { nk } else { 0 }];
    let mut sim = vec![0f32; nk];
    for (fi, &(a, z)) in seg.iter().enumerate() {
        let qf = &q[fi * d..(fi + 1) * d];
        for k in a..z {
            sim[k] = qf
                .iter()
                .zip(&keys[k * d..(k + 1) * d])
                .map(|(u, v)| u * v)
                .sum::<f32>()
                / ev.tau;
        }
        let neg = &sim[a + hz..z];
        for k in 0..hz {
            let sp = sim[a + k];
            let max = neg.iter().copied().fold(sp, f32::max);
            let sum = (sp - max).exp() + neg.iter().map(|v| (v - max).exp()).sum::<f32>();
            let lse = sum.ln() + max;
            loss += (lse - sp) as f64;
            // loss = lse − sim_pos: d sim_j = softmax_j − [j is the positive].
            if let Some(c) = scale {
                d_sim[a + k] += ((sp - lse).exp() - 1.0) * c;
                for (j, v) in neg.iter().enumerate() {
                    d_sim[a + hz + j] += (v - lse).exp() * c;
                }
            }
        }
    }
    let Some(_) = scale else {
        return loss;
    };
    // Back into the query and the keys.
    // sim_k = q·key_k/τ: dq += d_sim_k·key_k/τ, d_key_k = d_sim_k·q/τ.
    let mut dq = vec![0f32; nr * d];
    let mut dk = vec![0f32; nk * d];
    for (fi, &(a, z)) in seg.iter().enumerate() {
        let qf = &q[fi * d..(fi + 1) * d];
        for k in a..z {
            let ds = d_sim[k] / ev.tau;
            for i in 0..d {
                dq[fi * d + i] += ds * keys[k * d + i];
                dk[k * d + i] = ds * qf[i];
            }
        }
    }
    // Keys y = x/‖x‖: dx = (dy − y·(y·dy))/‖x‖; then back through the event encoder.
    normalise_rows_back(&keys, &k_norm, d, &mut dk);
    let d_joined = chain_back(&joined, nk, &ly.event_encoder, p, true, &enc, dk, g, true);
    let (mut d_te, mut d_se) = (Vec::with_capacity(nk * e), Vec::with_capacity(nk * e));
    for k in 0..nk {
        d_te.extend_from_slice(&d_joined[k * 2 * e..k * 2 * e + e]);
        d_se.extend_from_slice(&d_joined[k * 2 * e + e..(k + 1) * 2 * e]);
    }
    dense_back(&ts, &te, nk, ly.event_temporal, p, true, &mut d_te, g, None);
    dense_back(&xs, &se, nk, ly.event_spatial, p, true, &mut d_se, g, None);
    normalise_rows_back(&q, &q_norm, d, &mut dq);
    let d_fj = chain_back(&fj, nr, &ly.head, p, true, &head, dq, g, true);
    for (i, &r) in ev.rows[lo..hi].iter().enumerate() {
        let r = r as usize - first;
        for j in 0..h {
            d_joint[r * h + j] += d_fj[i * h + j];
        }
    }
    loss
}

/// Whole-batch normalisers of a step.
#[derive(Clone, Copy)]
struct Scales {
    /// d(bc)/d(action − target) per element.
    bc: f32,
    /// weight / (contrastive frames × horizon).
    nce: f32,
}

/// One part (frames `first..first + f.frames` of the batch): (squared error sum, NCE sum,
/// gradient).
#[allow(clippy::too_many_arguments)]
fn part(
    cfg: &SailConfig,
    ly: &SailLayers,
    p: &[f32],
    f: Frames<'_>,
    target: &[f32],
    ev: Option<(Events<'_>, (usize, usize))>,
    first: usize,
    sc: Scales,
) -> (f64, f64, Vec<f32>) {
    let s = forward_pass(cfg, ly, p, f);
    let mut g = vec![0f32; p.len()];
    let mut sq = 0.0f64;
    let d_action: Vec<f32> = s
        .action
        .iter()
        .zip(target)
        .map(|(a, t)| {
            let e = a - t;
            sq += (e * e) as f64;
            sc.bc * e
        })
        .collect();
    let mut d_joint = vec![0f32; s.b * cfg.hidden];
    let nce = match ev {
        Some((ev, range)) => events(
            cfg,
            ly,
            p,
            &s.joint,
            ev,
            range,
            first,
            Some(sc.nce),
            &mut d_joint,
            &mut g,
        ),
        None => 0.0,
    };
    backward_pass(cfg, ly, p, &s, d_action, d_joint, &mut g);
    (sq, nce, g)
}

/// The hand-written step and forward pass for one configuration, with the layers' places
/// in the flat parameter vector looked up once.
#[derive(Debug, Clone)]
pub struct SailFused {
    cfg: SailConfig,
    ly: SailLayers,
}

impl SailFused {
    /// The kernel of the student described by `cfg`.
    pub fn new(cfg: &SailConfig) -> Self {
        Self {
            cfg: cfg.clone(),
            ly: SailLayers::new(cfg),
        }
    }

    /// The configuration.
    pub fn config(&self) -> &SailConfig {
        &self.cfg
    }

    /// One training step: the losses, and the gradient of `bc + weight × nce` written into
    /// `grads` (the flat parameter vector's length). `target` holds `frames × 2` velocities.
    pub fn train_step(
        &self,
        params: &[f32],
        f: Frames<'_>,
        target: &[f32],
        ev: Option<Events<'_>>,
        grads: &mut [f32],
    ) -> StepLoss {
        let (cfg, ly) = (&self.cfg, &self.ly);
        let b = f.frames;
        let nr = ev.map_or(0, |e| e.rows.len());
        let hz = ev.map_or(0, |e| e.samples.horizon);
        let sc = Scales {
            bc: 1.0 / b.max(1) as f32,
            nce: ev.map_or(0.0, |e| e.weight) / (nr * hz).max(1) as f32,
        };
        let ev = ev.filter(|_| nr > 0);
        let (n, w) = (cfg.max_humans, cfg.human_features());
        let sub = |lo: usize, hi: usize| Frames {
            frames: hi - lo,
            robot: &f.robot[6 * lo..6 * hi],
            humans: &f.humans[lo * n * w..hi * n * w],
            mask: &f.mask[lo * n..hi * n],
        };
        let ev_in = |lo: usize, hi: usize| {
            ev.map(|e| {
                let a = e.rows.partition_point(|r| (*r as usize) < lo);
                let z = e.rows.partition_point(|r| (*r as usize) < hi);
                (e, (a, z))
            })
        };
        let parts = if b >= SPLIT {
            let half = b / 2;
            let (x, y) = rayon::join(
                || {
                    part(
                        cfg,
                        ly,
                        params,
                        sub(0, half),
                        &target[..2 * half],
                        ev_in(0, half),
                        0,
                        sc,
                    )
                },
                || {
                    part(
                        cfg,
                        ly,
                        params,
                        sub(half, b),
                        &target[2 * half..],
                        ev_in(half, b),
                        half,
                        sc,
                    )
                },
            );
            vec![x, y]
        } else {
            vec![part(cfg, ly, params, f, target, ev_in(0, b), 0, sc)]
        };
        grads.fill(0.0);
        let (mut sq, mut nce) = (0.0, 0.0);
        for (s, c, g) in parts {
            sq += s;
            nce += c;
            grads.iter_mut().zip(&g).for_each(|(a, v)| *a += v);
        }
        StepLoss {
            bc: sq / (2 * b).max(1) as f64,
            nce: if nr > 0 {
                nce / (nr * hz) as f64
            } else {
                f64::NAN
            },
        }
    }

    /// The student's velocities for a batch of frames (`frames × 2`).
    pub fn actions(&self, params: &[f32], f: Frames<'_>) -> Vec<f32> {
        forward_pass(&self.cfg, &self.ly, params, f).action
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sail::synthetic::SyntheticBatch;
    use crate::sail::{SailNet, event_nce};
    use candle_core::{Device, Tensor};

    /// A batch of `b` frames, frame k with 10 pedestrians when k is odd, 5 otherwise, the
    /// even frames and frame 5 contrastive, over 3 steps.
    fn batch(cfg: &SailConfig, b: usize) -> SyntheticBatch {
        SyntheticBatch::new(cfg, b, 3, |k| k % 2 == 0 || k == 5, 7)
    }

    fn close(a: &[f32], b: &[f32], tol: f32) {
        assert_eq!(a.len(), b.len());
        let scale = b.iter().fold(1e-3f32, |m, v| m.max(v.abs()));
        for (i, (x, y)) in a.iter().zip(b).enumerate() {
            assert!(
                (x - y).abs() <= tol * scale,
                "element {i}: {x} vs {y} (scale {scale})"
            );
        }
    }

    #[test]
    fn the_step_equals_candle_autograd_on_the_reference_network() {
        let cfg = SailConfig::default();
        for b in [6, 40] {
            let net = SailNet::new(cfg.clone(), 3).unwrap();
            let params = net.flat().unwrap();
            let bt = batch(&cfg, b);
            let kernel = SailFused::new(&cfg);
            let (n, w) = (cfg.max_humans, cfg.human_features());
            let dev = Device::Cpu;
            let out = net
                .forward(
                    &Tensor::from_slice(&bt.robot, (b, 6), &dev).unwrap(),
                    &Tensor::from_slice(&bt.humans, (b, n, w), &dev).unwrap(),
                    &Tensor::from_slice(&bt.mask, (b, n), &dev).unwrap(),
                )
                .unwrap();
            let tgt = Tensor::from_slice(&bt.target, (b, 2), &dev).unwrap();
            let bc = (&out.action - &tgt)
                .unwrap()
                .sqr()
                .unwrap()
                .mean_all()
                .unwrap();
            let idx = Tensor::from_slice(&bt.rows, bt.rows.len(), &dev).unwrap();
            let q = net
                .query(&out.feat_joint.index_select(&idx, 0).unwrap())
                .unwrap();
            let nce =
                event_nce(&cfg, &q, net.params().as_tensor(), bt.samples.clone(), 0.2).unwrap();
            let loss = (&bc + (&nce * 2.0).unwrap()).unwrap();
            let want_g: Vec<f32> = loss
                .backward()
                .unwrap()
                .get(net.params())
                .unwrap()
                .to_vec1()
                .unwrap();
            let f = bt.frames();
            let mut g = vec![0f32; params.len()];
            let got = kernel.train_step(&params, f, &bt.target, Some(bt.events(0.2, 2.0)), &mut g);
            let want_bc = bc.to_scalar::<f32>().unwrap() as f64;
            let want_nce = nce.to_scalar::<f32>().unwrap() as f64;
            assert!(
                (got.bc - want_bc).abs() < 1e-5 * want_bc.max(1.0),
                "{got:?} vs {want_bc}"
            );
            assert!(
                (got.nce - want_nce).abs() < 1e-4 * want_nce.max(1.0),
                "{got:?} vs {want_nce}"
            );
            close(&g, &want_g, 1e-4);
            let acts = kernel.actions(&params, f);
            close(
                &acts,
                &out.action.flatten_all().unwrap().to_vec1::<f32>().unwrap(),
                1e-5,
            );
            // Without the contrastive part: the plain MSE gradient.
            let want_bc_g: Vec<f32> = bc
                .backward()
                .unwrap()
                .get(net.params())
                .unwrap()
                .to_vec1()
                .unwrap();
            let plain = kernel.train_step(&params, f, &bt.target, None, &mut g);
            assert!(plain.nce.is_nan());
            close(&g, &want_bc_g, 1e-4);
        }
    }

    #[test]
    fn the_step_does_not_depend_on_the_thread_count() {
        let cfg = SailConfig::default();
        let params = SailNet::new(cfg.clone(), 4).unwrap().flat().unwrap();
        let bt = batch(&cfg, 64);
        let kernel = SailFused::new(&cfg);
        let run = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            pool.install(|| {
                let mut g = vec![0f32; params.len()];
                let l = kernel.train_step(
                    &params,
                    bt.frames(),
                    &bt.target,
                    Some(bt.events(0.2, 2.0)),
                    &mut g,
                );
                (l.bc.to_bits(), l.nce.to_bits(), g)
            })
        };
        assert_eq!(run(1), run(2));
    }
}
