//! The evaluation from Python: named policies (built-ins and model files) through
//! `eval::evaluate`, exactly as `cargo xtask eval`; and [`TrialBatch`], the trials of one
//! setting stepped in lockstep for a policy that lives in Python (a callable from an
//! observation batch to actions), reported by the same code.

use crowdnav::{Action, Env, EnvConfig};
use eval::{Setting, TrialRecorder};
use numpy::PyUntypedArrayMethods;
use numpy::{PyReadonlyArray1, PyReadwriteArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::convert::{discrete_actions, value_error};
use crate::env::{ROW, check_shape};

/// Evaluates named policies (`straight`, `orca`, `social-force`, `learned=PATH`) on the
/// given settings (`(grouping, pedestrians)` pairs), the GIL released. Returns the JSON of
/// `results.json`'s `settings` list and, with `trajectories`, every trial as JSON lines
/// (`trajectories.jsonl`'s, in the same order).
#[pyfunction]
#[pyo3(signature = (policies, settings, trials, seed, reference, world="paper", config=None, trajectories=false, mcap=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_named(
    py: Python<'_>,
    policies: Vec<String>,
    settings: Vec<(String, usize)>,
    trials: u64,
    seed: u64,
    reference: &str,
    world: &str,
    config: Option<&str>,
    trajectories: bool,
    mcap: Option<std::path::PathBuf>,
) -> PyResult<(String, Option<String>)> {
    if trials == 0 {
        return Err(PyValueError::new_err("trials = 0: need at least one"));
    }
    let cfg = crate::world::base(world, config)?;
    let settings = parse_settings(&settings)?;
    let choices = policies
        .iter()
        .map(|p| eval::Choice::parse(p, &cfg).map_err(model_error))
        .collect::<PyResult<Vec<_>>>()?;
    let (_, json, all) = py
        .detach(|| {
            eval::evaluate(
                &cfg,
                &choices,
                &settings,
                trials,
                seed,
                reference,
                trajectories || mcap.is_some(),
                &|_| {},
            )
        })
        .map_err(model_error)?;
    settings_and_lines(&json, &all, trajectories, mcap.as_deref())
}

/// Evaluates named policies on scripted scenarios (suite names or scenario files), the
/// GIL released: `cargo xtask eval --scenario`'s `settings` list (one entry per scenario)
/// and, with `trajectories`, every trial as JSON lines.
#[pyfunction]
#[pyo3(signature = (policies, scenarios, trials, seed, reference, trajectories=false, mcap=None))]
#[allow(clippy::too_many_arguments)]
pub(crate) fn evaluate_scenarios_named(
    py: Python<'_>,
    policies: Vec<String>,
    scenarios: Vec<String>,
    trials: u64,
    seed: u64,
    reference: &str,
    trajectories: bool,
    mcap: Option<std::path::PathBuf>,
) -> PyResult<(String, Option<String>)> {
    if trials == 0 {
        return Err(PyValueError::new_err("trials = 0: need at least one"));
    }
    if scenarios.is_empty() {
        return Err(PyValueError::new_err("no scenarios to evaluate"));
    }
    let cfgs = scenarios
        .iter()
        .map(|s| crate::world::scenario(s))
        .collect::<PyResult<Vec<_>>>()?;
    let choices = policies
        .iter()
        .map(|p| eval::Choice::parse(p, &cfgs[0]).map_err(model_error))
        .collect::<PyResult<Vec<_>>>()?;
    let (_, json, all) = py
        .detach(|| {
            eval::evaluate_scenarios(
                &cfgs,
                &choices,
                trials,
                seed,
                reference,
                trajectories || mcap.is_some(),
                &|_| {},
            )
        })
        .map_err(model_error)?;
    settings_and_lines(&json, &all, trajectories, mcap.as_deref())
}

/// An evaluation's `settings` JSON and, with `trajectories`, its trials as JSON lines;
/// with `mcap`, every trial written there as an MCAP recording.
fn settings_and_lines(
    json: &[serde_json::Value],
    all: &[Vec<eval::Trial>],
    trajectories: bool,
    mcap: Option<&std::path::Path>,
) -> PyResult<(String, Option<String>)> {
    if let Some(dir) = mcap {
        groupnav_record::write_trials(dir, all.iter().flatten()).map_err(value_error)?;
    }
    let lines = if trajectories {
        Some(json_lines(all.iter().flatten())?)
    } else {
        None
    };
    Ok((serde_json::to_string(json).map_err(value_error)?, lines))
}

/// Trials as `trajectories.jsonl` has them: one JSON object per line.
fn json_lines<'a>(trials: impl Iterator<Item = &'a eval::Trial>) -> PyResult<String> {
    let mut out = String::new();
    for t in trials {
        out.push_str(&serde_json::to_string(t).map_err(value_error)?);
        out.push('\n');
    }
    Ok(out)
}

/// Table I's columns: (header, metric key, whether it is a count (the table shows its total
/// over the trials, else its mean), decimals).
#[pyfunction]
pub(crate) fn table_columns() -> Vec<(&'static str, &'static str, bool, usize)> {
    eval::Columns::Paper
        .list()
        .into_iter()
        .map(|(h, m, d)| (h, m.key(), m.is_count(), d))
        .collect()
}

/// The half-width of the two-sided `confidence` Student-t interval of the mean of `values`
/// (NaN for fewer than two).
#[pyfunction]
pub(crate) fn t_half_width(values: Vec<f64>, confidence: f64) -> f64 {
    eval::stats::t_half_width(&values, confidence)
}

/// The metric keys in `results.json`'s order.
#[pyfunction]
pub(crate) fn metric_keys() -> Vec<&'static str> {
    eval::Metric::ALL.iter().map(|m| m.key()).collect()
}

fn parse_settings(settings: &[(String, usize)]) -> PyResult<Vec<Setting>> {
    if settings.is_empty() {
        return Err(PyValueError::new_err("no settings to evaluate"));
    }
    settings
        .iter()
        .map(|(g, n)| {
            if *n == 0 {
                return Err(PyValueError::new_err("humans = 0: need at least one"));
            }
            Ok(Setting {
                grouping: crate::world::grouping(g)?,
                n_humans: *n,
            })
        })
        .collect()
}

/// A missing model file is a `FileNotFoundError`, anything else a `ValueError`.
fn model_error(e: eval::Error) -> PyErr {
    if let eval::Error::Model { path, .. } = &e
        && !path.exists()
    {
        return pyo3::exceptions::PyFileNotFoundError::new_err(e.to_string());
    }
    PyValueError::new_err(e.to_string())
}

struct Running {
    env: Env,
    trial: TrialRecorder,
    scratch: crowdnav::InputScratch,
}

/// The `trials` trials of one setting, stepped together for a Python policy.
#[pyclass(module = "groupnav._groupnav")]
pub struct TrialBatch {
    cfg: EnvConfig,
    setting: Setting,
    /// The setting's or scenario's name.
    label: String,
    name: String,
    running: Vec<Option<Running>>,
    done: Vec<Option<eval::Trial>>,
}

#[pymethods]
impl TrialBatch {
    /// Trials 0..trials of `(grouping, humans)` with scene seed `seed`, in the named
    /// world or config, `max_humans` observation rows (default: the config's), the
    /// policy's row name `name`.
    #[new]
    #[pyo3(signature = (name, grouping, humans, trials, seed, world="paper", config=None, max_humans=None, scenario=None))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        name: &str,
        grouping: &str,
        humans: i64,
        trials: i64,
        seed: i64,
        world: &str,
        config: Option<&str>,
        max_humans: Option<i64>,
        scenario: Option<&str>,
    ) -> PyResult<Self> {
        if trials < 1 {
            return Err(PyValueError::new_err(format!(
                "trials = {trials}: need at least one"
            )));
        }
        if seed < 0 {
            return Err(PyValueError::new_err(format!(
                "seed = {seed}: must be >= 0"
            )));
        }
        let (trials, seed) = (trials as u64, seed as u64);
        let humans = crate::world::count("humans", Some(humans))?.unwrap_or(0);
        let max_humans = crate::world::count("max_humans", max_humans)?;
        let (cfg, label) = crate::world::resolve(
            world,
            config,
            scenario,
            Some(grouping),
            Some(humans),
            max_humans,
        )?;
        let setting = Setting {
            grouping: cfg.humans.grouping,
            n_humans: cfg.humans.n_humans,
        };
        let running = (0..trials)
            .map(|i| {
                let mut env = Env::new(cfg.clone(), seed).map_err(value_error)?;
                env.reset(i).map_err(value_error)?;
                env.set_recording(true);
                let trial = TrialRecorder::start(&env, &label, name);
                Ok(Some(Running {
                    env,
                    trial,
                    scratch: Default::default(),
                }))
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self {
            cfg,
            setting,
            label,
            name: name.to_owned(),
            done: (0..trials).map(|_| None).collect(),
            running,
        })
    }

    /// The trials still running, in order.
    fn active(&self) -> Vec<usize> {
        (0..self.running.len())
            .filter(|&i| self.running[i].is_some())
            .collect()
    }

    /// Observation rows.
    #[getter]
    fn rows(&self) -> usize {
        self.cfg.humans.max_humans
    }

    /// Writes the running trials' observations (`len(active()) × rows × 14`).
    fn observe(&mut self, mut out: PyReadwriteArray3<'_, f32>) -> PyResult<()> {
        let active = self.active();
        check_shape("out", out.shape(), &[active.len(), self.rows(), ROW])?;
        let out = out.as_slice_mut().map_err(value_error)?;
        let width = self.rows() * ROW;
        for (r, o) in self
            .running
            .iter_mut()
            .flatten()
            .zip(out.chunks_exact_mut(width))
        {
            crowdnav::InputLayout::of_env(r.env.config()).write(&r.env, &mut r.scratch, o);
        }
        Ok(())
    }

    /// Steps each running trial with its discrete action (in `active()`'s order).
    fn step(&mut self, py: Python<'_>, actions: PyReadonlyArray1<'_, i64>) -> PyResult<()> {
        let active = self.active();
        check_shape("actions", actions.shape(), &[active.len()])?;
        let n_actions = 1 + self.cfg.actions.speed_samples * self.cfg.actions.rotation_samples;
        let actions = discrete_actions(actions.as_slice().map_err(value_error)?, n_actions)?;
        self.step_all(py, &actions)
    }

    /// Whether every trial has ended.
    fn finished(&self) -> bool {
        self.running.iter().all(Option::is_none)
    }

    /// The setting's report (`results.json`'s entry) for this policy alone, as JSON.
    fn report(&self) -> PyResult<String> {
        let trials = self.trials()?;
        let report = eval::SettingReport::named(
            self.label.clone(),
            self.setting,
            &[(self.name.clone(), trials)],
            &self.name,
        );
        serde_json::to_string(&eval::report_json(&report, &self.cfg)).map_err(value_error)
    }

    /// Every trial as JSON lines (`trajectories.jsonl`'s format).
    fn trajectories(&self) -> PyResult<String> {
        json_lines(self.trials()?.iter())
    }

    /// Writes every trial into `dir` as an MCAP recording; returns the files.
    fn write_mcap(&self, dir: std::path::PathBuf) -> PyResult<Vec<String>> {
        let files =
            groupnav_record::write_trials(&dir, self.trials()?.iter()).map_err(value_error)?;
        Ok(files.iter().map(|p| p.display().to_string()).collect())
    }
}

impl TrialBatch {
    /// Every trial, once all have ended.
    fn trials(&self) -> PyResult<Vec<eval::Trial>> {
        self.done
            .iter()
            .map(|t| {
                t.clone()
                    .ok_or_else(|| PyRuntimeError::new_err("trials still running"))
            })
            .collect()
    }

    fn step_all(&mut self, py: Python<'_>, actions: &[Action]) -> PyResult<()> {
        let mut slots: Vec<(&mut Option<Running>, &mut Option<eval::Trial>)> = self
            .running
            .iter_mut()
            .zip(self.done.iter_mut())
            .filter(|(r, _)| r.is_some())
            .collect();
        py.detach(|| {
            slots.par_iter_mut().zip(actions.par_iter()).try_for_each(
                |((running, done), action)| -> crowdnav::Result<()> {
                    let r = running.as_mut().expect("active");
                    let step = r.env.step(*action)?;
                    r.trial.push(&r.env, *action, None);
                    if let Some(outcome) = step.outcome {
                        let r = running.take().expect("active");
                        **done = Some(r.trial.finish(outcome));
                    }
                    Ok(())
                },
            )
        })
        .map_err(value_error)
    }
}
