//! `EnvCore`: one environment, what `groupnav.GroupCrossingEnv` steps. Observations are
//! written into NumPy arrays the caller owns (no copy); the episode is recorded so that its
//! end reports the per-trial metrics of `cargo xtask eval`.

use crowdnav::{Action, Env, EnvConfig, Step, Vec2};
use eval::TrialRecorder;
use numpy::{PyArray2, PyReadwriteArray1, PyReadwriteArray2};
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyRuntimeError, PyValueError};
use pyo3::prelude::*;
use pyo3::types::PyDict;

use crate::convert::{discrete_actions, outcome_name, terms_dict, value_error};

/// Width of one observation row: the 13 rotated joint-state features, then the mask.
pub(crate) const ROW: usize = crowdnav::input::ROTATED_ROW;

/// Checks that `shape` is `want`, naming the array.
pub(crate) fn check_shape(name: &str, shape: &[usize], want: &[usize]) -> PyResult<()> {
    if shape != want {
        return Err(PyValueError::new_err(format!(
            "{name} has shape {shape:?}, expected {want:?}"
        )));
    }
    Ok(())
}

/// A finished trial's metrics as a dict under `cargo xtask eval`'s keys (without `eval/`);
/// an undefined metric (time to goal without success) is None, as JSON's null.
pub(crate) fn metrics_dict<'py>(
    py: Python<'py>,
    trial: &eval::Trial,
) -> PyResult<Bound<'py, PyDict>> {
    let m = PyDict::new(py);
    for (metric, value) in eval::trial_metrics(trial) {
        let value = (!value.is_nan()).then_some(value);
        m.set_item(metric.key().trim_start_matches("eval/"), value)?;
    }
    Ok(m)
}

/// One environment of one setting.
#[pyclass(module = "groupnav._groupnav")]
pub struct EnvCore {
    cfg: EnvConfig,
    setting: String,
    env: Env,
    seed: u64,
    scratch: crowdnav::InputScratch,
    /// What `observe` writes: the paper's rows, or wall rows after them (`max_walls > 0`).
    layout: crowdnav::InputLayout,
    trial: Option<TrialRecorder>,
    last: Option<Step>,
}

#[pymethods]
impl EnvCore {
    /// `world` (`paper` or `default`) or `config` (a TOML file), then the setting's
    /// grouping and pedestrian count (None keeps the config's) and the observation's rows;
    /// `max_walls > 0` adds that many wall rows (`wall-rows/1`, what a wall-aware network
    /// reads: the nearest `max_humans` pedestrians, then the nearest wall pieces).
    #[new]
    #[pyo3(signature = (world="paper", config=None, setting=None, humans=None, max_humans=None, seed=0, scenario=None, max_walls=0))]
    #[allow(clippy::too_many_arguments)]
    fn new(
        world: &str,
        config: Option<&str>,
        setting: Option<&str>,
        humans: Option<i64>,
        max_humans: Option<i64>,
        seed: u64,
        scenario: Option<&str>,
        max_walls: i64,
    ) -> PyResult<Self> {
        let humans = crate::world::count("humans", humans)?;
        let max_humans = crate::world::count("max_humans", max_humans)?;
        let max_walls = crate::world::count("max_walls", Some(max_walls))?.unwrap_or(0);
        let (cfg, setting, layout) = crate::world::resolve_rows(
            world, config, scenario, setting, humans, max_humans, max_walls,
        )?;
        let mut env = Env::new(cfg.clone(), seed).map_err(value_error)?;
        env.reset(0).map_err(value_error)?;
        Ok(Self {
            layout,
            cfg,
            setting,
            env,
            seed,
            scratch: Default::default(),
            trial: None,
            last: None,
        })
    }

    /// Starts episode `episode` of scene seed `seed`: trial `episode` of
    /// `cargo xtask eval --seed seed`.
    fn reset(&mut self, seed: u64, episode: u64) -> PyResult<()> {
        if seed != self.seed {
            self.env = Env::new(self.cfg.clone(), seed).map_err(value_error)?;
            self.seed = seed;
        }
        self.env.reset(episode).map_err(value_error)?;
        self.env.set_recording(true);
        self.trial = Some(TrialRecorder::start(&self.env, &self.setting, "python"));
        self.last = None;
        Ok(())
    }

    /// Steps with discrete action `index` (0 stops; then 1 + rotation·speeds + speed).
    /// Returns the reward and the outcome's name if the step ended the episode.
    fn step(&mut self, index: i64) -> PyResult<(f64, Option<&'static str>)> {
        let action = discrete_actions(&[index], self.env.action_space().len())?;
        self.apply(action[0])
    }

    /// Steps with the holonomic velocity (vx, vy) in m/s, clipped to the robot's speed.
    fn step_velocity(&mut self, vx: f64, vy: f64) -> PyResult<(f64, Option<&'static str>)> {
        self.apply(Action::Velocity(Vec2::new(vx, vy)))
    }

    /// Writes the observation (rows × 14, float32, C order) into `out`.
    fn observe(&mut self, mut out: PyReadwriteArray2<'_, f32>) -> PyResult<()> {
        check_shape("out", out.shape(), &[self.layout.total_rows(), ROW])?;
        let slice = out.as_slice_mut().map_err(value_error)?;
        self.layout.write(&self.env, &mut self.scratch, slice);
        Ok(())
    }

    /// Writes the world-frame states: the robot's 9 values `[px, py, vx, vy, r, gx, gy,
    /// v_pref, theta]` and each pedestrian slot's `[px, py, vx, vy, r]` (zeros past the
    /// real pedestrians).
    fn observe_raw(
        &self,
        mut robot: PyReadwriteArray1<'_, f32>,
        mut humans: PyReadwriteArray2<'_, f32>,
    ) -> PyResult<()> {
        check_shape("robot", robot.shape(), &[crowdnav::ROBOT_STATE_LEN])?;
        check_shape(
            "humans",
            humans.shape(),
            &[self.slots(), crowdnav::HUMAN_STATE_LEN],
        )?;
        self.env.write_raw(
            robot.as_slice_mut().map_err(value_error)?,
            humans.as_slice_mut().map_err(value_error)?,
        );
        Ok(())
    }

    /// The last step's details: time, outcome, the reward's terms, group-space entries,
    /// and, once the episode is over, the trial's metrics (`cargo xtask eval`'s keys).
    fn info<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyDict>> {
        let d = PyDict::new(py);
        d.set_item("time", self.env.time())?;
        d.set_item("trial", self.env.episode())?;
        d.set_item("seed", self.seed)?;
        d.set_item("outcome", self.env.outcome().map(outcome_name))?;
        if let Some(step) = &self.last {
            d.set_item("reward_terms", terms_dict(py, &step.terms)?)?;
        }
        if let (Some(record), Some(_)) = (self.env.record(), &self.last) {
            d.set_item("group_entries", record.group_entries.clone())?;
            d.set_item("discomfort_events", record.discomfort_events)?;
            let nearest = record
                .human_distances
                .iter()
                .copied()
                .fold(f64::INFINITY, f64::min);
            d.set_item("min_distance", nearest)?;
        }
        if self.last.is_none() && !self.cfg.scene.walls.is_empty() {
            d.set_item("walls", self.walls_list())?;
        }
        if let Some(hit) = self.env.hit() {
            d.set_item(
                "hit",
                match hit {
                    crowdnav::Hit::Pedestrian(_) => "pedestrian",
                    crowdnav::Hit::Wall(_) => "wall",
                },
            )?;
        }
        if let (Some(outcome), Some(trial)) = (self.env.outcome(), &self.trial) {
            let trial = trial.clone().finish(outcome);
            d.set_item("metrics", metrics_dict(py, &trial)?)?;
        }
        Ok(d)
    }

    /// The world-frame state in float64, as a tracker would give it: the robot's
    /// `(px, py, vx, vy)`, its goal `(gx, gy)` and the pedestrians' `(n, 4)`
    /// `[px, py, vx, vy]`.
    #[allow(clippy::type_complexity)]
    fn world_state<'py>(
        &self,
        py: Python<'py>,
    ) -> PyResult<((f64, f64, f64, f64), (f64, f64), Bound<'py, PyArray2<f64>>)> {
        let r = self.env.robot();
        let rows: Vec<Vec<f64>> = self
            .env
            .human_positions()
            .iter()
            .zip(self.env.human_velocities())
            .map(|(p, v)| vec![p.x, p.y, v.x, v.y])
            .collect();
        Ok((
            (r.position.x, r.position.y, r.velocity.x, r.velocity.y),
            (r.goal.x, r.goal.y),
            PyArray2::from_vec2(py, &rows).map_err(value_error)?,
        ))
    }

    /// The current state drawn by groupnav's renderer (`cargo xtask render`'s frames):
    /// a `(height, width, 3)` uint8 RGB image.
    #[pyo3(signature = (width=600, height=620))]
    fn render<'py>(
        &self,
        py: Python<'py>,
        width: u32,
        height: u32,
    ) -> PyResult<Bound<'py, numpy::PyArray3<u8>>> {
        if !(64..=4096).contains(&width) || !(64..=4096).contains(&height) {
            return Err(PyValueError::new_err(format!(
                "render size {width} x {height}: each side must be in 64..=4096 pixels"
            )));
        }
        let trial = self
            .trial
            .as_ref()
            .ok_or_else(|| PyRuntimeError::new_err("call reset() before render()"))?
            .trial();
        let k = trial.steps.len().checked_sub(1);
        let pixels = py
            .detach(|| groupnav_viz::frame_rgb(trial, k, width, height))
            .map_err(value_error)?;
        numpy::PyArray1::from_vec(py, pixels).reshape([height as usize, width as usize, 3])
    }

    /// The discrete actions' velocities, `(n_actions, 2)` in m/s (world frame).
    fn action_velocities<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let space = self.env.action_space();
        let rows: Vec<Vec<f64>> = (0..space.len())
            .map(|k| {
                let v = space.velocity(k).expect("in range");
                vec![v.x, v.y]
            })
            .collect();
        PyArray2::from_vec2(py, &rows).map_err(value_error)
    }

    /// The walls as segments, `(n, 4)` float32 `[x1, y1, x2, y2]` in the world frame (zero
    /// rows without walls).
    fn walls<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f32>>> {
        let rows: Vec<Vec<f32>> = self
            .walls_list()
            .into_iter()
            .map(|s| s.map(|x| x as f32).to_vec())
            .collect();
        if rows.is_empty() {
            return numpy::PyArray1::<f32>::zeros(py, 0, false).reshape([0, 4]);
        }
        PyArray2::from_vec2(py, &rows).map_err(value_error)
    }

    /// The environment config as JSON (every field, defaults included).
    fn config_json(&self) -> PyResult<String> {
        serde_json::to_string(&self.cfg).map_err(value_error)
    }

    /// Observation rows for pedestrians (their slots; with wall rows, the nearest).
    #[getter]
    fn rows(&self) -> usize {
        self.layout.rows
    }

    /// Pedestrian slots of the raw observation.
    #[getter]
    fn slots(&self) -> usize {
        self.cfg.humans.max_humans
    }

    /// Wall rows after them (0: the paper's observation).
    #[getter]
    fn wall_rows(&self) -> usize {
        self.layout.walls
    }

    /// Real pedestrians.
    #[getter]
    fn n_humans(&self) -> usize {
        self.cfg.humans.n_humans
    }

    /// Discrete actions.
    #[getter]
    fn n_actions(&self) -> usize {
        self.env.action_space().len()
    }

    /// The robot's preferred (and maximum) speed in m/s.
    #[getter]
    fn v_pref(&self) -> f64 {
        self.cfg.robot.v_pref
    }

    /// Seconds per step.
    #[getter]
    fn time_step(&self) -> f64 {
        self.cfg.scene.time_step
    }

    /// The setting's name, e.g. `stochastic/10`.
    #[getter]
    fn setting(&self) -> String {
        self.setting.clone()
    }

    /// Whether the current episode has ended.
    #[getter]
    fn done(&self) -> bool {
        self.env.outcome().is_some()
    }
}

impl EnvCore {
    /// The walls' segments `[x1, y1, x2, y2]`.
    fn walls_list(&self) -> Vec<[f64; 4]> {
        self.env
            .walls()
            .segments()
            .iter()
            .map(|s| [s.start.x, s.start.y, s.end.x, s.end.y])
            .collect()
    }

    fn apply(&mut self, action: Action) -> PyResult<(f64, Option<&'static str>)> {
        if self.trial.is_none() {
            return Err(PyRuntimeError::new_err("call reset() before step()"));
        }
        if self.env.outcome().is_some() {
            return Err(PyRuntimeError::new_err(
                "the episode is over (terminated or truncated): call reset() before step(), as Gymnasium requires",
            ));
        }
        let step = self.env.step(action).map_err(value_error)?;
        if let Some(trial) = &mut self.trial {
            trial.push(&self.env, action, None);
        }
        self.last = Some(step);
        Ok((step.reward, step.outcome.map(outcome_name)))
    }
}
