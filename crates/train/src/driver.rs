//! The one training loop: a trainer is advanced one unit of work at a time (a PPO
//! iteration, a SARL episode, a SocialNCE epoch), each unit's row is appended to
//! `log.csv`, checkpoints and the model are written atomically when the trainer asks, and
//! the curves are drawn at the end. Each trainer implements [`Training`].

use std::path::Path;
use std::time::Instant;

use serde::Serialize;

use crate::run_dir::{Log, RunDir};
use crate::{Error, Observer, Outcome, Result, RunSpec};

/// What one unit of work gave.
pub(crate) struct Unit<Row> {
    /// Its row of `log.csv`.
    pub(crate) row: Row,
    /// Write a checkpoint and the model now.
    pub(crate) checkpoint: bool,
    /// A one-line summary (the progress bar's message).
    pub(crate) message: String,
}

/// A trainer the driver can run.
pub(crate) trait Training {
    /// One row of `log.csv` (its field names are the header).
    type Row: Serialize + Default;

    /// Units of work done and in all.
    fn units(&self) -> (u64, u64);

    /// Whether every unit is done.
    fn finished(&self) -> bool {
        let (done, total) = self.units();
        done >= total
    }

    /// Runs the next unit of work; `started` is when this invocation started (the log's
    /// wall-clock column is measured from it).
    fn advance(&mut self, started: Instant) -> Result<Unit<Self::Row>>;

    /// The trainer's files (checkpoint and model).
    fn saves(&self) -> &dyn trainer::Saves;

    /// What the model's metadata carries beyond the config file and the commit.
    fn model_extra(&self) -> serde_json::Value {
        serde_json::json!({})
    }

    /// Draws the curves of the log at `log` into `png`.
    fn draw_curve(&self, log: &Path, png: &Path) -> Result<()>;
}

/// Runs `trainer` in `dir` until it is finished, `spec.stop_after` units are done or the
/// observer asks it to stop.
pub(crate) fn drive<T: Training>(
    mut trainer: T,
    dir: &RunDir,
    spec: &RunSpec,
    observer: &mut dyn Observer,
) -> Result<Outcome> {
    let mut log = dir.append_log()?;
    let (done, total) = trainer.units();
    observer.start(done, total);
    let start = Instant::now();
    let mut done_here = 0;
    while !trainer.finished() && spec.stop_after.is_none_or(|n| done_here < n) {
        let unit = trainer.advance(start).map_err(|e| {
            observer.abandon();
            Error::Stopped {
                out: dir.out.clone(),
                source: Box::new(e),
            }
        })?;
        done_here += 1;
        log.write(&unit.row)?;
        if unit.checkpoint || trainer.finished() {
            save(&trainer, &mut log, dir, spec)?;
        }
        // After the save: an observer may read what the unit wrote.
        observer.unit(trainer.units().0, total, &unit.message);
        if observer.should_stop() {
            break;
        }
    }
    save(&trainer, &mut log, dir, spec)?;
    trainer.draw_curve(&dir.log, &dir.out.join("curve.png"))?;
    observer.finish();
    Ok(Outcome {
        out: dir.out.clone(),
        done: trainer.units().0,
        total,
        finished: trainer.finished(),
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// The log flushed, then the checkpoint and the model.
fn save(trainer: &impl Training, log: &mut Log, dir: &RunDir, spec: &RunSpec) -> Result<()> {
    log.flush()?;
    trainer.saves().save_checkpoint(&dir.ckpt)?;
    let mut extra = serde_json::json!({
        "config_file": spec.config.display().to_string(),
        "git_commit": crate::git_commit(&spec.root),
    });
    if let (Some(e), serde_json::Value::Object(more)) =
        (extra.as_object_mut(), trainer.model_extra())
    {
        e.extend(more);
    }
    Ok(trainer
        .saves()
        .save_model(&dir.out.join("model.safetensors"), extra)?)
}
