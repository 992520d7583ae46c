//! `cargo xtask train --config configs/train/socialnce[_nocl].toml`: collects demonstrations
//! from the trained SARL expert, then trains the SAIL student epoch by epoch (behaviour
//! cloning, plus the Social-NCE loss when its weight is not 0), logging every unit to
//! `log.csv`, checkpointing atomically after each, evaluating periodically, and drawing the
//! curves.
//! `--iterations` replaces the epoch count.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use baselines::{SnceConfig, SnceProgress, SnceTrainer};
use indicatif::{ProgressBar, ProgressStyle};

use crate::run_dir::RunDir;
use crate::train::{Args, summarise};

/// The columns of `log.csv`.
pub(crate) const HEADER: &str = "unit,phase,counter,wall_s,learning_rate,loss,bc_loss,nce_loss,validation_loss,frames,eval_success_rate,eval_collision_rate,eval_group_intersections_per_trial";

fn resolve(args: &Args) -> Result<(SnceConfig, crowdnav::EnvConfig)> {
    let root = crate::workspace_root();
    let path = if args.config.is_absolute() {
        args.config.clone()
    } else {
        root.join(&args.config)
    };
    let mut cfg = SnceConfig::from_toml_file(&path)?;
    if let Some(n) = args.iterations {
        cfg.bc.epochs = n;
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env = crowdnav::EnvConfig::from_toml_file(&root.join(&cfg.world.env_config))
        .with_context(|| format!("environment config of {}", path.display()))?;
    Ok((cfg, env))
}

/// The SARL expert the config names, with the rule it acts by.
fn expert(cfg: &SnceConfig) -> Result<(policy::Network, eval::LookaheadRule)> {
    let path = crate::workspace_root().join(&cfg.data.expert);
    let (net, info) = policy::file::load(&path).context(
        "data.expert (train SARL first: cargo xtask train --config configs/train/sarl.toml)",
    )?;
    let rule = eval::LookaheadRule::from_metadata(&info.extra).map_err(|why| {
        anyhow::anyhow!(
            "data.expert {}: model `{}`: {why}",
            path.display(),
            info.name
        )
    })?;
    Ok((net, rule))
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let (cfg, env) = resolve(args)?;
    let dir = RunDir::open(args)?;
    let out = dir.out.clone();
    let ckpt = dir.ckpt.clone();
    let mut trainer = if args.resume {
        let t = SnceTrainer::resume(cfg.clone(), &env, Some(expert(&cfg)?), &ckpt)?;
        dir.resumed(t.units().0, HEADER)?;
        t
    } else {
        let expert = expert(&cfg)?;
        let run = serde_json::json!({
            "config_file": args.config.display().to_string(),
            "seed": cfg.seed,
            "algorithm": "socialnce",
            "expert": cfg.data.expert.display().to_string(),
            "git_commit": crate::eval_cmd::git_commit(),
            "env_config": env,
        });
        dir.start(&cfg, run, HEADER)?;
        SnceTrainer::new(cfg.clone(), &env, Some(expert))?
    };
    let mut log = dir.append_log()?;
    let (done, total) = trainer.units();
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_position(done);
    if done == 0 {
        bar.set_message(format!(
            "collecting {} demonstration episodes from the expert",
            cfg.data.episodes
        ));
    }
    let start = Instant::now();
    let mut done_here = 0;
    while !trainer.finished() {
        if args.stop_after.is_some_and(|n| done_here >= n) {
            break;
        }
        let progress = trainer.advance().map_err(|e| {
            bar.abandon();
            anyhow::Error::from(e).context(format!(
                "training stopped; the last checkpoint in {} is kept (resume with --resume)",
                out.display()
            ))
        })?;
        done_here += 1;
        let unit = trainer.units().0;
        let wall = start.elapsed().as_secs_f64();
        let f = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                String::new()
            }
        };
        let line = match &progress {
            SnceProgress::Demonstrations {
                frames,
                train,
                validation,
                contrastive,
            } => {
                bar.set_message(format!(
                    "{frames} frames: {train} for training ({contrastive} with a full horizon), {validation} for validation"
                ));
                format!(
                    "{unit},demonstrations,{},{wall:.3},,,,,,{frames},,,",
                    cfg.data.episodes
                )
            }
            SnceProgress::Epoch(ep) => {
                let eval = if cfg.log.eval_every > 0 && ep.epoch % cfg.log.eval_every == 0
                    || trainer.finished()
                {
                    Some(summarise(&trainer.evaluate()?, cfg.log.eval_trials))
                } else {
                    None
                };
                let (es, ec, eg) = eval.map_or(
                    (String::new(), String::new(), String::new()),
                    |(a, b, c)| (f(a), f(b), f(c)),
                );
                bar.set_message(format!(
                    "epoch {} lr {:.1e} | loss {:.5} (bc {:.5}, nce {:.4}){}",
                    ep.epoch,
                    ep.learning_rate,
                    ep.loss,
                    ep.bc_loss,
                    ep.nce_loss,
                    eval.map_or(String::new(), |(s, c, g)| format!(
                        " | eval success {s:.2} collision {c:.2} groups {g:.2}"
                    ))
                ));
                format!(
                    "{unit},bc,{},{wall:.3},{},{},{},{},{},,{es},{ec},{eg}",
                    ep.epoch,
                    ep.learning_rate,
                    f(ep.loss),
                    f(ep.bc_loss),
                    f(ep.nce_loss),
                    f(ep.validation_loss)
                )
            }
        };
        writeln!(log, "{line}").context("cannot write log.csv")?;
        bar.set_position(unit);
        log.flush().ok();
        trainer.save_checkpoint(&ckpt)?;
        save_model(&trainer, &out, &args.config)?;
    }
    bar.finish();
    log.flush().ok();
    trainer.save_checkpoint(&ckpt)?;
    save_model(&trainer, &out, &args.config)?;
    crate::curve::draw_snce(&dir.log, &out.join("curve.png"), &cfg.name)?;
    eprintln!(
        "{} at unit {}: {}/model.safetensors, log.csv, curve.png ({:.0} s here)",
        if trainer.finished() {
            "done"
        } else {
            "stopped"
        },
        trainer.units().0,
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn save_model(trainer: &SnceTrainer, out: &Path, config: &Path) -> Result<()> {
    let extra = serde_json::json!({
        "config_file": config.display().to_string(),
        "git_commit": crate::eval_cmd::git_commit(),
    });
    trainer.save_model(&out.join("model.safetensors"), extra)?;
    Ok(())
}
