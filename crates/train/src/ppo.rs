//! PPO for the driver (`configs/train/group_aware.toml` and the other PPO configs): one
//! unit is one iteration; greedy evaluations every `log.eval_every` iterations and at the
//! end; checkpoints every `log.checkpoint_every`.

use groupnav_files::TomlConfig as _;
use std::path::Path;
use std::time::Instant;
use trainer::Resumes as _;

use ppo::{IterationLog, TrainConfig, Trainer};

use crate::driver::{Training, Unit};
use crate::run_dir::RunDir;
use crate::{EvalColumns, Result, RunSpec, finite, rounded};

/// The PPO training config `spec` names, with its overrides, and the world it names.
pub fn resolve(spec: &RunSpec) -> Result<(TrainConfig, crowdnav::EnvConfig)> {
    let (iterations, seed) = (spec.iterations, spec.seed);
    let path = spec.resolve(&spec.config);
    let mut cfg = TrainConfig::from_toml_file(&path)?;
    if let Some(n) = iterations {
        cfg.iterations = n;
    }
    if let Some(s) = seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env = crate::env_config(spec, &cfg.world.env_config, &path)?;
    if !cfg.world.scenarios.is_empty() {
        let scenarios = spec.resolve_in_config(Path::new("configs/scenarios"));
        let configs = scenarios.parent().unwrap_or(Path::new("configs"));
        cfg.read_scenarios(configs, &path)?;
    }
    Ok((cfg, env))
}

/// One row of a PPO run's `log.csv`.
#[derive(Debug, Default, serde::Serialize)]
pub(crate) struct PpoRow {
    iteration: u64,
    env_steps: u64,
    wall_s: f64,
    env_steps_per_s: f64,
    learning_rate: Option<f64>,
    clip: Option<f64>,
    episodes: u64,
    mean_return: Option<f64>,
    success_rate: Option<f64>,
    collision_rate: Option<f64>,
    timeout_rate: Option<f64>,
    /// The update's statistics, one column each (`ppo::UpdateStats`'s fields).
    update: ppo::UpdateStats,
    sim_s: f64,
    rollout_s: f64,
    update_s: f64,
    /// The evaluation's three columns (`EvalColumns`), last.
    eval: EvalColumns,
}

impl PpoRow {
    fn new(it: &IterationLog, wall: f64, rate: f64, eval: EvalColumns) -> Self {
        Self {
            iteration: it.iteration,
            env_steps: it.env_steps,
            wall_s: rounded(wall, 3),
            env_steps_per_s: rounded(rate, 1),
            learning_rate: finite(it.learning_rate),
            clip: finite(it.clip),
            episodes: it.episodes,
            mean_return: finite(it.mean_return),
            success_rate: finite(it.success_rate),
            collision_rate: finite(it.collision_rate),
            timeout_rate: finite(it.timeout_rate),
            update: it.update,
            sim_s: rounded(it.sim_s, 4),
            rollout_s: rounded(it.rollout_s, 4),
            update_s: rounded(it.update_s, 4),
            eval,
        }
    }
}

/// A PPO run.
pub(crate) struct PpoRun {
    trainer: Trainer,
    /// The iteration this invocation started at (for the step rate).
    first: u64,
}

impl PpoRun {
    /// A new run, or with `resume` the one in the run folder; the config is read before
    /// the folder is made.
    pub(crate) fn open(spec: &RunSpec) -> Result<(Self, RunDir)> {
        let (cfg, env) = resolve(spec)?;
        let dir = RunDir::open(spec)?;
        let trainer = if spec.resume {
            let t = Trainer::resume(cfg, &env, &dir.ckpt)?;
            dir.resumed::<PpoRow>(t.iteration())?;
            t
        } else {
            let mut more = serde_json::json!({ "iterations": cfg.iterations });
            if let Some(from) = &spec.fork {
                more["forked_from"] = serde_json::json!(spec.resolve(from).display().to_string());
            }
            let run = crate::run_json(spec, cfg.seed, "ppo", &env, more);
            dir.start::<PpoRow>(&cfg, run)?;
            match &spec.fork {
                Some(from) => Trainer::fork(cfg, &env, &spec.resolve(from))?,
                None => Trainer::new(cfg, &env)?,
            }
        };
        let first = trainer.iteration();
        Ok((Self { trainer, first }, dir))
    }
}

impl Training for PpoRun {
    type Row = PpoRow;

    fn units(&self) -> (u64, u64) {
        (self.trainer.iteration(), self.trainer.config().iterations)
    }

    fn advance(&mut self, started: Instant) -> Result<Unit<PpoRow>> {
        let it = self.trainer.iterate()?;
        let cfg = self.trainer.config();
        let wall = started.elapsed().as_secs_f64();
        let steps = (it.iteration - self.first) * (cfg.ppo.n_envs * cfg.ppo.n_steps) as u64;
        let rate = steps as f64 / wall;
        let due = cfg.log.eval_every > 0 && it.iteration % cfg.log.eval_every == 0;
        let eval = if due || self.trainer.finished() {
            EvalColumns::of(&self.trainer.evaluate()?, cfg.log.eval_trials)
        } else {
            EvalColumns::default()
        };
        let message = format!(
            "{rate:.0} steps/s | return {:.3} | success {:.2} | collision {:.2}{}",
            it.mean_return,
            it.success_rate,
            it.collision_rate,
            eval.message()
        );
        Ok(Unit {
            checkpoint: it.iteration % cfg.log.checkpoint_every == 0,
            row: PpoRow::new(&it, wall, rate, eval),
            message,
        })
    }

    fn saves(&self) -> &dyn trainer::Saves {
        &self.trainer
    }

    fn model_extra(&self) -> serde_json::Value {
        serde_json::json!({
            "train_config": self.trainer.config(),
            "iteration": self.trainer.iteration(),
        })
    }

    fn draw_curve(&self, log: &Path, png: &Path) -> Result<()> {
        Ok(groupnav_viz::curve::draw(
            log,
            png,
            &self.trainer.config().name,
        )?)
    }
}
