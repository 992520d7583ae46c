//! `cargo xtask train --config configs/train/sarl.toml`: trains SARL (imitation from ORCA,
//! then deep V-learning), logging every unit of work (the demonstrations, each imitation
//! epoch, each reinforcement episode) to `log.csv`, checkpointing atomically, evaluating
//! periodically and drawing the curves. `--iterations` replaces the RL episode count.

use std::io::Write;
use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use baselines::{Progress, SarlConfig, SarlTrainer};
use indicatif::{ProgressBar, ProgressStyle};

use crate::run_dir::RunDir;
use crate::train::{Args, summarise};

/// The columns of `log.csv`.
pub(crate) const HEADER: &str = "unit,phase,counter,wall_s,epsilon,outcome,success,steps,return,stored,loss,memory,act_s,update_s,eval_success_rate,eval_collision_rate,eval_group_intersections_per_trial";

fn resolve(args: &Args) -> Result<(SarlConfig, crowdnav::EnvConfig)> {
    let root = crate::workspace_root();
    let path = if args.config.is_absolute() {
        args.config.clone()
    } else {
        root.join(&args.config)
    };
    let mut cfg = SarlConfig::from_toml_file(&path)?;
    if let Some(n) = args.iterations {
        cfg.rl.episodes = n;
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env = crowdnav::EnvConfig::from_toml_file(&root.join(&cfg.world.env_config))
        .with_context(|| format!("environment config of {}", path.display()))?;
    Ok((cfg, env))
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let (cfg, env) = resolve(args)?;
    let dir = RunDir::open(args)?;
    let out = dir.out.clone();
    let ckpt = dir.ckpt.clone();
    let mut trainer = if args.resume {
        let t = SarlTrainer::resume(cfg.clone(), &env, &ckpt)?;
        dir.resumed(t.units().0, HEADER)?;
        t
    } else {
        let run = serde_json::json!({
            "config_file": args.config.display().to_string(),
            "seed": cfg.seed,
            "algorithm": "sarl",
            "git_commit": crate::eval_cmd::git_commit(),
            "env_config": env,
        });
        dir.start(&cfg, run, HEADER)?;
        SarlTrainer::new(cfg.clone(), &env)?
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
    let start = Instant::now();
    let mut done_here = 0;
    let (mut recent_success, mut recent_n) = (0u64, 0u64);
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
        let mut checkpoint = trainer.finished();
        let f = |x: f64| {
            if x.is_finite() {
                format!("{x}")
            } else {
                String::new()
            }
        };
        let line = match &progress {
            Progress::Demonstrations {
                episodes,
                successes,
                collisions,
                timeouts,
                samples,
            } => {
                checkpoint = true;
                bar.set_message(format!(
                    "ORCA demonstrations: {successes} successes, {collisions} collisions, {timeouts} timeouts of {episodes}; {samples} samples"
                ));
                format!("{unit},demonstrations,{episodes},{wall:.3},,,,,,,,{samples},,,,,")
            }
            Progress::Epoch { epoch, loss } => {
                checkpoint |= trainer.imitation_done();
                // CrowdNav validates the imitation model before the first episode too.
                let eval = if trainer.imitation_done() && cfg.log.eval_every > 0 {
                    Some(summarise(&trainer.evaluate()?, cfg.log.eval_trials))
                } else {
                    None
                };
                let (es, ec, eg) = eval.map_or(
                    (String::new(), String::new(), String::new()),
                    |(a, b, c)| (f(a), f(b), f(c)),
                );
                bar.set_message(format!("imitation epoch {epoch}: loss {loss:.5}"));
                format!(
                    "{unit},imitation,{epoch},{wall:.3},,,,,,,{},,,,{es},{ec},{eg}",
                    f(*loss)
                )
            }
            Progress::Episode(ep) => {
                checkpoint |= ep.episode % cfg.log.checkpoint_every == 0;
                recent_n += 1;
                recent_success += (ep.outcome == crowdnav::Outcome::Success) as u64;
                let eval = if cfg.log.eval_every > 0 && ep.episode % cfg.log.eval_every == 0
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
                    "episode {} ε {:.2} | success {:.2} (last {recent_n}) | loss {:.5}{}",
                    ep.episode,
                    ep.epsilon,
                    recent_success as f64 / recent_n as f64,
                    ep.loss,
                    eval.map_or(String::new(), |(s, c, g)| format!(
                        " | eval success {s:.2} collision {c:.2} groups {g:.2}"
                    ))
                ));
                if recent_n >= 100 {
                    (recent_success, recent_n) = (0, 0);
                }
                let outcome = serde_json::to_value(ep.outcome)?;
                format!(
                    "{unit},rl,{},{wall:.3},{},{},{},{},{},{},{},{},{:.4},{:.4},{es},{ec},{eg}",
                    ep.episode,
                    ep.epsilon,
                    outcome.as_str().unwrap_or(""),
                    (ep.outcome == crowdnav::Outcome::Success) as u8,
                    ep.steps,
                    f(ep.ret),
                    ep.stored as u8,
                    f(ep.loss),
                    ep.memory,
                    ep.act_s,
                    ep.update_s
                )
            }
        };
        writeln!(log, "{line}").context("cannot write log.csv")?;
        bar.set_position(unit);
        if checkpoint {
            log.flush().ok();
            trainer.save_checkpoint(&ckpt)?;
            save_model(&trainer, &out, &args.config)?;
        }
    }
    bar.finish();
    log.flush().ok();
    trainer.save_checkpoint(&ckpt)?;
    save_model(&trainer, &out, &args.config)?;
    crate::curve::draw_sarl(&dir.log, &out.join("curve.png"), &cfg.name)?;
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

fn save_model(trainer: &SarlTrainer, out: &Path, config: &Path) -> Result<()> {
    let extra = serde_json::json!({
        "config_file": config.display().to_string(),
        "git_commit": crate::eval_cmd::git_commit(),
    });
    trainer.save_model(&out.join("model.safetensors"), extra)?;
    Ok(())
}
