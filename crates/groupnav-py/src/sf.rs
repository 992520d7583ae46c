//! `SimCore`: the social force simulator behind `groupnav.socialforce.Simulator`
//! (PySocialForce 1.1.2's API). It keeps every frame's `(n, 7)` state
//! `[px, py, vx, vy, gx, gy, tau]` as PySocialForce's `PedState` does, so that
//! `get_states()` returns the same history.

use std::path::Path;

use crowd_geom::{Segment, sample_segment_pysocialforce};
use numpy::{PyArray2, PyArray3, PyReadonlyArray2};
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;
use socialforce::{Agent, Profile, Sim, SocialForceConfig, Vec2};

use crate::convert::value_error;

/// PySocialForce's state columns.
const COLS: usize = 7;

/// A simulator and its history of frames.
#[pyclass(module = "groupnav._groupnav")]
pub struct SimCore {
    sim: Sim,
    tau: Vec<f64>,
    obstacles: Vec<Segment>,
    resolution: f64,
    /// Every frame's state, frame-major (`frames × n × 7`).
    history: Vec<f64>,
}

fn parse_profile(name: &str) -> PyResult<Profile> {
    match name {
        "pysocialforce" => Ok(Profile::PySocialForce),
        "corrected" => Ok(Profile::Corrected),
        _ => Err(PyValueError::new_err(format!(
            "profile = {name:?}: expected \"pysocialforce\" or \"corrected\""
        ))),
    }
}

#[pymethods]
impl SimCore {
    /// `state` `(n, 6)` or `(n, 7)` float64 (`tau` defaults to 0.5), groups as lists of
    /// agent indices, obstacles as `(startx, endx, starty, endy)` segments, an optional
    /// groupnav simulator config (TOML, `configs/socialforce.toml`'s format) and the profile;
    /// `crowd` (corrected profile only) adds the crowd settings of
    /// `SocialForceConfig::crowd` (the cell list, pairs below 10⁻³ m/s² skipped, pair
    /// forces in single precision).
    #[new]
    #[pyo3(signature = (state, groups, obstacles, config_file=None, profile="pysocialforce", crowd=false))]
    fn new(
        state: PyReadonlyArray2<'_, f64>,
        groups: Vec<Vec<usize>>,
        obstacles: Vec<(f64, f64, f64, f64)>,
        config_file: Option<&str>,
        profile: &str,
        crowd: bool,
    ) -> PyResult<Self> {
        let profile = parse_profile(profile)?;
        if crowd && profile != Profile::Corrected {
            return Err(PyValueError::new_err(
                "crowd = True needs profile = \"corrected\": the pysocialforce profile evaluates every pair, as the package does",
            ));
        }
        let mut cfg = match config_file {
            Some(path) => {
                let path = Path::new(path);
                if !path.exists() {
                    return Err(PyFileNotFoundError::new_err(format!(
                        "config file {} does not exist",
                        path.display()
                    )));
                }
                SocialForceConfig::from_toml_file(path).map_err(value_error)?
            }
            None => SocialForceConfig::default(),
        };
        cfg.profile = profile;
        if crowd {
            let crowd = SocialForceConfig::crowd().social_force;
            cfg.social_force.pair_force_epsilon = crowd.pair_force_epsilon;
            cfg.social_force.search = crowd.search;
            cfg.social_force.single_precision = crowd.single_precision;
        }
        let shape = state.shape();
        if shape.len() != 2 || !(shape[1] == 6 || shape[1] >= COLS) {
            return Err(PyValueError::new_err(format!(
                "state has shape {shape:?}, expected (n, 6) or (n, 7): px, py, vx, vy, gx, gy[, tau]"
            )));
        }
        let s = state.as_array();
        let n = shape[0];
        let agents: Vec<Agent> = (0..n)
            .map(|i| {
                Agent::new(
                    Vec2::new(s[[i, 0]], s[[i, 1]]),
                    Vec2::new(s[[i, 2]], s[[i, 3]]),
                    Vec2::new(s[[i, 4]], s[[i, 5]]),
                )
            })
            .collect();
        let tau: Vec<f64> = (0..n)
            .map(|i| if shape[1] >= COLS { s[[i, 6]] } else { 0.5 })
            .collect();
        let obstacles: Vec<Segment> = obstacles
            .iter()
            .map(|o| Segment::from_pysocialforce([o.0, o.1, o.2, o.3]))
            .collect();
        let resolution = cfg.scene.resolution;
        let sim = Sim::new(cfg, &agents, &groups, &obstacles).map_err(value_error)?;
        let mut core = Self {
            sim,
            tau,
            obstacles,
            resolution,
            history: Vec::new(),
        };
        core.record();
        Ok(core)
    }

    /// One step, recording the frame, with the GIL held: a step of a few agents takes a few
    /// microseconds, and releasing the GIL and taking it back again would add to it.
    fn step_once(&mut self) {
        self.sim.step();
        self.record();
    }

    /// Runs `n` steps (the GIL released), recording each frame.
    fn step(&mut self, py: Python<'_>, n: usize) {
        py.detach(|| {
            for _ in 0..n {
                self.sim.step();
                self.record();
            }
        });
    }

    /// The total force on each agent in the current state, `(n, 2)`.
    fn compute_forces<'py>(&mut self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        self.sim.compute_forces();
        let rows: Vec<Vec<f64>> = self
            .sim
            .forces()
            .total
            .iter()
            .map(|f| vec![f.x, f.y])
            .collect();
        vec2_array(py, &rows, 2)
    }

    /// The current state, `(n, 7)`.
    fn state<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray2<f64>>> {
        let n = self.sim.n_agents();
        let last = &self.history[self.history.len() - n * COLS..];
        let rows: Vec<Vec<f64>> = last.chunks_exact(COLS).map(<[f64]>::to_vec).collect();
        vec2_array(py, &rows, COLS)
    }

    /// Every frame, `(frames, n, 7)`: frame 0 is the initial state.
    fn states<'py>(&self, py: Python<'py>) -> PyResult<Bound<'py, PyArray3<f64>>> {
        let n = self.sim.n_agents();
        let frames = self.history.len() / (n * COLS).max(1);
        let array = numpy::PyArray1::from_slice(py, &self.history);
        array.reshape([frames, n, COLS]).map_err(value_error)
    }

    /// Frames recorded (steps + 1).
    fn length(&self) -> usize {
        let n = self.sim.n_agents();
        if n == 0 {
            0
        } else {
            self.history.len() / (n * COLS)
        }
    }

    /// Each obstacle's sample points, `(m, 2)`, as PySocialForce's `EnvState` makes them.
    fn obstacle_points<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyArray2<f64>>>> {
        self.obstacles
            .iter()
            .map(|seg| {
                let rows: Vec<Vec<f64>> = sample_segment_pysocialforce(seg, self.resolution)
                    .iter()
                    .map(|p| vec![p.x, p.y])
                    .collect();
                vec2_array(py, &rows, 2)
            })
            .collect()
    }

    /// Agents.
    #[getter]
    fn n_agents(&self) -> usize {
        self.sim.n_agents()
    }

    /// Seconds per step.
    #[getter]
    fn step_width(&self) -> f64 {
        self.sim.config().scene.step_width
    }

    /// Desired (initial) speeds.
    fn desired_speeds(&self) -> Vec<f64> {
        self.sim.desired_speeds().to_vec()
    }

    /// Speed caps.
    fn max_speeds(&self) -> Vec<f64> {
        self.sim.max_speeds().to_vec()
    }
}

impl SimCore {
    fn record(&mut self) {
        let (p, v, g) = (
            self.sim.positions(),
            self.sim.velocities(),
            self.sim.goals(),
        );
        for i in 0..p.len() {
            self.history.extend_from_slice(&[
                p[i].x,
                p[i].y,
                v[i].x,
                v[i].y,
                g[i].x,
                g[i].y,
                self.tau[i],
            ]);
        }
    }
}

/// Rows of width `w` as an `(n, w)` array (an empty `(0, w)` one for no rows).
fn vec2_array<'py>(
    py: Python<'py>,
    rows: &[Vec<f64>],
    w: usize,
) -> PyResult<Bound<'py, PyArray2<f64>>> {
    if rows.is_empty() {
        return Ok(PyArray2::zeros(py, [0, w], false));
    }
    PyArray2::from_vec2(py, rows).map_err(value_error)
}
