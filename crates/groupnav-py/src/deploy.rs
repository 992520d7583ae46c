//! `ControllerCore`: `groupnav.deploy.Controller`'s core, `groupnav_deploy::Controller`
//! itself (the ROS 2 node's too), so the Python and Rust controllers cannot drift.

use crowdnav::Vec2;
use groupnav_deploy::{Controller, ControllerConfig, Detection, TrackerConfig};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;

use crate::policy::PolicyCore;

/// A controller over a loaded model.
#[pyclass(module = "groupnav._groupnav", unsendable)]
pub struct ControllerCore {
    inner: Controller,
}

fn py_error(e: groupnav_deploy::Error) -> PyErr {
    PyValueError::new_err(e.to_string())
}

#[pymethods]
impl ControllerCore {
    /// A controller acting with `policy` towards `goal`.
    #[new]
    #[pyo3(signature = (policy, goal, speed_scale=0.5, smoothing=0.0, forget_after=1.0))]
    fn new(
        policy: PyRef<'_, PolicyCore>,
        goal: (f64, f64),
        speed_scale: f64,
        smoothing: f64,
        forget_after: f64,
    ) -> PyResult<Self> {
        let cfg = ControllerConfig {
            speed_scale,
            tracker: TrackerConfig {
                smoothing,
                forget_after,
            },
        };
        let inner = Controller::new(
            policy.choice.clone(),
            policy.cfg.clone(),
            Vec2::new(goal.0, goal.1),
            cfg,
        )
        .map_err(py_error)?;
        Ok(Self { inner })
    }

    /// The command `(vx, vy)` for the poses seen at `t`: the robot's `(x, y)` and the
    /// pedestrians as `(track id, x, y)`, in view order.
    fn update(
        &mut self,
        t: f64,
        robot: (f64, f64),
        seen: Vec<(u64, f64, f64)>,
    ) -> PyResult<(f64, f64)> {
        let seen: Vec<Detection> = seen
            .into_iter()
            .map(|(id, x, y)| Detection {
                id,
                position: Vec2::new(x, y),
                velocity: None,
            })
            .collect();
        let v = self
            .inner
            .update(t, Vec2::new(robot.0, robot.1), &seen)
            .map_err(py_error)?;
        Ok((v.x, v.y))
    }

    /// A new goal.
    fn set_goal(&mut self, goal: (f64, f64)) -> PyResult<()> {
        self.inner
            .set_goal(Vec2::new(goal.0, goal.1))
            .map_err(py_error)
    }

    /// The static map: `(points, closed)` polylines in the world frame.
    fn set_walls(&mut self, walls: crate::convert::Polylines) -> PyResult<()> {
        self.inner
            .set_walls(crate::convert::wall_configs(walls))
            .map_err(py_error)
    }

    /// The kept tracks: `(id, t, x, y, vx, vy)` by id.
    fn tracks(&self) -> Vec<(u64, f64, f64, f64, f64, f64)> {
        self.inner
            .tracker()
            .tracks()
            .map(|(id, t)| {
                (
                    id,
                    t.t,
                    t.position.x,
                    t.position.y,
                    t.velocity.x,
                    t.velocity.y,
                )
            })
            .collect()
    }
}
