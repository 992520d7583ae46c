//! `groupnav-train`: the one training driver of groupnav. A training config names its
//! `algorithm` (PPO, SARL or SocialNCE); [`train`] runs that trainer one unit of work at a
//! time in a run folder (`config.toml`, `run.json`, `log.csv`, `checkpoint.safetensors`,
//! `model.safetensors`, `curve.png`), checkpointing atomically and resuming bit-identically.
//! `cargo xtask train` and the Python package's `groupnav.train` are thin shells over it.
//!
//! Layer 6: it depends on the trainers (`ppo`, `baselines`, their shared `trainer`),
//! `eval`, `policy`, `crowdnav` and `groupnav-viz` (the curve).
//!
//! - [`RunSpec`]: what to train and where; [`Observer`]: progress and a stop request;
//! - `driver.rs`: the loop over the `Training` trait, which `ppo.rs`, `sarl.rs`
//!   and `snce.rs` implement, each with its `log.csv` row struct;
//! - `run_dir.rs`: the run folder and its log;
//! - [`pipeline`]: several runs as one job on a few threads, each started when what it
//!   needs is there, resumed where it stopped (`cargo xtask table1 --from-scratch`).
#![warn(missing_docs)]

mod columns;
mod driver;
mod error;
pub mod pipeline;
mod ppo;
mod run_dir;
mod sarl;
mod snce;

use std::path::{Path, PathBuf};

pub use error::{Error, Result};
pub use ppo::resolve;
pub use sarl::resolve_sarl;

/// One training run to do.
#[derive(Debug, Clone, PartialEq)]
pub struct RunSpec {
    /// The training config (relative paths, in it too, are read from `root`).
    pub config: PathBuf,
    /// Where relative paths are read from (the checkout's root).
    pub root: PathBuf,
    /// The run folder (default: `root/runs/<config file name>`).
    pub out: Option<PathBuf>,
    /// Replaces the config's length (PPO iterations, SARL RL episodes, SocialNCE epochs).
    pub iterations: Option<u64>,
    /// Replaces the config's master seed.
    pub seed: Option<u64>,
    /// Continue the run in `out` from its checkpoint.
    pub resume: bool,
    /// Stop after this many units of this invocation (the run stays resumable).
    pub stop_after: Option<u64>,
    /// A new PPO run that starts from this checkpoint of another run (its network, optimiser
    /// state, iteration and environments) under this config, which may differ from that
    /// run's in anything but the network and the batch shape: what a change does from the
    /// same state. Not with `resume` (a forked run resumes as any other).
    pub fork: Option<PathBuf>,
    /// SocialNCE: the expert model file, instead of the config's `data.expert` (a SARL
    /// trained in the same job, say). The model's recorded config keeps the config's; the
    /// run's `run.json` names the file used.
    pub expert: Option<PathBuf>,
    /// SocialNCE: the checkpoint of another SocialNCE run whose demonstrations this run
    /// takes instead of collecting its own (they must be what this run would collect:
    /// `SnceTrainer::take_demonstrations`). Read only by a new run.
    pub demonstrations: Option<PathBuf>,
}

impl RunSpec {
    /// A fresh run of `config`, paths read from `root`.
    pub fn new(config: impl Into<PathBuf>, root: impl Into<PathBuf>) -> Self {
        Self {
            config: config.into(),
            root: root.into(),
            out: None,
            iterations: None,
            seed: None,
            resume: false,
            stop_after: None,
            fork: None,
            expert: None,
            demonstrations: None,
        }
    }

    /// `path`, relative to [`RunSpec::root`] unless absolute.
    pub fn resolve(&self, path: &Path) -> PathBuf {
        if path.is_absolute() {
            path.to_path_buf()
        } else {
            self.root.join(path)
        }
    }

    /// A path written inside the training config (`world.env_config`, `data.expert`):
    /// absolute as it is; else relative to the config file's folder or the nearest folder
    /// above it where it exists (so `configs/paper.toml` in `configs/train/x.toml` is found
    /// from any working directory, as in a checkout or an installed package); else
    /// relative to [`RunSpec::root`], which the error then names.
    pub fn resolve_in_config(&self, path: &Path) -> PathBuf {
        if path.is_absolute() {
            return path.to_path_buf();
        }
        let config = self.resolve(&self.config);
        let config = config.canonicalize().unwrap_or(config);
        config
            .ancestors()
            .skip(1)
            .map(|dir| dir.join(path))
            .find(|p| p.exists())
            .unwrap_or_else(|| self.resolve(path))
    }
}

/// Watches a run: its progress, and whether to stop after the current unit.
pub trait Observer {
    /// The run starts with `done` of `total` units done.
    fn start(&mut self, _done: u64, _total: u64) {}
    /// A unit ended: `done` of `total`, and a one-line summary of it.
    fn unit(&mut self, _done: u64, _total: u64, _message: &str) {}
    /// Whether to stop now (checked after every unit; the run stays resumable).
    fn should_stop(&mut self) -> bool {
        false
    }
    /// The run stopped with an error.
    fn abandon(&mut self) {}
    /// The run ended (finished or stopped).
    fn finish(&mut self) {}
}

/// An [`Observer`] that watches nothing.
#[derive(Debug, Clone, Copy, Default)]
pub struct Quiet;

impl Observer for Quiet {}

/// How a run ended.
#[derive(Debug, Clone, PartialEq)]
pub struct Outcome {
    /// The run folder.
    pub out: PathBuf,
    /// Units done, of `total`.
    pub done: u64,
    /// Units in all.
    pub total: u64,
    /// Whether every unit is done.
    pub finished: bool,
    /// Seconds this invocation took.
    pub wall_s: f64,
}

/// Trains what `spec.config` names, reporting to `observer`.
pub fn train(spec: &RunSpec, observer: &mut dyn Observer) -> Result<Outcome> {
    let algorithm = algorithm(&spec.resolve(&spec.config))?;
    if spec.fork.is_some() && (algorithm != "ppo" || spec.resume) {
        return Err(crate::error::config(
            spec.config.clone(),
            "a fork starts a new PPO run (not SARL or SocialNCE, not with resume)",
        ));
    }
    match algorithm.as_str() {
        "ppo" => {
            let (run, dir) = ppo::PpoRun::open(spec)?;
            driver::drive(run, &dir, spec, observer)
        }
        "sarl" => {
            let (run, dir) = sarl::SarlRun::open(spec)?;
            driver::drive(run, &dir, spec, observer)
        }
        "socialnce" => {
            let (run, dir) = snce::SnceRun::open(spec)?;
            driver::drive(run, &dir, spec, observer)
        }
        other => Err(crate::error::config(
            spec.config.clone(),
            format!("unknown algorithm {other:?} (ppo, sarl, socialnce)"),
        )),
    }
}

/// Checks the training config `spec` names (every field, the world it names, for
/// SocialNCE its expert) without making a run folder.
pub fn check(spec: &RunSpec) -> Result<()> {
    match algorithm(&spec.resolve(&spec.config))?.as_str() {
        "ppo" => ppo::resolve(spec).map(|_| ()),
        "sarl" => sarl::resolve_sarl(spec).map(|_| ()),
        "socialnce" => snce::check(spec),
        other => Err(crate::error::config(
            spec.config.clone(),
            format!("unknown algorithm {other:?} (ppo, sarl, socialnce)"),
        )),
    }
}

/// The `algorithm` a training config names (`ppo` when it names none).
pub fn algorithm(path: &Path) -> Result<String> {
    let bad = |message: String| crate::error::config(path.to_path_buf(), message);
    let text = std::fs::read_to_string(path).map_err(|e| bad(format!("cannot read it ({e})")))?;
    let value: toml::Table = toml::from_str(&text).map_err(|e| bad(e.to_string()))?;
    match value.get("algorithm") {
        None => Ok("ppo".into()),
        Some(toml::Value::String(s)) => Ok(s.clone()),
        Some(other) => Err(bad(format!(
            "`algorithm` = {other} must be a string (ppo, sarl, socialnce)"
        ))),
    }
}

/// The environment config a training config names.
fn env_config(
    spec: &RunSpec,
    env_config: &Path,
    train_config: &Path,
) -> Result<crowdnav::EnvConfig> {
    crowdnav::EnvConfig::from_toml_file(&spec.resolve_in_config(env_config)).map_err(|e| {
        crate::error::config(
            train_config.to_path_buf(),
            format!("its environment config: {e}"),
        )
    })
}

/// The commit of the checkout at `root`, if it is one.
pub fn git_commit(root: &Path) -> Option<String> {
    let out = std::process::Command::new("git")
        .args(["rev-parse", "HEAD"])
        .current_dir(root)
        .output()
        .ok()?;
    out.status
        .success()
        .then(|| String::from_utf8_lossy(&out.stdout).trim().to_owned())
}

/// What `run.json` says of a new run: its config file, seed, algorithm, commit and world,
/// and `more`.
fn run_json(
    spec: &RunSpec,
    seed: u64,
    algorithm: &str,
    env: &crowdnav::EnvConfig,
    more: serde_json::Value,
) -> serde_json::Value {
    let mut run = serde_json::json!({
        "config_file": spec.config.display().to_string(),
        "seed": seed,
        "algorithm": algorithm,
        "git_commit": git_commit(&spec.root),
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
    /// The columns of an evaluation's per-setting rows of `trials` trials each.
    pub(crate) fn of(rows: &[eval::ValidationRow], trials: u64) -> Self {
        let n = (rows.len() as u64 * trials).max(1) as f64;
        let sum = |f: fn(&eval::ValidationRow) -> f64| rows.iter().map(f).sum::<f64>() / n;
        Self {
            eval_success_rate: finite(sum(|r| r.1)),
            eval_collision_rate: finite(sum(|r| r.2)),
            eval_group_intersections_per_trial: finite(sum(|r| r.3)),
        }
    }

    /// The progress message's words for it (empty when there was no evaluation).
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
