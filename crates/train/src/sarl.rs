//! SARL for the driver (`configs/train/sarl.toml`): the units are the ORCA demonstrations,
//! each imitation epoch and each reinforcement episode; `--iterations` replaces the RL
//! episode count. The imitation model is evaluated before the first episode (as CrowdNav
//! validates it), then every `log.eval_every` episodes and at the end.

use groupnav_files::TomlConfig as _;
use std::path::Path;
use std::time::Instant;
use trainer::Resumes as _;

use baselines::{Progress, SarlConfig, SarlTrainer};

use crate::driver::{Training, Unit};
use crate::run_dir::RunDir;
use crate::{EvalColumns, Result, RunSpec, finite, rounded};

/// The SARL config `spec` names (its length and seed replaced as the spec says, checked)
/// and the world it trains in.
pub fn resolve_sarl(spec: &RunSpec) -> Result<(SarlConfig, crowdnav::EnvConfig)> {
    let path = spec.resolve(&spec.config);
    let mut cfg = SarlConfig::from_toml_file(&path)?;
    if let Some(n) = spec.iterations {
        cfg.rl.episodes = n;
    }
    if let Some(s) = spec.seed {
        cfg.seed = s;
    }
    cfg.validate(&path)?;
    let env = crate::env_config(spec, &cfg.world.env_config, &path)?;
    Ok((cfg, env))
}

/// One row of a SARL run's `log.csv`; `phase` is `demonstrations`, `imitation` or `rl`.
#[derive(Debug, Default, serde::Serialize)]
pub(crate) struct SarlRow {
    unit: u64,
    phase: &'static str,
    /// Demonstration episodes, the imitation epoch or the RL episode.
    counter: u64,
    wall_s: f64,
    epsilon: Option<f64>,
    outcome: Option<String>,
    success: Option<u8>,
    steps: Option<u64>,
    #[serde(rename = "return")]
    ret: Option<f64>,
    stored: Option<u8>,
    loss: Option<f64>,
    /// Items in the memory (the demonstrations' samples on their row).
    memory: Option<usize>,
    act_s: Option<f64>,
    update_s: Option<f64>,
    /// The evaluation's three columns (`EvalColumns`), last.
    eval: EvalColumns,
}

impl SarlRow {
    fn with_eval(mut self, e: EvalColumns) -> Self {
        self.eval = e;
        self
    }
}

/// A SARL run.
pub(crate) struct SarlRun {
    trainer: SarlTrainer,
    /// Successes and episodes since the progress bar's share was last reset (every 100).
    recent: (u64, u64),
}

impl SarlRun {
    /// A new run, or with `resume` the one in the run folder; the config is read before
    /// the folder is made.
    pub(crate) fn open(spec: &RunSpec) -> Result<(Self, RunDir)> {
        let (cfg, env) = resolve_sarl(spec)?;
        let dir = RunDir::open(spec)?;
        let trainer = if spec.resume {
            let t = SarlTrainer::resume(cfg, &env, &dir.ckpt)?;
            dir.resumed::<SarlRow>(t.units().0)?;
            t
        } else {
            let run = crate::run_json(spec, cfg.seed, "sarl", &env, serde_json::json!({}));
            dir.start::<SarlRow>(&cfg, run)?;
            SarlTrainer::new(cfg, &env)?
        };
        let run = Self {
            trainer,
            recent: (0, 0),
        };
        Ok((run, dir))
    }

    fn evaluate(&self) -> Result<EvalColumns> {
        let trials = self.trainer.config().log.eval_trials;
        Ok(EvalColumns::of(&self.trainer.evaluate()?, trials))
    }
}

impl Training for SarlRun {
    type Row = SarlRow;

    fn units(&self) -> (u64, u64) {
        self.trainer.units()
    }

    fn advance(&mut self, started: Instant) -> Result<Unit<SarlRow>> {
        let progress = self.trainer.advance()?;
        let unit = self.trainer.units().0;
        let wall_s = rounded(started.elapsed().as_secs_f64(), 3);
        let log = self.trainer.config().log.clone();
        let row = |phase, counter| SarlRow {
            unit,
            phase,
            counter,
            wall_s,
            ..SarlRow::default()
        };
        Ok(match progress {
            Progress::Demonstrations {
                episodes,
                successes,
                collisions,
                timeouts,
                samples,
            } => Unit {
                row: SarlRow {
                    memory: Some(samples),
                    ..row("demonstrations", episodes)
                },
                checkpoint: true,
                message: format!(
                    "ORCA demonstrations: {successes} successes, {collisions} collisions, {timeouts} timeouts of {episodes}; {samples} samples"
                ),
            },
            Progress::Epoch { epoch, loss } => {
                let last = self.trainer.imitation_done();
                let eval = if last && log.eval_every > 0 {
                    self.evaluate()?
                } else {
                    EvalColumns::default()
                };
                Unit {
                    row: SarlRow {
                        loss: finite(loss),
                        ..row("imitation", epoch)
                    }
                    .with_eval(eval),
                    checkpoint: last,
                    message: format!("imitation epoch {epoch}: loss {loss:.5}"),
                }
            }
            Progress::Episode(ep) => {
                let success = ep.outcome == crowdnav::Outcome::Success;
                self.recent.0 += success as u64;
                self.recent.1 += 1;
                let due = log.eval_every > 0 && ep.episode % log.eval_every == 0;
                let eval = if due || self.trainer.finished() {
                    self.evaluate()?
                } else {
                    EvalColumns::default()
                };
                let (wins, n) = self.recent;
                let message = format!(
                    "episode {} ε {:.2} | success {:.2} (last {n}) | loss {:.5}{}",
                    ep.episode,
                    ep.epsilon,
                    wins as f64 / n as f64,
                    ep.loss,
                    eval.message()
                );
                if n >= 100 {
                    self.recent = (0, 0);
                }
                let outcome = serde_json::to_value(ep.outcome).ok();
                Unit {
                    row: SarlRow {
                        epsilon: Some(ep.epsilon),
                        outcome: outcome.and_then(|o| o.as_str().map(str::to_owned)),
                        success: Some(success as u8),
                        steps: Some(ep.steps),
                        ret: finite(ep.ret),
                        stored: Some(ep.stored as u8),
                        loss: finite(ep.loss),
                        memory: Some(ep.memory),
                        act_s: Some(rounded(ep.act_s, 4)),
                        update_s: Some(rounded(ep.update_s, 4)),
                        ..row("rl", ep.episode)
                    }
                    .with_eval(eval),
                    checkpoint: ep.episode % log.checkpoint_every == 0,
                    message,
                }
            }
        })
    }

    fn saves(&self) -> &dyn trainer::Saves {
        &self.trainer
    }

    fn draw_curve(&self, log: &Path, png: &Path) -> Result<()> {
        Ok(groupnav_viz::curve::draw_sarl(
            log,
            png,
            &self.trainer.config().name,
        )?)
    }
}
