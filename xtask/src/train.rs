//! `cargo xtask train [--config configs/train/NAME.toml] [--iterations N] [--seed S]
//! [--out runs/NAME] [--resume]`: trains a policy with PPO, logging every iteration to
//! `log.csv`, checkpointing atomically, evaluating periodically, and drawing the curves.
//! With no arguments it trains the shipped group-aware policy.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use indicatif::{ProgressBar, ProgressStyle};
use ppo::{IterationLog, TrainConfig, Trainer};

use crate::eval_cmd::write_atomic;
use crate::run_dir::RunDir;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Training config.
    #[arg(long, default_value = "configs/train/group_aware.toml")]
    pub(crate) config: PathBuf,
    /// Iterations (replaces the config's; the learning-rate schedule follows it).
    #[arg(long)]
    pub(crate) iterations: Option<u64>,
    /// Master seed (replaces the config's).
    #[arg(long)]
    pub(crate) seed: Option<u64>,
    /// Output folder (default: runs/<config file name>).
    #[arg(long)]
    pub(crate) out: Option<PathBuf>,
    /// Continue the run in --out from its checkpoint.
    #[arg(long)]
    pub(crate) resume: bool,
    /// Stop after this many iterations of this invocation (the run stays resumable).
    #[arg(long)]
    pub(crate) stop_after: Option<u64>,
}

/// The columns of `log.csv`.
const HEADER: &str = "iteration,env_steps,wall_s,env_steps_per_s,learning_rate,clip,episodes,mean_return,success_rate,collision_rate,timeout_rate,policy_loss,value_loss,entropy,approx_kl,clip_fraction,grad_norm,sim_s,rollout_s,update_s,eval_success_rate,eval_collision_rate,eval_group_intersections_per_trial";

/// Reads a training config and applies the command line's overrides.
pub(crate) fn resolve(
    path: &Path,
    iterations: Option<u64>,
    seed: Option<u64>,
) -> Result<(TrainConfig, crowdnav::EnvConfig)> {
    let root = crate::workspace_root();
    let path = if path.is_absolute() {
        path.to_path_buf()
    } else {
        root.join(path)
    };
    let mut cfg = TrainConfig::from_toml_file(&path)?;
    if let Some(n) = iterations {
        cfg.iterations = n;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env_path = root.join(&cfg.world.env_config);
    let env = crowdnav::EnvConfig::from_toml_file(&env_path)
        .with_context(|| format!("environment config of {}", path.display()))?;
    Ok((cfg, env))
}

/// The `algorithm` a training config names (`ppo` when it names none).
pub(crate) fn algorithm(path: &Path) -> Result<String> {
    let root = crate::workspace_root();
    let path = if path.is_absolute() {
        path.to_path_buf()
    } else {
        root.join(path)
    };
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read training config {}", path.display()))?;
    let value: toml::Table =
        toml::from_str(&text).with_context(|| format!("training config {}", path.display()))?;
    Ok(match value.get("algorithm") {
        None => "ppo".into(),
        Some(toml::Value::String(s)) => s.clone(),
        Some(other) => bail!(
            "training config {}: `algorithm` = {other} must be a string (ppo, sarl, socialnce)",
            path.display()
        ),
    })
}

pub(crate) fn run(args: &Args) -> Result<()> {
    match algorithm(&args.config)?.as_str() {
        "ppo" => {}
        "sarl" => return crate::train_sarl::run(args),
        "socialnce" => return crate::train_snce::run(args),
        other => bail!(
            "training config {}: unknown algorithm {other:?} (ppo, sarl, socialnce)",
            args.config.display()
        ),
    }
    let (cfg, env) = resolve(&args.config, args.iterations, args.seed)?;
    let dir = RunDir::open(args)?;
    let out = dir.out.clone();
    let ckpt = dir.ckpt.clone();
    let mut trainer = if args.resume {
        let t = Trainer::resume(cfg.clone(), &env, &ckpt)?;
        dir.resumed(t.iteration(), HEADER)?;
        t
    } else {
        let run = serde_json::json!({
            "config_file": args.config.display().to_string(),
            "seed": cfg.seed,
            "iterations": cfg.iterations,
            "git_commit": crate::eval_cmd::git_commit(),
            "env_config": env,
        });
        dir.start(&cfg, run, HEADER)?;
        Trainer::new(cfg.clone(), &env)?
    };
    let mut log = dir.append_log()?;
    let bar = ProgressBar::new(cfg.iterations);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} it {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar.set_position(trainer.iteration());
    let start = Instant::now();
    let first = trainer.iteration();
    let mut done_here = 0;
    while !trainer.finished() {
        if args.stop_after.is_some_and(|n| done_here >= n) {
            break;
        }
        let it = match trainer.iterate() {
            Ok(it) => it,
            Err(e) => {
                bar.abandon();
                return Err(e).context(format!(
                    "training stopped; the last checkpoint in {} is kept (resume with --resume)",
                    out.display()
                ));
            }
        };
        done_here += 1;
        let wall = start.elapsed().as_secs_f64();
        let rate = (it.iteration - first) as f64 * (cfg.ppo.n_envs * cfg.ppo.n_steps) as f64 / wall;
        let eval = if cfg.log.eval_every > 0 && it.iteration % cfg.log.eval_every == 0
            || trainer.finished()
        {
            Some(summarise(&trainer.evaluate()?, cfg.log.eval_trials))
        } else {
            None
        };
        writeln!(log, "{}", row(&it, wall, rate, eval)).context("cannot write log.csv")?;
        bar.set_position(it.iteration);
        bar.set_message(format!(
            "{rate:.0} steps/s | return {:.3} | success {:.2} | collision {:.2}{}",
            it.mean_return,
            it.success_rate,
            it.collision_rate,
            eval.map_or(String::new(), |(s, c, g)| format!(
                " | eval success {s:.2} collision {c:.2} groups {g:.2}"
            ))
        ));
        if it.iteration % cfg.log.checkpoint_every == 0 || trainer.finished() {
            log.flush().ok();
            trainer.save_checkpoint(&ckpt)?;
            save_model(&trainer, &out, &args.config)?;
        }
    }
    bar.finish();
    log.flush().ok();
    trainer.save_checkpoint(&ckpt)?;
    save_model(&trainer, &out, &args.config)?;
    crate::curve::draw(&dir.log, &out.join("curve.png"), &cfg.name)?;
    eprintln!(
        "{} after {} iterations: {}/model.safetensors, log.csv, curve.png ({:.0} s here)",
        if trainer.finished() {
            "done"
        } else {
            "stopped"
        },
        trainer.iteration(),
        out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

fn save_model(trainer: &Trainer, out: &Path, config: &Path) -> Result<()> {
    let extra = serde_json::json!({
        "train_config": trainer.config(),
        "config_file": config.display().to_string(),
        "iteration": trainer.iteration(),
        "git_commit": crate::eval_cmd::git_commit(),
    });
    trainer.save_model(&out.join("model.safetensors"), extra)?;
    Ok(())
}

/// Success rate, collision rate and group intersections per trial over the settings.
pub(crate) fn summarise(rows: &[(String, f64, f64, f64)], trials: u64) -> (f64, f64, f64) {
    let n = (rows.len() as u64 * trials).max(1) as f64;
    let sum = |f: fn(&(String, f64, f64, f64)) -> f64| rows.iter().map(f).sum::<f64>() / n;
    (sum(|r| r.1), sum(|r| r.2), sum(|r| r.3))
}

fn row(it: &IterationLog, wall: f64, rate: f64, eval: Option<(f64, f64, f64)>) -> String {
    let f = |x: f64| {
        if x.is_finite() {
            format!("{x}")
        } else {
            String::new()
        }
    };
    let (es, ec, eg) = eval.map_or(
        (String::new(), String::new(), String::new()),
        |(a, b, c)| (f(a), f(b), f(c)),
    );
    [
        it.iteration.to_string(),
        it.env_steps.to_string(),
        format!("{wall:.3}"),
        format!("{rate:.1}"),
        f(it.learning_rate),
        f(it.clip),
        it.episodes.to_string(),
        f(it.mean_return),
        f(it.success_rate),
        f(it.collision_rate),
        f(it.timeout_rate),
        f(it.policy_loss),
        f(it.value_loss),
        f(it.entropy),
        f(it.approx_kl),
        f(it.clip_fraction),
        f(it.grad_norm),
        format!("{:.4}", it.sim_s),
        format!("{:.4}", it.rollout_s),
        format!("{:.4}", it.update_s),
        es,
        ec,
        eg,
    ]
    .join(",")
}

/// Drops the rows after `iteration` (written after the checkpoint a run resumes from).
pub(crate) fn truncate_log_to(path: &Path, iteration: u64, header: &str) -> Result<()> {
    let text = std::fs::read_to_string(path).unwrap_or_else(|_| format!("{header}\n"));
    let mut kept = String::new();
    for (k, line) in text.lines().enumerate() {
        let keep = k == 0
            || line
                .split(',')
                .next()
                .and_then(|x| x.parse::<u64>().ok())
                .is_some_and(|i| i <= iteration);
        if keep {
            kept.push_str(line);
            kept.push('\n');
        }
    }
    write_atomic(path, kept.as_bytes())
}
