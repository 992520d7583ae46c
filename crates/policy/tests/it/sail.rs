//! Social-NCE's student and contrastive loss: the loss against hand-computed values, the
//! masking of padded pedestrians, the input layout and gradients reaching every layer.

use candle_core::{Device, Tensor};
use policy::sail::{SailConfig, SailNet, info_nce, masked_softmax, sail_input};

fn t(v: &[f32], shape: &[usize]) -> Tensor {
    Tensor::from_slice(v, shape, &Device::Cpu).unwrap()
}

#[test]
fn info_nce_equals_a_hand_computed_value() {
    // One frame, horizon 2, keys in 2D. q = (1, 0); positives (1, 0) and (0, 1);
    // negatives (0, 1), (-1, 0) and a masked (1, 0) that must not count; τ = 0.5.
    let q = t(&[1.0, 0.0], &[1, 2]);
    let pos = t(&[1.0, 0.0, 0.0, 1.0], &[1, 2, 2]);
    let neg = t(&[0.0, 1.0, -1.0, 0.0, 1.0, 0.0], &[1, 3, 2]);
    let mask = t(&[1.0, 1.0, 0.0], &[1, 3]);
    let loss = info_nce(&q, &pos, &neg, &mask, 0.5)
        .unwrap()
        .to_scalar::<f32>()
        .unwrap() as f64;
    // k = 1: logits [2, 0, -2]; k = 2: logits [0, 0, -2]; loss_k = lse - logits[0].
    let lse = |xs: &[f64]| xs.iter().map(|x| x.exp()).sum::<f64>().ln();
    let want = ((lse(&[2.0, 0.0, -2.0]) - 2.0) + (lse(&[0.0, 0.0, -2.0]) - 0.0)) / 2.0;
    assert!((loss - want).abs() < 1e-6, "{loss} vs {want}");
}

#[test]
fn masked_softmax_gives_padding_nothing() {
    let logit = t(&[1.0, 2.0, 50.0, 0.5, 0.5, 0.5], &[2, 3]);
    let mask = t(&[1.0, 1.0, 0.0, 1.0, 0.0, 0.0], &[2, 3]);
    let w: Vec<Vec<f32>> = masked_softmax(&logit, &mask).unwrap().to_vec2().unwrap();
    let e = (1.0f32).exp() / ((1.0f32).exp() + (2.0f32).exp());
    assert!((w[0][0] - e).abs() < 1e-6 && w[0][2] == 0.0, "{w:?}");
    assert_eq!(w[1], [1.0, 0.0, 0.0]);
}

#[test]
fn input_rows_hold_own_then_relative_states() {
    let cfg = SailConfig {
        max_humans: 3,
        ..SailConfig::default()
    };
    let (mut r, mut h, mut m) = (vec![0f32; 6], vec![9f32; 3 * 12], vec![9f32; 3]);
    let humans = [[1.0, 2.0, 0.5, 0.0], [4.0, 6.0, 0.0, 1.0]];
    sail_input(
        &cfg,
        [0.0, -4.0, 0.0, 0.0, 0.0, 4.0],
        &humans,
        &mut r,
        &mut h,
        &mut m,
    );
    assert_eq!(m, [1.0, 1.0, 0.0]);
    assert_eq!(&h[..8], &[1.0, 2.0, 0.5, 0.0, 3.0, 4.0, -0.5, 1.0]);
    assert_eq!(&h[8..12], &[0.0; 4]);
    assert_eq!(&h[12..20], &[4.0, 6.0, 0.0, 1.0, -3.0, -4.0, 0.5, -1.0]);
    assert!(h[24..].iter().all(|x| *x == 0.0));
}

#[test]
fn padding_does_not_change_the_action_and_gradients_reach_every_layer() {
    let cfg = SailConfig {
        max_humans: 4,
        ..SailConfig::default()
    };
    let net = SailNet::new(cfg.clone(), 7).unwrap();
    let humans = [[1.0, 2.0, 0.5, 0.0], [4.0, 6.0, 0.0, 1.0]];
    let robot = [0.0, -4.0, 0.1, 0.2, 0.0, 4.0];
    let w = cfg.human_features();
    let (mut r, mut h, mut m) = (vec![0f32; 6], vec![0f32; 4 * w], vec![0f32; 4]);
    sail_input(&cfg, robot, &humans, &mut r, &mut h, &mut m);
    let a = net.act(&r, &h, &m).unwrap();
    // Garbage in the padded rows must not matter.
    for x in &mut h[2 * w..] {
        *x = 3.0;
    }
    let b = net.act(&r, &h, &m).unwrap();
    assert_eq!(a, b);
    // Loss through the action and the contrastive heads reaches every tensor.
    let dev = Device::Cpu;
    let out = net
        .forward(&t(&r, &[1, 6]), &t(&h, &[1, 4, w]), &t(&m, &[1, 4]))
        .unwrap();
    let q = net.query(&out.feat_joint).unwrap();
    let space = Tensor::from_slice(&[0.3f32, 0.1, -0.2, 0.5], (1, 2, 2), &dev).unwrap();
    let time = Tensor::from_slice(&[-0.5f32, 0.5], (1, 2, 1), &dev).unwrap();
    let keys = net.key(&space, &time).unwrap();
    let nce = info_nce(
        &q,
        &keys.narrow(1, 0, 1).unwrap(),
        &keys.narrow(1, 1, 1).unwrap(),
        &t(&[1.0], &[1, 1]),
        0.2,
    )
    .unwrap();
    let loss = (out.action.sqr().unwrap().sum_all().unwrap() + nce).unwrap();
    let grads = loss.backward().unwrap();
    let g: Vec<f32> = grads.get(net.params()).unwrap().to_vec1().unwrap();
    for policy::ParamSpec {
        name,
        shape,
        offset: at,
    } in net.tensors()
    {
        if name.ends_with(".weight") {
            let len: usize = shape.iter().product();
            assert!(
                g[*at..at + len].iter().any(|x| *x != 0.0),
                "no gradient reaches {name}"
            );
        }
    }
}

#[test]
fn model_files_round_trip_and_say_their_format() {
    let dir = std::env::temp_dir().join(format!("groupnav-sail-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("s.safetensors");
    let net = SailNet::new(SailConfig::default(), 3).unwrap();
    policy::sail::file::save(&net, "socialnce", serde_json::json!({"epoch": 2}), &path).unwrap();
    assert_eq!(
        policy::sail::file::format_of(&path).unwrap(),
        policy::sail::file::FORMAT
    );
    let (back, info) = policy::sail::file::load(&path).unwrap();
    assert_eq!(back.flat().unwrap(), net.flat().unwrap());
    assert_eq!(
        (info.name.as_str(), info.extra["epoch"].as_u64()),
        ("socialnce", Some(2))
    );
    // A policy-network file is not a SAIL file, and says so naming the file.
    let err = policy::file::load(&path).err().unwrap().to_string();
    assert!(
        err.contains("s.safetensors") && err.contains("groupnav-sail/1"),
        "{err}"
    );
    let bytes = std::fs::read(&path).unwrap();
    std::fs::write(&path, &bytes[..bytes.len() / 2]).unwrap();
    let err = policy::sail::file::load(&path).err().unwrap().to_string();
    assert!(err.contains("s.safetensors"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}

#[test]
fn fused_event_loss_equals_the_candle_ops_version_with_its_gradients() {
    use policy::sail::{EventSamples, event_nce, l2_normalise};
    use rand::{RngExt, SeedableRng};
    let cfg = SailConfig::default();
    let net = SailNet::new(cfg.clone(), 11).unwrap();
    let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(4);
    let (frames, h, m) = (37, 3, 12);
    let mut u = |n: usize, a: f32| {
        (0..n)
            .map(|_| rng.random_range(-a..a))
            .collect::<Vec<f32>>()
    };
    let q0 = u(frames * cfg.head_dim, 1.0);
    let pos = u(frames * h * 2, 2.0);
    let neg = u(frames * m * 2, 3.0);
    let pos_time: Vec<f32> = (0..h).map(|k| k as f32 - 1.0).collect();
    let neg_time: Vec<f32> = (0..m).map(|j| (j / 4) as f32 - 1.0).collect();
    let neg_mask: Vec<f32> = (0..frames * m)
        .map(|i| ((i * 7) % 5 != 0) as u8 as f32)
        .collect();
    let dev = Device::Cpu;
    let q_var = candle_core::Var::from_tensor(&t(&q0, &[frames, cfg.head_dim])).unwrap();
    let q = l2_normalise(q_var.as_tensor()).unwrap();
    // Reference: candle ops.
    let rep =
        |v: &[f32], n: usize| -> Vec<f32> { (0..n).flat_map(|_| v.iter().copied()).collect() };
    let kp = net
        .key(
            &t(&pos, &[frames, h, 2]),
            &Tensor::from_vec(rep(&pos_time, frames), (frames, h, 1), &dev).unwrap(),
        )
        .unwrap();
    let kn = net
        .key(
            &t(&neg, &[frames, m, 2]),
            &Tensor::from_vec(rep(&neg_time, frames), (frames, m, 1), &dev).unwrap(),
        )
        .unwrap();
    let want = info_nce(&q, &kp, &kn, &t(&neg_mask, &[frames, m]), 0.2).unwrap();
    let gw = want.backward().unwrap();
    // Fused.
    let samples = EventSamples {
        frames,
        horizon: h,
        negatives: m,
        pos,
        pos_time,
        neg,
        neg_time,
        neg_mask,
    };
    let got = event_nce(&cfg, &q, net.params().as_tensor(), samples, 0.2).unwrap();
    let gg = got.backward().unwrap();
    let (w, g) = (
        want.to_scalar::<f32>().unwrap(),
        got.to_scalar::<f32>().unwrap(),
    );
    assert!((w - g).abs() < 1e-5 * w.abs().max(1.0), "loss {g} vs {w}");
    let close = |a: Vec<f32>, b: Vec<f32>, what: &str| {
        let scale = a.iter().map(|x| x.abs()).fold(0f32, f32::max).max(1e-6);
        let worst = a
            .iter()
            .zip(&b)
            .map(|(x, y)| (x - y).abs())
            .fold(0f32, f32::max);
        assert!(
            worst <= 1e-4 * scale,
            "{what}: worst difference {worst} (scale {scale})"
        );
    };
    close(
        gw.get(&q_var)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap(),
        gg.get(&q_var)
            .unwrap()
            .flatten_all()
            .unwrap()
            .to_vec1()
            .unwrap(),
        "query gradient",
    );
    close(
        gw.get(net.params()).unwrap().to_vec1().unwrap(),
        gg.get(net.params()).unwrap().to_vec1().unwrap(),
        "parameter gradient",
    );
}
