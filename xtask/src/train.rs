//! `cargo xtask train [--config configs/train/NAME.toml] [--iterations N] [--seed S]
//! [--out runs/NAME] [--resume] [--stop-after N] [--fork-from CKPT]`: trains the policy a training config
//! names (its `algorithm`: PPO, SARL or SocialNCE) through `groupnav-train`'s driver, with a
//! progress bar. With no arguments it trains the shipped group-aware policy.

use std::path::PathBuf;

use anyhow::Result;
use groupnav_train::{Observer, RunSpec};
use indicatif::{ProgressBar, ProgressStyle};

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
    /// A new PPO run from this checkpoint of another run (network, optimiser, iteration,
    /// environments) under --config, which may change anything but the network and batch
    /// shape: what one change does from the same state.
    #[arg(long, conflicts_with = "resume")]
    pub(crate) fork_from: Option<PathBuf>,
}

impl Args {
    /// The run these arguments ask for, paths read from the workspace root.
    pub(crate) fn spec(&self) -> RunSpec {
        RunSpec {
            out: self.out.clone(),
            iterations: self.iterations,
            seed: self.seed,
            resume: self.resume,
            stop_after: self.stop_after,
            fork: self.fork_from.clone(),
            ..RunSpec::new(&self.config, crate::workspace_root())
        }
    }
}

/// A progress bar over the run's units.
struct Bar(Option<ProgressBar>);

impl Observer for Bar {
    fn start(&mut self, done: u64, total: u64) {
        let bar = ProgressBar::new(total);
        bar.set_style(
            ProgressStyle::with_template("{elapsed_precise} [{bar:30}] {pos}/{len} {msg}")
                .expect("valid template")
                .progress_chars("=> "),
        );
        bar.set_position(done);
        if done > 0 {
            bar.println(format!("resuming at unit {done} of {total}"));
        }
        self.0 = Some(bar);
    }

    fn unit(&mut self, done: u64, _total: u64, message: &str) {
        if let Some(bar) = &self.0 {
            bar.set_position(done);
            bar.set_message(message.to_owned());
        }
    }

    fn abandon(&mut self) {
        if let Some(bar) = &self.0 {
            bar.abandon();
        }
    }

    fn finish(&mut self) {
        if let Some(bar) = &self.0 {
            bar.finish();
        }
    }
}

/// Trains what `args.config` names.
pub(crate) fn run(args: &Args) -> Result<()> {
    let outcome = groupnav_train::train(&args.spec(), &mut Bar(None))?;
    eprintln!(
        "{} at unit {} of {}: {}/model.safetensors, log.csv, curve.png ({:.0} s here)",
        if outcome.finished { "done" } else { "stopped" },
        outcome.done,
        outcome.total,
        outcome.out.display(),
        outcome.wall_s
    );
    Ok(())
}
