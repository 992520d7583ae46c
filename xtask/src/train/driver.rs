//! The one training loop: a trainer is advanced one unit of work at a time (a PPO
//! iteration, a SARL episode, a SocialNCE epoch), each unit's row is appended to
//! `log.csv`, checkpoints and the model are written atomically when the trainer asks, and
//! the curves are drawn at the end. Each trainer implements [`Training`].

use std::path::Path;
use std::time::Instant;

use anyhow::{Context, Result};
use indicatif::{ProgressBar, ProgressStyle};
use serde::Serialize;

use crate::train::Args;
use crate::train::run_dir::RunDir;

/// What one unit of work gave.
pub(crate) struct Unit<Row> {
    /// Its row of `log.csv`.
    pub(crate) row: Row,
    /// Write a checkpoint and the model now.
    pub(crate) checkpoint: bool,
    /// The progress bar's message.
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

    /// Writes a checkpoint to `path` atomically.
    fn save_checkpoint(&self, path: &Path) -> Result<()>;

    /// Writes the model to `path` with `extra` in its metadata.
    fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()>;

    /// What the model's metadata carries beyond the config file and the commit.
    fn model_extra(&self) -> serde_json::Value {
        serde_json::json!({})
    }

    /// Draws the curves of the log at `log` into `png`.
    fn draw_curve(&self, log: &Path, png: &Path) -> Result<()>;
}

/// Runs `trainer` in `dir` until it is finished or `--stop-after` units are done.
pub(crate) fn drive<T: Training>(mut trainer: T, dir: &RunDir, args: &Args) -> Result<()> {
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
    while !trainer.finished() && args.stop_after.is_none_or(|n| done_here < n) {
        let unit = trainer.advance(start).map_err(|e| {
            bar.abandon();
            e.context(format!(
                "training stopped; the last checkpoint in {} is kept (resume with --resume)",
                dir.out.display()
            ))
        })?;
        done_here += 1;
        log.write(&unit.row)?;
        bar.set_position(trainer.units().0);
        bar.set_message(unit.message);
        if unit.checkpoint || trainer.finished() {
            save(&trainer, &mut log, dir, &args.config)?;
        }
    }
    bar.finish();
    save(&trainer, &mut log, dir, &args.config)?;
    trainer.draw_curve(&dir.log, &dir.out.join("curve.png"))?;
    eprintln!(
        "{} at unit {} of {total}: {}/model.safetensors, log.csv, curve.png ({:.0} s here)",
        if trainer.finished() {
            "done"
        } else {
            "stopped"
        },
        trainer.units().0,
        dir.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The log flushed, then the checkpoint and the model.
fn save(
    trainer: &impl Training,
    log: &mut crate::train::run_dir::Log,
    dir: &RunDir,
    config: &Path,
) -> Result<()> {
    log.flush()?;
    trainer.save_checkpoint(&dir.ckpt)?;
    let mut extra = serde_json::json!({
        "config_file": config.display().to_string(),
        "git_commit": crate::eval_cmd::git_commit(),
    });
    if let (Some(e), serde_json::Value::Object(more)) =
        (extra.as_object_mut(), trainer.model_extra())
    {
        e.extend(more);
    }
    trainer
        .save_model(&dir.out.join("model.safetensors"), extra)
        .context("cannot write the model")
}
