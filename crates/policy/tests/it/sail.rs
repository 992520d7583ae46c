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
    for (name, shape, at) in net.tensors() {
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
    policy::sail_file::save(&net, "socialnce", serde_json::json!({"epoch": 2}), &path).unwrap();
    assert_eq!(
        policy::sail_file::format_of(&path).unwrap(),
        policy::sail_file::FORMAT
    );
    let (back, info) = policy::sail_file::load(&path).unwrap();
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
    let err = policy::sail_file::load(&path).err().unwrap().to_string();
    assert!(err.contains("s.safetensors"), "{err}");
    std::fs::remove_dir_all(&dir).ok();
}
