//! `cargo xtask train [--config configs/train/NAME.toml] [--iterations N] [--seed S]
//! [--out runs/NAME] [--resume] [--stop-after N]`: trains the policy a training config
//! names (its `algorithm`: PPO, SARL or SocialNCE) through one driver (`driver.rs`) in a
//! run folder (`run_dir.rs`). With no arguments it trains the shipped group-aware policy.

mod driver;
mod ppo;
mod run_dir;
mod sarl;
mod snce;

use std::path::{Path, PathBuf};

use anyhow::{Context, Result, bail};

pub(crate) use ppo::resolve;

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

/// Trains what `args.config` names.
pub(crate) fn run(args: &Args) -> Result<()> {
    let algorithm = algorithm(&args.config)?;
    let open = || run_dir::RunDir::open(args);
    match algorithm.as_str() {
        "ppo" => open().and_then(|dir| driver::drive(ppo::PpoRun::open(args, &dir)?, &dir, args)),
        "sarl" => {
            open().and_then(|dir| driver::drive(sarl::SarlRun::open(args, &dir)?, &dir, args))
        }
        "socialnce" => {
            open().and_then(|dir| driver::drive(snce::SnceRun::open(args, &dir)?, &dir, args))
        }
        other => bail!(
            "training config {}: unknown algorithm {other:?} (ppo, sarl, socialnce)",
            args.config.display()
        ),
    }
}

/// `path`, relative to the workspace root unless absolute.
pub(crate) fn in_workspace(path: &Path) -> PathBuf {
    if path.is_absolute() {
        path.to_path_buf()
    } else {
        crate::workspace_root().join(path)
    }
}

/// The environment config a training config names (relative to the workspace root).
fn env_config(env_config: &Path, train_config: &Path) -> Result<crowdnav::EnvConfig> {
    crowdnav::EnvConfig::from_toml_file(&in_workspace(env_config))
        .with_context(|| format!("environment config of {}", train_config.display()))
}

/// The `algorithm` a training config names (`ppo` when it names none).
pub(crate) fn algorithm(path: &Path) -> Result<String> {
    let path = in_workspace(path);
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

/// What `run.json` says of a new run: its config file, seed, algorithm, commit and world,
/// and `more`.
fn run_json(
    args: &Args,
    seed: u64,
    algorithm: &str,
    env: &crowdnav::EnvConfig,
    more: serde_json::Value,
) -> serde_json::Value {
    let mut run = serde_json::json!({
        "config_file": args.config.display().to_string(),
        "seed": seed,
        "algorithm": algorithm,
        "git_commit": crate::eval_cmd::git_commit(),
        "env_config": env,
    });
    if let (Some(run), serde_json::Value::Object(more)) = (run.as_object_mut(), more) {
        run.extend(more);
    }
    run
}

/// The three evaluation columns every log ends with: success rate, collision rate and
/// group intersections per trial over the run's settings.
#[derive(Debug, Clone, Copy, Default, serde::Serialize)]
pub(crate) struct EvalColumns {
    pub(crate) eval_success_rate: Option<f64>,
    pub(crate) eval_collision_rate: Option<f64>,
    pub(crate) eval_group_intersections_per_trial: Option<f64>,
}

impl EvalColumns {
    /// The columns of an evaluation's per-setting rows (name, successes, collisions, group
    /// intersections) of `trials` trials each.
    pub(crate) fn of(rows: &[(String, f64, f64, f64)], trials: u64) -> Self {
        let n = (rows.len() as u64 * trials).max(1) as f64;
        let sum = |f: fn(&(String, f64, f64, f64)) -> f64| rows.iter().map(f).sum::<f64>() / n;
        Self {
            eval_success_rate: finite(sum(|r| r.1)),
            eval_collision_rate: finite(sum(|r| r.2)),
            eval_group_intersections_per_trial: finite(sum(|r| r.3)),
        }
    }

    /// The progress bar's words for it (empty when there was no evaluation).
    pub(crate) fn message(&self) -> String {
        match (
            self.eval_success_rate,
            self.eval_collision_rate,
            self.eval_group_intersections_per_trial,
        ) {
            (Some(s), Some(c), Some(g)) => {
                format!(" | eval success {s:.2} collision {c:.2} groups {g:.2}")
            }
            _ => String::new(),
        }
    }
}

/// `Some(x)` when x is finite: a log cell that is empty for NaN.
pub(crate) fn finite(x: f64) -> Option<f64> {
    x.is_finite().then_some(x)
}

/// `x` rounded to `digits` decimals, for the timing columns.
pub(crate) fn rounded(x: f64, digits: i32) -> f64 {
    let k = 10f64.powi(digits);
    (x * k).round() / k
}
