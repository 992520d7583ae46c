//! SocialNCE for the driver (`configs/train/socialnce[_nocl].toml`): the units are the
//! demonstrations collected from the trained SARL expert, then each epoch of the SAIL
//! student (behaviour cloning, plus the Social-NCE loss when its weight is not 0);
//! `--iterations` replaces the epoch count. Every unit is checkpointed.

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use baselines::{SnceConfig, SnceProgress, SnceTrainer};

use crate::train::driver::{Training, Unit};
use crate::train::run_dir::RunDir;
use crate::train::{Args, EvalColumns, finite, rounded};

fn resolve(args: &Args) -> Result<(SnceConfig, crowdnav::EnvConfig)> {
    let path = crate::train::in_workspace(&args.config);
    let mut cfg = SnceConfig::from_toml_file(&path)?;
    if let Some(n) = args.iterations {
        cfg.bc.epochs = n;
    }
    if let Some(s) = args.seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env = crate::train::env_config(&cfg.world.env_config, &path)?;
    Ok((cfg, env))
}

/// The SARL expert the config names, with the rule it acts by.
fn expert(cfg: &SnceConfig) -> Result<(policy::AttentionNet, eval::LookaheadRule)> {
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

/// One row of a SocialNCE run's `log.csv`; `phase` is `demonstrations` or `bc`.
#[derive(Debug, Default, serde::Serialize)]
pub(crate) struct SnceRow {
    unit: u64,
    phase: &'static str,
    /// Demonstration episodes, or the epoch.
    counter: u64,
    wall_s: f64,
    learning_rate: Option<f64>,
    loss: Option<f64>,
    bc_loss: Option<f64>,
    nce_loss: Option<f64>,
    validation_loss: Option<f64>,
    frames: Option<usize>,
    eval_success_rate: Option<f64>,
    eval_collision_rate: Option<f64>,
    eval_group_intersections_per_trial: Option<f64>,
}

/// A SocialNCE run.
pub(crate) struct SnceRun {
    trainer: SnceTrainer,
}

impl SnceRun {
    /// A new run in `dir`, or the one it holds with `--resume`.
    pub(crate) fn open(args: &Args, dir: &RunDir) -> Result<Self> {
        let (cfg, env) = resolve(args)?;
        let expert = expert(&cfg)?;
        let trainer = if args.resume {
            let t = SnceTrainer::resume(cfg, &env, Some(expert), &dir.ckpt)?;
            dir.resumed::<SnceRow>(t.units().0)?;
            t
        } else {
            let more = serde_json::json!({ "expert": cfg.data.expert.display().to_string() });
            let run = crate::train::run_json(args, cfg.seed, "socialnce", &env, more);
            dir.start::<SnceRow>(&cfg, run)?;
            eprintln!(
                "collecting {} demonstration episodes from the expert",
                cfg.data.episodes
            );
            SnceTrainer::new(cfg, &env, Some(expert))?
        };
        Ok(Self { trainer })
    }
}

impl Training for SnceRun {
    type Row = SnceRow;

    fn units(&self) -> (u64, u64) {
        self.trainer.units()
    }

    fn advance(&mut self, started: Instant) -> Result<Unit<SnceRow>> {
        let progress = self.trainer.advance()?;
        let unit = self.trainer.units().0;
        let wall_s = rounded(started.elapsed().as_secs_f64(), 3);
        let cfg = self.trainer.config();
        let (row, message) = match progress {
            SnceProgress::Demonstrations {
                frames,
                train,
                validation,
                contrastive,
            } => (
                SnceRow {
                    unit,
                    phase: "demonstrations",
                    counter: cfg.data.episodes,
                    wall_s,
                    frames: Some(frames),
                    ..SnceRow::default()
                },
                format!(
                    "{frames} frames: {train} for training ({contrastive} with a full horizon), {validation} for validation"
                ),
            ),
            SnceProgress::Epoch(ep) => {
                let due = cfg.log.eval_every > 0 && ep.epoch % cfg.log.eval_every == 0;
                let eval = if due || self.trainer.finished() {
                    EvalColumns::of(&self.trainer.evaluate()?, cfg.log.eval_trials)
                } else {
                    EvalColumns::default()
                };
                let message = format!(
                    "epoch {} lr {:.1e} | loss {:.5} (bc {:.5}, nce {:.4}){}",
                    ep.epoch,
                    ep.learning_rate,
                    ep.loss,
                    ep.bc_loss,
                    ep.nce_loss,
                    eval.message()
                );
                let row = SnceRow {
                    unit,
                    phase: "bc",
                    counter: ep.epoch,
                    wall_s,
                    learning_rate: finite(ep.learning_rate),
                    loss: finite(ep.loss),
                    bc_loss: finite(ep.bc_loss),
                    nce_loss: finite(ep.nce_loss),
                    validation_loss: finite(ep.validation_loss),
                    frames: None,
                    eval_success_rate: eval.eval_success_rate,
                    eval_collision_rate: eval.eval_collision_rate,
                    eval_group_intersections_per_trial: eval.eval_group_intersections_per_trial,
                };
                (row, message)
            }
        };
        Ok(Unit {
            row,
            checkpoint: true,
            message,
        })
    }

    fn save_checkpoint(&self, path: &Path) -> Result<()> {
        Ok(self.trainer.save_checkpoint(path)?)
    }

    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()> {
        Ok(self.trainer.save_model(path, extra)?)
    }

    fn draw_curve(&self, log: &Path, png: &Path) -> Result<()> {
        crate::figures::curve::draw_snce(log, png, &self.trainer.config().name)
    }
}
