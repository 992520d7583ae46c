//! Training from Python: `groupnav-train`'s driver (the same run folder as
//! `cargo xtask train`) with the GIL released. Progress goes to stderr as one rewritten
//! line; Ctrl-C (checked after every unit, the GIL taken for the check only) stops the run
//! cleanly after the current unit with its checkpoint kept.

use std::io::Write;
use std::path::PathBuf;

use groupnav_train::{Observer, RunSpec};
use pyo3::exceptions::{PyFileNotFoundError, PyRuntimeError, PyValueError};
use pyo3::prelude::*;

/// Progress on stderr and the Ctrl-C check.
struct Watch {
    progress: bool,
    interrupted: bool,
}

impl Observer for Watch {
    fn start(&mut self, done: u64, total: u64) {
        if self.progress && done > 0 {
            eprintln!("groupnav.train: resuming at unit {done} of {total}");
        }
    }

    fn unit(&mut self, done: u64, total: u64, message: &str) {
        if self.progress {
            let mut err = std::io::stderr().lock();
            let _ = write!(err, "\r\x1b[2K{done}/{total} {message}");
            let _ = err.flush();
        }
    }

    fn should_stop(&mut self) -> bool {
        self.interrupted = Python::attach(|py| py.check_signals().is_err());
        self.interrupted
    }

    fn finish(&mut self) {
        if self.progress {
            eprintln!();
        }
    }
}

/// Trains the config at `config` (relative paths read from `root`) into `out`; returns
/// `(out, done, total, finished, interrupted, wall_s)`.
#[pyfunction]
#[pyo3(signature = (config, root, out=None, iterations=None, seed=None, resume=false, stop_after=None, progress=true))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn train(
    py: Python<'_>,
    config: PathBuf,
    root: PathBuf,
    out: Option<PathBuf>,
    iterations: Option<u64>,
    seed: Option<u64>,
    resume: bool,
    stop_after: Option<u64>,
    progress: bool,
) -> PyResult<(String, u64, u64, bool, bool, f64)> {
    let spec = RunSpec {
        out,
        iterations,
        seed,
        resume,
        stop_after,
        ..RunSpec::new(config, root)
    };
    require_config(&spec)?;
    let mut watch = Watch {
        progress,
        interrupted: false,
    };
    let outcome = py
        .detach(|| groupnav_train::train(&spec, &mut watch))
        .map_err(|e| match e {
            groupnav_train::Error::Stopped { .. } => PyRuntimeError::new_err(e.to_string()),
            _ => PyValueError::new_err(e.to_string()),
        })?;
    Ok((
        outcome.out.display().to_string(),
        outcome.done,
        outcome.total,
        outcome.finished,
        watch.interrupted,
        outcome.wall_s,
    ))
}

/// Checks the training config at `config` (relative paths read from `root`) with the
/// overrides given, without training: a bad field raises `ValueError` naming the file and
/// field.
#[pyfunction]
#[pyo3(signature = (config, root, iterations=None, seed=None))]
pub(crate) fn check_config(
    config: PathBuf,
    root: PathBuf,
    iterations: Option<u64>,
    seed: Option<u64>,
) -> PyResult<()> {
    let spec = RunSpec {
        iterations,
        seed,
        ..RunSpec::new(config, root)
    };
    require_config(&spec)?;
    groupnav_train::check(&spec).map_err(|e| PyValueError::new_err(e.to_string()))
}

/// `FileNotFoundError` when the config `spec` names is missing.
fn require_config(spec: &RunSpec) -> PyResult<()> {
    let path = spec.resolve(&spec.config);
    if path.exists() {
        Ok(())
    } else {
        Err(PyFileNotFoundError::new_err(format!(
            "training config {} does not exist",
            path.display()
        )))
    }
}
