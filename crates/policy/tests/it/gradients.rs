//! The fused forward/backward against candle's own ops and autograd, and against finite
//! differences.

use candle_core::{DType, Device, Tensor, Var};
use policy::{AttentionNet, Layout, NetConfig, reference_forward};
use rand::{RngExt, SeedableRng};
use rand_chacha::ChaCha8Rng;

/// `b` samples with between 1 and all pedestrian rows real and between 0 and all wall rows
/// real (real rows first in each part, as the environment writes them), features in
/// [−2, 2], and the same robot features in every row.
fn batch(cfg: &NetConfig, b: usize, seed: u64) -> Vec<f32> {
    let mut rng = ChaCha8Rng::seed_from_u64(seed);
    let (n, f, s) = (cfg.max_humans, cfg.row_features, cfg.self_features);
    let mut out = Vec::with_capacity(b * cfg.rows() * (f + 1));
    for k in 0..b {
        let real = 1 + (k * 7 + 3) % n;
        let walls = (k * 5 + 1) % (cfg.max_walls + 1);
        let me: Vec<f32> = (0..s).map(|_| rng.random_range(-2.0..2.0)).collect();
        for slot in 0..cfg.rows() {
            let is_real = if slot < n {
                slot < real
            } else {
                slot - n < walls
            };
            if is_real {
                out.extend_from_slice(&me);
                out.extend((s..f).map(|_| rng.random_range(-2.0f32..2.0)));
                out.push(1.0);
            } else {
                out.extend(std::iter::repeat_n(0.0, f + 1));
            }
        }
    }
    out
}

fn tiny() -> NetConfig {
    NetConfig {
        row_features: 5,
        self_features: 2,
        max_humans: 3,
        mlp1: vec![6, 4],
        mlp2: vec![5, 3],
        mlp3: vec![4, 3],
        mlp4: vec![7, 6, 5],
        n_actions: 4,
        ..NetConfig::default()
    }
}

/// [`tiny`] with four wall rows and their own two-layer embedding.
fn tiny_walls() -> NetConfig {
    NetConfig {
        max_walls: 4,
        mlp_walls: vec![5, 4],
        ..tiny()
    }
}

/// The paper's network with 12 wall rows.
fn paper_walls() -> NetConfig {
    NetConfig {
        max_walls: 12,
        mlp_walls: vec![150, 100],
        ..NetConfig::default()
    }
}

/// Σ c·output over the logits and the value (the attention columns are not trained).
fn loss(out: &Tensor, coef: &Tensor) -> Tensor {
    (out * coef).unwrap().sum_all().unwrap()
}

fn coefficients(cfg: &NetConfig, b: usize, dtype: DType) -> Tensor {
    let ow = cfg.output_width();
    let c: Vec<f32> = (0..b * ow)
        .map(|i| {
            if i % ow <= cfg.n_actions {
                ((i * 37 % 11) as f32 - 5.0) / 5.0
            } else {
                0.0
            }
        })
        .collect();
    Tensor::from_vec(c, (b, ow), &Device::Cpu)
        .unwrap()
        .to_dtype(dtype)
        .unwrap()
}

fn max_rel(a: &[f32], b: &[f32]) -> f32 {
    let scale = b.iter().fold(0f32, |m, x| m.max(x.abs())).max(1e-3);
    a.iter().zip(b).fold(0f32, |m, (x, y)| m.max((x - y).abs())) / scale
}

fn check_against_reference(cfg: NetConfig, b: usize) {
    let net = AttentionNet::new(cfg.clone(), 5).unwrap();
    // Biases off zero: a layer whose inputs all died would otherwise sit exactly on ReLU's
    // kink, where candle and the fused pass take different one-sided derivatives.
    let shifted: Vec<f32> = net.flat().unwrap().iter().map(|v| v + 0.01).collect();
    net.set_flat(&shifted).unwrap();
    let input = batch(&cfg, b, 9);
    let x = Tensor::from_vec(
        input.clone(),
        (b, cfg.rows(), cfg.input_width()),
        &Device::Cpu,
    )
    .unwrap();
    let coef = coefficients(&cfg, b, DType::F32);
    // Fused.
    let out = net.forward(&x).unwrap();
    let grads = loss(&out, &coef).backward().unwrap();
    let g_fused: Vec<f32> = grads.get(net.params()).unwrap().to_vec1().unwrap();
    // candle ops and autograd.
    let layout = Layout::new(&cfg);
    let p = Var::from_tensor(net.params().as_tensor()).unwrap();
    let ref_out = reference_forward(&cfg, &layout, &x, p.as_tensor()).unwrap();
    let ref_grads = loss(&ref_out, &coef).backward().unwrap();
    let g_ref: Vec<f32> = ref_grads.get(&p).unwrap().to_vec1().unwrap();
    let o1: Vec<f32> = out.flatten_all().unwrap().to_vec1().unwrap();
    let o2: Vec<f32> = ref_out.flatten_all().unwrap().to_vec1().unwrap();
    let (eo, eg) = (max_rel(&o1, &o2), max_rel(&g_fused, &g_ref));
    eprintln!(
        "batch {b}, {} params: outputs {eo:.1e}, gradients {eg:.1e} (relative to the largest)",
        layout.size
    );
    assert!(eo < 1e-5, "outputs differ by {eo}");
    assert!(eg < 1e-4, "gradients differ by {eg}");
    // The graph-free forward is the same pass.
    let values = net.forward_values(&input, b).unwrap();
    let a = cfg.n_actions;
    for k in 0..b {
        assert_eq!(
            &values.logits[k * a..(k + 1) * a],
            &o1[k * cfg.output_width()..k * cfg.output_width() + a]
        );
    }
}

#[test]
fn fused_equals_candle_ops_tiny() {
    check_against_reference(tiny(), 7);
}

#[test]
fn fused_equals_candle_ops_paper_network() {
    check_against_reference(NetConfig::default(), 33);
}

#[test]
fn wall_aware_fused_equals_candle_ops() {
    check_against_reference(tiny_walls(), 7);
    check_against_reference(paper_walls(), 33);
}

#[test]
fn without_wall_rows_a_wall_aware_network_is_the_paper_network() {
    // The shared layers start as the paper network's for the same seed (the walls' own
    // are drawn last), so with every wall row masked the two give the same bits.
    let (paper, walls) = (NetConfig::default(), paper_walls());
    let (a, b) = (
        AttentionNet::new(paper.clone(), 4).unwrap(),
        AttentionNet::new(walls.clone(), 4).unwrap(),
    );
    let flat_a = a.flat().unwrap();
    let flat_b = b.flat().unwrap();
    for p in &a.layout().params {
        let q = b.layout().params.iter().find(|q| q.name == p.name).unwrap();
        assert_eq!(
            flat_a[p.offset..p.offset + p.len()],
            flat_b[q.offset..q.offset + q.len()],
            "{}",
            p.name
        );
    }
    let n = 5;
    let input = batch(&paper, n, 3);
    let w = paper.input_width();
    let mut padded = Vec::new();
    for sample in input.chunks_exact(paper.rows() * w) {
        padded.extend_from_slice(sample);
        padded.extend(std::iter::repeat_n(0.0, walls.max_walls * w));
    }
    let (x, y) = (
        a.forward_values(&input, n).unwrap(),
        b.forward_values(&padded, n).unwrap(),
    );
    assert_eq!(x.logits, y.logits);
    assert_eq!(x.values, y.values);
    // A real wall row changes the output.
    padded[paper.rows() * w..paper.rows() * w + w].fill(0.5);
    padded[paper.rows() * w + paper.row_features] = 1.0;
    let z = b.forward_values(&padded, n).unwrap();
    assert_ne!(z.logits[..paper.n_actions], y.logits[..paper.n_actions]);
}

#[test]
fn reference_gradients_equal_finite_differences_in_f64() {
    finite_differences(tiny());
}

#[test]
fn wall_aware_reference_gradients_equal_finite_differences_in_f64() {
    finite_differences(tiny_walls());
}

fn finite_differences(cfg: NetConfig) {
    // The reference network in f64: autograd against central differences, every parameter.
    let layout = Layout::new(&cfg);
    let b = 4;
    let x = Tensor::from_vec(
        batch(&cfg, b, 2),
        (b, cfg.rows(), cfg.input_width()),
        &Device::Cpu,
    )
    .unwrap()
    .to_dtype(DType::F64)
    .unwrap();
    let flat: Vec<f64> = layout
        .init(8)
        .iter()
        .map(|v| *v as f64 * 1.3 + 0.01)
        .collect();
    let coef = coefficients(&cfg, b, DType::F64);
    let f = |p: &[f64]| -> f64 {
        let t = Tensor::from_slice(p, p.len(), &Device::Cpu).unwrap();
        loss(&reference_forward(&cfg, &layout, &x, &t).unwrap(), &coef)
            .to_scalar::<f64>()
            .unwrap()
    };
    let var =
        Var::from_tensor(&Tensor::from_slice(&flat, flat.len(), &Device::Cpu).unwrap()).unwrap();
    let grads = loss(
        &reference_forward(&cfg, &layout, &x, var.as_tensor()).unwrap(),
        &coef,
    )
    .backward()
    .unwrap();
    let g: Vec<f64> = grads.get(&var).unwrap().to_vec1().unwrap();
    let mut worst: f64 = 0.0;
    for i in 0..flat.len() {
        let h = 1e-6;
        let (mut up, mut down) = (flat.clone(), flat.clone());
        up[i] += h;
        down[i] -= h;
        let fd = (f(&up) - f(&down)) / (2.0 * h);
        worst = worst.max((fd - g[i]).abs() / fd.abs().max(1e-2));
    }
    eprintln!(
        "f64 reference vs central differences over {} parameters: {worst:.1e}",
        flat.len()
    );
    assert!(worst < 1e-6, "{worst}");
}

#[test]
fn fused_gradients_equal_the_f64_reference() {
    against_f64_reference(tiny());
}

#[test]
fn wall_aware_fused_gradients_equal_the_f64_reference() {
    against_f64_reference(tiny_walls());
}

fn against_f64_reference(cfg: NetConfig) {
    // The fused f32 op against the f64 reference's autograd (itself checked above).
    let layout = Layout::new(&cfg);
    let b = 6;
    let input = batch(&cfg, b, 4);
    let net = AttentionNet::new(cfg.clone(), 3).unwrap();
    // Off ReLU's kink, as in `check_against_reference`.
    let shifted: Vec<f32> = net.flat().unwrap().iter().map(|v| v + 0.01).collect();
    net.set_flat(&shifted).unwrap();
    let x32 = Tensor::from_vec(input, (b, cfg.rows(), cfg.input_width()), &Device::Cpu).unwrap();
    let g32: Vec<f32> = loss(
        &net.forward(&x32).unwrap(),
        &coefficients(&cfg, b, DType::F32),
    )
    .backward()
    .unwrap()
    .get(net.params())
    .unwrap()
    .to_vec1()
    .unwrap();
    let var = Var::from_tensor(&net.params().as_tensor().to_dtype(DType::F64).unwrap()).unwrap();
    let x64 = x32.to_dtype(DType::F64).unwrap();
    let g64: Vec<f64> = loss(
        &reference_forward(&cfg, &layout, &x64, var.as_tensor()).unwrap(),
        &coefficients(&cfg, b, DType::F64),
    )
    .backward()
    .unwrap()
    .get(&var)
    .unwrap()
    .to_vec1()
    .unwrap();
    let g64: Vec<f32> = g64.iter().map(|v| *v as f32).collect();
    let e = max_rel(&g32, &g64);
    eprintln!("fused f32 vs f64 reference gradients: {e:.1e}");
    assert!(e < 1e-5, "{e}");
}

#[test]
fn same_results_on_one_and_two_threads() {
    // A batch large enough for the parallel matrix products.
    let cfg = NetConfig::default();
    let b = 256;
    let input = batch(&cfg, b, 1);
    let run = |threads: usize| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let net = AttentionNet::new(cfg.clone(), 11).unwrap();
            let x = Tensor::from_vec(
                input.clone(),
                (b, cfg.rows(), cfg.input_width()),
                &Device::Cpu,
            )
            .unwrap();
            let out = net.forward(&x).unwrap();
            let g: Vec<f32> = loss(&out, &coefficients(&cfg, b, DType::F32))
                .backward()
                .unwrap()
                .get(net.params())
                .unwrap()
                .to_vec1()
                .unwrap();
            (out.flatten_all().unwrap().to_vec1::<f32>().unwrap(), g)
        })
    };
    let (one, two) = (run(1), run(2));
    assert!(one.0 == two.0, "outputs differ between 1 and 2 threads");
    assert!(one.1 == two.1, "gradients differ between 1 and 2 threads");
}

#[test]
fn masked_rows_change_nothing() {
    masked_rows(NetConfig::default());
}

#[test]
fn masked_wall_rows_change_nothing() {
    masked_rows(paper_walls());
}

fn masked_rows(cfg: NetConfig) {
    let net = AttentionNet::new(cfg.clone(), 2).unwrap();
    let mut input = batch(&cfg, 4, 6);
    let before = net.forward_values(&input, 4).unwrap();
    // Garbage in every masked row's features.
    let w = cfg.input_width();
    for row in input.chunks_exact_mut(w) {
        if row[cfg.row_features] == 0.0 {
            row[6..cfg.row_features].fill(123.0);
        }
    }
    let after = net.forward_values(&input, 4).unwrap();
    assert_eq!(before, after);
    for k in 0..4 {
        let s: f32 = before.attention[k * cfg.rows()..(k + 1) * cfg.rows()]
            .iter()
            .sum();
        assert!((s - 1.0).abs() < 1e-5);
    }
}
