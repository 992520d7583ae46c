//! `VecCore`: N environments stepped together in Rust threads (rayon) with the GIL
//! released, writing observations, rewards and episode ends into arrays the caller
//! preallocated. Gymnasium 1.x's `NEXT_STEP` autoreset: the step that ends an episode
//! returns its final observation; the next call resets that environment to its next
//! episode (its action ignored) and returns the first observation with reward 0.
//!
//! Environment k runs scene seed `seeds[k]`, episodes 0, 1, 2, … — exactly what
//! `gymnasium.vector.SyncVectorEnv` over the single environment does after
//! `reset(seed=s)` (environment k is seeded `s + k`).

use crowdnav::{Action, Env, EnvConfig, Outcome, Vec2};
use numpy::PyUntypedArrayMethods;
use numpy::{PyReadonlyArray1, PyReadonlyArray2, PyReadwriteArray1, PyReadwriteArray3};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use rayon::prelude::*;

use crate::convert::{discrete_actions, ends, outcome_code, value_error};
use crate::env::{ROW, check_shape};

struct Slot {
    env: Env,
    episode: u64,
    needs_reset: bool,
    scratch: Vec<f32>,
}

/// The outputs of one vector step, as slices of the caller's arrays.
struct Out<'a> {
    obs: &'a mut [f32],
    rewards: &'a mut [f64],
    terminated: &'a mut [bool],
    truncated: &'a mut [bool],
    outcomes: &'a mut [i8],
}

/// N environments of one setting.
#[pyclass(module = "groupnav._groupnav")]
pub struct VecCore {
    cfg: EnvConfig,
    slots: Vec<Slot>,
}

#[pymethods]
impl VecCore {
    /// `n_envs` environments of the setting (`EnvCore`'s arguments); call `reset` first.
    #[new]
    #[pyo3(signature = (n_envs, world="paper", config=None, setting=None, humans=None, max_humans=None))]
    fn new(
        n_envs: usize,
        world: &str,
        config: Option<&str>,
        setting: Option<&str>,
        humans: Option<usize>,
        max_humans: Option<usize>,
    ) -> PyResult<Self> {
        if n_envs == 0 {
            return Err(PyValueError::new_err("num_envs = 0: need at least one"));
        }
        let base = crate::world::base(world, config)?;
        let (cfg, _) = crate::world::setting_config(&base, setting, humans, max_humans)?;
        let slots = (0..n_envs)
            .map(|k| {
                Ok(Slot {
                    env: Env::new(cfg.clone(), k as u64).map_err(value_error)?,
                    episode: 0,
                    needs_reset: false,
                    scratch: Vec::new(),
                })
            })
            .collect::<PyResult<Vec<_>>>()?;
        Ok(Self { cfg, slots })
    }

    /// Resets environment k to episode 0 of scene seed `seeds[k]` and writes every first
    /// observation into `obs` (N × rows × 14).
    fn reset(
        &mut self,
        py: Python<'_>,
        seeds: Vec<u64>,
        mut obs: PyReadwriteArray3<'_, f32>,
    ) -> PyResult<()> {
        let n = self.slots.len();
        if seeds.len() != n {
            return Err(PyValueError::new_err(format!(
                "{} seeds for {n} environments",
                seeds.len()
            )));
        }
        check_shape("obs", obs.shape(), &[n, self.rows(), ROW])?;
        let obs = obs.as_slice_mut().map_err(value_error)?;
        let cfg = &self.cfg;
        let width = self.rows() * ROW;
        py.detach(|| {
            self.slots
                .par_iter_mut()
                .zip(obs.par_chunks_mut(width))
                .zip(seeds)
                .try_for_each(|((slot, o), seed)| -> crowdnav::Result<()> {
                    slot.env = Env::new(cfg.clone(), seed)?;
                    slot.env.reset(0)?;
                    slot.episode = 0;
                    slot.needs_reset = false;
                    eval::learned::write_observation(&slot.env, &mut slot.scratch, o);
                    Ok(())
                })
        })
        .map_err(value_error)
    }

    /// Steps every environment with its discrete action (NEXT_STEP autoreset, see the
    /// module doc), writing into the caller's arrays.
    #[allow(clippy::too_many_arguments)]
    fn step(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray1<'_, i64>,
        obs: PyReadwriteArray3<'_, f32>,
        rewards: PyReadwriteArray1<'_, f64>,
        terminated: PyReadwriteArray1<'_, bool>,
        truncated: PyReadwriteArray1<'_, bool>,
        outcomes: PyReadwriteArray1<'_, i8>,
    ) -> PyResult<()> {
        let n = self.slots.len();
        check_shape("actions", actions.shape(), &[n])?;
        let actions = actions.as_slice().map_err(value_error)?;
        let actions = discrete_actions(actions, self.slots[0].env.action_space().len())?;
        self.step_all(py, &actions, obs, rewards, terminated, truncated, outcomes)
    }

    /// As `step`, with holonomic velocities `(N, 2)` in m/s, each clipped to the robot's
    /// speed.
    #[allow(clippy::too_many_arguments)]
    fn step_velocity(
        &mut self,
        py: Python<'_>,
        actions: PyReadonlyArray2<'_, f64>,
        obs: PyReadwriteArray3<'_, f32>,
        rewards: PyReadwriteArray1<'_, f64>,
        terminated: PyReadwriteArray1<'_, bool>,
        truncated: PyReadwriteArray1<'_, bool>,
        outcomes: PyReadwriteArray1<'_, i8>,
    ) -> PyResult<()> {
        let n = self.slots.len();
        check_shape("actions", actions.shape(), &[n, 2])?;
        let v = actions.as_slice().map_err(value_error)?;
        let actions: Vec<Action> = v
            .chunks_exact(2)
            .map(|c| Action::Velocity(Vec2::new(c[0], c[1])))
            .collect();
        self.step_all(py, &actions, obs, rewards, terminated, truncated, outcomes)
    }

    /// Environments.
    #[getter]
    fn num_envs(&self) -> usize {
        self.slots.len()
    }

    /// Observation rows per environment.
    #[getter]
    fn rows(&self) -> usize {
        self.cfg.humans.max_humans
    }

    /// The episode each environment is in.
    fn episodes(&self) -> Vec<u64> {
        self.slots.iter().map(|s| s.episode).collect()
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
        let n = self.slots.len();
        let rows = self.rows();
        check_shape("obs", obs.shape(), &[n, rows, ROW])?;
        for (name, shape) in [
            ("rewards", rewards.shape().to_vec()),
            ("terminated", terminated.shape().to_vec()),
            ("truncated", truncated.shape().to_vec()),
            ("outcomes", outcomes.shape().to_vec()),
        ] {
            check_shape(name, &shape, &[n])?;
        }
        let out = Out {
            obs: obs.as_slice_mut().map_err(value_error)?,
            rewards: rewards.as_slice_mut().map_err(value_error)?,
            terminated: terminated.as_slice_mut().map_err(value_error)?,
            truncated: truncated.as_slice_mut().map_err(value_error)?,
            outcomes: outcomes.as_slice_mut().map_err(value_error)?,
        };
        let width = rows * ROW;
        py.detach(|| {
            self.slots
                .par_iter_mut()
                .zip(actions.par_iter())
                .zip(out.obs.par_chunks_mut(width))
                .zip(out.rewards.par_iter_mut())
                .zip(out.terminated.par_iter_mut())
                .zip(out.truncated.par_iter_mut())
                .zip(out.outcomes.par_iter_mut())
                .try_for_each(
                    |((((((slot, action), o), r), term), trunc), code)| -> crowdnav::Result<()> {
                        let outcome: Option<Outcome> = if slot.needs_reset {
                            slot.episode += 1;
                            slot.env.reset(slot.episode)?;
                            slot.needs_reset = false;
                            *r = 0.0;
                            None
                        } else {
                            let step = slot.env.step(*action)?;
                            *r = step.reward;
                            slot.needs_reset = step.outcome.is_some();
                            step.outcome
                        };
                        (*term, *trunc) = ends(outcome);
                        *code = outcome_code(outcome);
                        eval::learned::write_observation(&slot.env, &mut slot.scratch, o);
                        Ok(())
                    },
                )
        })
        .map_err(value_error)
    }
}
