//! `cargo xtask bench snce [--json]`: one SocialNCE minibatch (128 frames, half with 5 and
//! half with 10 pedestrians, the shipped config's horizon and negatives) through the
//! hand-written training step (`policy::sail::fused::SailFused::train_step`) and through the same
//! network and loss on candle's autograd (`SailNet::forward`, `query`, `event_nce`,
//! `backward`), with and without the contrastive loss, timed side by side in one run.

use anyhow::Result;
use candle_core::{Device, Tensor};
use groupnav_files::TomlConfig as _;
use policy::sail::synthetic::SyntheticBatch;
use policy::sail::{SailNet, event_nce};

/// The candle-autograd step: loss and the gradient as values.
fn candle_step(
    net: &SailNet,
    bt: &SyntheticBatch,
    contrast: Option<(f64, f64)>,
) -> Result<(f32, Vec<f32>)> {
    let cfg = net.config();
    let (n, w) = (cfg.max_humans, cfg.human_features());
    let b = bt.target.len() / 2;
    let dev = Device::Cpu;
    let out = net.forward(
        &Tensor::from_slice(&bt.robot, (b, 6), &dev)?,
        &Tensor::from_slice(&bt.humans, (b, n, w), &dev)?,
        &Tensor::from_slice(&bt.mask, (b, n), &dev)?,
    )?;
    let target = Tensor::from_slice(&bt.target, (b, 2), &dev)?;
    let mut loss = (&out.action - &target)?.sqr()?.mean_all()?;
    if let Some((tau, weight)) = contrast {
        let rows = Tensor::from_slice(&bt.rows, bt.rows.len(), &dev)?;
        let q = net.query(&out.feat_joint.index_select(&rows, 0)?)?;
        let nce = event_nce(cfg, &q, net.params().as_tensor(), bt.samples.clone(), tau)?;
        loss = (loss + (nce * weight)?)?;
    }
    let g = loss
        .backward()?
        .get(net.params())
        .map(|t| t.to_vec1::<f32>())
        .transpose()?
        .unwrap_or_default();
    Ok((loss.to_scalar::<f32>()?, g))
}

fn median_ms(mut run: impl FnMut() -> Result<()>, reps: usize) -> Result<f64> {
    run()?;
    let mut t = Vec::with_capacity(reps);
    for _ in 0..reps {
        let s = std::time::Instant::now();
        run()?;
        t.push(s.elapsed().as_secs_f64() * 1e3);
    }
    t.sort_by(f64::total_cmp);
    Ok(t[t.len() / 2])
}

pub(crate) fn run(json: bool) -> Result<()> {
    let root = crate::workspace_root();
    let cfg = baselines::SnceConfig::from_toml_file(&root.join("configs/train/socialnce.toml"))?;
    let net = SailNet::new(cfg.net.clone(), 1)?;
    let params = net.flat()?;
    let b = cfg.bc.batch_size;
    let bt = SyntheticBatch::new(&cfg.net, b, cfg.contrast.horizon, |_| true, 1);
    let (tau, weight) = (cfg.contrast.temperature, cfg.contrast.weight);
    let mut g = vec![0f32; params.len()];
    let mut rows = Vec::new();
    for contrast in [false, true] {
        let events = contrast.then(|| bt.events(tau as f32, weight as f32));
        let reps = 30;
        let kernel = median_ms(
            || {
                std::hint::black_box(net.fused().train_step(
                    &params,
                    bt.frames(),
                    &bt.target,
                    events,
                    &mut g,
                ));
                Ok(())
            },
            reps,
        )?;
        let candle = median_ms(
            || {
                std::hint::black_box(candle_step(&net, &bt, contrast.then_some((tau, weight)))?);
                Ok(())
            },
            reps,
        )?;
        rows.push(serde_json::json!({
            "loss": if contrast { "bc + nce" } else { "bc" },
            "frames": b,
            "kernel_ms": kernel,
            "candle_autograd_ms": candle,
            "speedup": candle / kernel,
        }));
    }
    let report = serde_json::json!({
        "threads": rayon::current_num_threads(),
        "rows": rows,
    });
    if json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "SocialNCE minibatch of {b} frames ({} threads), median of 30:",
            rayon::current_num_threads()
        );
        for r in &rows {
            println!(
                "  {:<9} hand-written step {:>7.2} ms   candle autograd {:>7.2} ms   {:.1}×",
                r["loss"].as_str().unwrap_or(""),
                r["kernel_ms"].as_f64().unwrap_or(f64::NAN),
                r["candle_autograd_ms"].as_f64().unwrap_or(f64::NAN),
                r["speedup"].as_f64().unwrap_or(f64::NAN)
            );
        }
    }
    Ok(())
}
