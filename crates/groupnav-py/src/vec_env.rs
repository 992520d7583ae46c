//! `VecCore`: N environments stepped together in Rust threads (rayon) with the GIL
//! released, writing observations, rewards and episode ends into arrays the caller
//! preallocated. Gymnasium 1.x's `NEXT_STEP` autoreset: the step that ends an episode
//! returns its final observation; the next call resets that environment to its next
//! episode (its action ignored) and returns the first observation with reward 0.
//!
//! Environment k runs scene seed `seeds[k]`, episodes 0, 1, 2, … — exactly what
//! `gymnasium.vector.SyncVectorEnv` over the single environment does after
//! `reset(seed=s)` (environment k is seeded `s + k`).

use crowdnav::{Action, Autoreset, Env, EnvConfig, InputLayout, Outcome, Transition, Vec2, VecEnv};
use eval::TrialRecorder;
use numpy::PyUntypedArrayMethods;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1, PyReadwriteArray3};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{discrete_actions, ends, outcome_code, outcome_name, value_error};
use crate::env::{ROW, check_shape};

/// What the vector's hook keeps per environment: its trial so far and its last step.
#[derive(Default)]
struct Track {
    trial: Option<TrialRecorder>,
    reward: f64,
    outcome: Option<Outcome>,
    /// The finished trial of the episode that ended at the last step.
    finished: Option<eval::Trial>,
}

impl Track {
    fn record(&mut self, t: Transition<'_>, setting: &str, metrics: bool) {
        self.finished = None;
        match t.step {
            None => {
                self.trial = metrics.then(|| TrialRecorder::start(t.env, setting, "python"));
                (self.reward, self.outcome) = (0.0, None);
            }
            Some(step) => {
                if let Some(trial) = &mut self.trial {
                    trial.push(t.env, t.action, None);
                }
                (self.reward, self.outcome) = (step.reward, step.outcome);
                if let Some(outcome) = step.outcome {
                    self.finished = self.trial.take().map(|r| r.finish(outcome));
                }
            }
        }
    }
}

/// The outputs of one vector step, as slices of the caller's arrays.
struct Out<'a> {
    rewards: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    outcomes: &'a mut [i8],
}

/// N environments of one setting over `crowdnav::VecEnv` (NEXT_STEP autoreset).
#[pyclass(module = "groupnav._groupnav")]
pub struct VecCore {
    cfg: EnvConfig,
    setting: String,
    venv: VecEnv,
    /// What every observation is: the paper's rows, or wall rows after them.
    layout: InputLayout,
    tracks: Vec<Track>,
    seeds: Vec<u64>,
    metrics: bool,
    reset_done: bool,
}

#[pymethods]
impl VecCore {
    /// `n_envs` environments of the setting (`EnvCore`'s arguments); call `reset` first.
    /// With `metrics`, every environment records its trial, and an ended episode's
    /// `info()` holds the trial's metrics (as the single environment's does).
    #[new]
    #[pyo3(signature = (n_envs, world="paper", config=None, setting=None, humans=None, max_humans=None, metrics=true, scenario=None, max_walls=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        n_envs: i64,
        world: &str,
        config: Option<&str>,
        setting: Option<&str>,
        humans: Option<i64>,
        max_humans: Option<i64>,
        metrics: bool,
        scenario: Option<&str>,
        max_walls: i64,
    ) -> PyResult<Self> {
        if n_envs < 1 {
            return Err(PyValueError::new_err(format!(
                "num_envs = {n_envs}: need at least one environment"
            )));
        }
        let humans = crate::world::count("humans", humans)?;
        let max_humans = crate::world::count("max_humans", max_humans)?;
        let max_walls = crate::world::count("max_walls", Some(max_walls))?.unwrap_or(0);
        let (cfg, setting, layout) = crate::world::resolve_rows(
            world, config, scenario, setting, humans, max_humans, max_walls,
        )?;
        let envs = (0..n_envs as u64)
            .map(|k| Env::new(cfg.clone(), k).map_err(value_error))
            .collect::<PyResult<Vec<_>>>()?;
        let n = envs.len();
        Ok(Self {
            cfg,
            setting,
            venv: VecEnv::from_envs(envs, 1, Autoreset::NextStep),
            layout,
            tracks: (0..n).map(|_| Track::default()).collect(),
            seeds: (0..n as u64).collect(),
            metrics,
            reset_done: false,
        })
    }

    /// Resets environment k to episode 0 of scene seed `seeds[k]` and writes every first
    /// observation into `obs` (N × rows × 14).
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: Vec<u64>,
        mut obs: PyReadwriteArray3<'_, f32>,
    ) -> PyResult<()> {
        let n = self.venv.len();
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "{} seeds for {n} environments",
                seeds.len()
            )));
        }
        check_shape("obs", obs.shape(), &[n, self.layout.total_rows(), ROW])?;
        let obs = obs.as_slice_mut().map_err(value_error)?;
        let (cfg, layout) = (&self.cfg, self.layout);
        let (setting, metrics) = (self.setting.as_str(), self.metrics);
        let venv = &mut self.venv;
        let tracks = &mut self.tracks;
        py.detach(|| -> crowdnav::Result<()> {
            venv.replace_all(|k| {
                let mut env = Env::new(cfg.clone(), seeds[k])?;
                env.reset(0)?;
                env.set_recording(metrics);
                Ok(env)
            })?;
            for (track, env) in tracks.iter_mut().zip(venv.envs()) {
                *track = Track {
                    trial: metrics.then(|| TrialRecorder::start(env, setting, "python")),
                    ..Track::default()
                };
            }
            venv.write_inputs(&layout, obs);
            Ok(())
        })
        .map_err(value_error)?;
        self.seeds = seeds;
        self.reset_done = true;
        Ok(())
    }

    /// Steps every environment (NEXT_STEP autoreset, see the module doc), writing into the
    /// caller's arrays: `actions` is `(N,)` int64 discrete actions, or `(N, 2)` float64
    /// holonomic velocities in m/s (each clipped to the robot's speed).
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: &Bound<'_, PyAny>,
        obs: PyReadwriteArray3<'_, f32>,
        rewards: PyReadwriteArray1<'_, f64>,
        terminated: PyReadwriteArray1<'_, bool>,
        truncated: PyReadwriteArray1<'_, bool>,
        outcomes: PyReadwriteArray1<'_, i8>,
    ) -> PyResult<()> {
        let n = self.venv.len();
        let actions = if let Ok(a) = actions.extract::<PyReadonlyArray1<'_, i64>>() {
            check_shape("actions", a.shape(), &[n])?;
            let n_actions = self.venv.envs()[0].action_space().len();
            discrete_actions(a.as_slice().map_err(value_error)?, n_actions)?
        } else if let Ok(v) = actions.extract::<PyReadonlyArray2<'_, f64>>() {
            check_shape("actions", v.shape(), &[n, 2])?;
            v.as_slice()
                .map_err(value_error)?
                .chunks_exact(2)
                .map(|c| Action::Velocity(Vec2::new(c[0], c[1])))
                .collect()
        } else {
            return Err(pyo3::exceptions::PyTypeError::new_err(
                "actions: expected an int64 array (N,) or a float64 array (N, 2)",
            ));
        };
        self.step_all(py, &actions, obs, rewards, terminated, truncated, outcomes)
    }

    /// The info of environment k's last step where its episode ended then (`None`
    /// otherwise): what the single environment's `info()` says at an episode's end (the
    /// outcome's name, trial, seed, time and, with `metrics`, the trial's metrics).
    fn ended_info<'py>(&self, py: Python<'py>, k: usize) -> PyResult<Option<Bound<'py, PyDict>>> {
        let (Some(track), Some(env)) = (self.tracks.get(k), self.venv.envs().get(k)) else {
            return Err(PyValueError::new_err(format!(
                "environment {k}: there are {}",
                self.venv.len()
            )));
        };
        let Some(outcome) = track.outcome else {
            return Ok(None);
        };
        let d = PyDict::new(py);
        d.set_item("outcome", outcome_name(outcome))?;
        d.set_item("trial", env.episode())?;
        d.set_item("seed", self.seeds[k])?;
        d.set_item("time", env.time())?;
        if let Some(trial) = &track.finished {
            d.set_item("metrics", crate::env::metrics_dict(py, trial)?)?;
        }
        Ok(Some(d))
    }

    /// Environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.venv.len()
    }

    /// Observation rows per environment for pedestrians.
    #[getter]
    fn rows(&self) -> usize {
        self.layout.rows
    }

    /// Wall rows after them (0: the paper's observation).
    #[getter]
    fn wall_rows(&self) -> usize {
        self.layout.walls
    }

    /// The episode each environment is in.
    fn episodes(&self) -> Vec<u64> {
        self.venv.envs().iter().map(|e| e.episode()).collect()
    }
}

impl VecCore {
    #[allow(clippy::too_many_arguments)]
    fn step_all(
        &mut self,
        py: Python<'_>,
        actions: &[Action],
        mut obs: PyReadwriteArray3<'_, f32>,
        mut rewards: PyReadwriteArray1<'_, f64>,
        mut terminated: PyReadwriteArray1<'_, bool>,
        mut truncated: PyReadwriteArray1<'_, bool>,
        mut outcomes: PyReadwriteArray1<'_, i8>,
    ) -> PyResult<()> {
        if !self.reset_done {
            return Err(PyRuntimeError::new_err("call reset() before step()"));
        }
        let n = self.venv.len();
        let rows = self.layout.total_rows();
        check_shape("obs", obs.shape(), &[n, rows, ROW])?;
        for (name, shape) in [
            ("rewards", rewards.shape().to_vec()),
            ("terminated", terminated.shape().to_vec()),
            ("truncated", truncated.shape().to_vec()),
            ("outcomes", outcomes.shape().to_vec()),
        ] {
            check_shape(name, &shape, &[n])?;
        }
        let obs = obs.as_slice_mut().map_err(value_error)?;
        let out = Out {
            rewards: rewards.as_slice_mut().map_err(value_error)?,
            terminated: terminated.as_slice_mut().map_err(value_error)?,
            truncated: truncated.as_slice_mut().map_err(value_error)?,
            outcomes: outcomes.as_slice_mut().map_err(value_error)?,
        };
        let layout = self.layout;
        let (setting, metrics) = (self.setting.as_str(), self.metrics);
        let (venv, tracks) = (&mut self.venv, &mut self.tracks);
        py.detach(|| -> crowdnav::Result<()> {
            venv.step_with(actions, tracks, |t, track| {
                track.record(t, setting, metrics)
            })?;
            venv.write_inputs(&layout, obs);
            Ok(())
        })
        .map_err(value_error)?;
        for (k, track) in self.tracks.iter().enumerate() {
            out.rewards[k] = track.reward;
            (out.terminated[k], out.truncated[k]) = ends(track.outcome);
            out.outcomes[k] = outcome_code(track.outcome);
        }
        Ok(())
    }
}
