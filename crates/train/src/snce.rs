//! SocialNCE for the driver (`configs/train/socialnce[_nocl].toml`): the units are the
//! demonstrations collected from the trained SARL expert, then each epoch of the SAIL
//! student (behaviour cloning, plus the Social-NCE loss when its weight is not 0);
//! `--iterations` replaces the epoch count. Every unit is checkpointed.

use groupnav_files::TomlConfig as _;
use std::path::Path;
use std::time::Instant;

use baselines::{SnceConfig, SnceProgress, SnceTrainer};

use crate::driver::{Training, Unit};
use crate::run_dir::RunDir;
use crate::{EvalColumns, Result, RunSpec, finite, rounded};

pub(crate) fn resolve(spec: &RunSpec) -> Result<(SnceConfig, crowdnav::EnvConfig)> {
    let path = spec.resolve(&spec.config);
    let mut cfg = SnceConfig::from_toml_file(&path)?;
    if let Some(n) = spec.iterations {
        cfg.bc.epochs = n;
    }
    if let Some(s) = spec.seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env = crate::env_config(spec, &cfg.world.env_config, &path)?;
    Ok((cfg, env))
}

/// Checks the config and its expert.
pub(crate) fn check(spec: &RunSpec) -> Result<()> {
    let (cfg, _) = resolve(spec)?;
    expert(spec, &cfg).map(|_| ())
}

/// The expert's model file: `spec.expert`, else the config's `data.expert`.
fn expert_path(spec: &RunSpec, cfg: &SnceConfig) -> std::path::PathBuf {
    spec.expert.as_ref().map_or_else(
        || spec.resolve_in_config(&cfg.data.expert),
        |p| spec.resolve(p),
    )
}

/// The SARL expert the config names (or `spec.expert`), with the rule it acts by.
fn expert(spec: &RunSpec, cfg: &SnceConfig) -> Result<(policy::AttentionNet, eval::LookaheadRule)> {
    let path = expert_path(spec, cfg);
    let bad = |message: String| crate::error::config(spec.config.clone(), message);
    let (net, info) = policy::file::load(&path).map_err(|e| {
        bad(format!(
            "data.expert: {e} (train SARL first: cargo xtask train --config configs/train/sarl.toml)"
        ))
    })?;
    let rule = eval::LookaheadRule::from_metadata(&info.extra).map_err(|why| {
        bad(format!(
            "data.expert {}: model `{}`: {why}",
            path.display(),
            info.name
        ))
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
    /// The evaluation's three columns (`EvalColumns`), last.
    eval: EvalColumns,
}

/// A SocialNCE run.
pub(crate) struct SnceRun {
    trainer: SnceTrainer,
}

impl SnceRun {
    /// A new run, or with `resume` the one in the run folder; the config is read before
    /// the folder is made.
    pub(crate) fn open(spec: &RunSpec) -> Result<(Self, RunDir)> {
        let (cfg, env) = resolve(spec)?;
        let expert = expert(spec, &cfg)?;
        let dir = RunDir::open(spec)?;
        let trainer = if spec.resume {
            let t = SnceTrainer::resume(cfg, &env, Some(expert), &dir.ckpt)?;
            dir.resumed::<SnceRow>(t.units().0)?;
            t
        } else {
            let mut more =
                serde_json::json!({ "expert": expert_path(spec, &cfg).display().to_string() });
            if let Some(from) = &spec.demonstrations {
                more["demonstrations_from"] = from.display().to_string().into();
            }
            let mut t = SnceTrainer::new(cfg.clone(), &env, Some(expert))?;
            if let Some(from) = &spec.demonstrations {
                let from = spec.resolve(from);
                t.take_demonstrations(&trainer::checkpoint::read(&from)?, &from)?;
            }
            let run = crate::run_json(spec, cfg.seed, "socialnce", &env, more);
            dir.start::<SnceRow>(&cfg, run)?;
            t
        };
        Ok((Self { trainer }, dir))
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
                    eval,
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

    fn saves(&self) -> &dyn trainer::Saves {
        &self.trainer
    }

    fn draw_curve(&self, log: &Path, png: &Path) -> Result<()> {
        Ok(groupnav_viz::curve::draw_snce(
            log,
            png,
            &self.trainer.config().name,
        )?)
    }
}
