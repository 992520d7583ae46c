//! `PolicyCore`: a shipped model of any kind (the attention actor-critic, SARL, a
//! SocialNCE student) for `groupnav.Policy`: batched acting and the network's outputs from
//! observations, and a robot's command from world-frame positions and velocities (what a
//! tracker gives), computed by the very code the environment's evaluation acts with.

use std::path::Path;
use std::sync::Arc;

use crowdnav::{Env, EnvConfig, Vec2};
use eval::{Agent, Choice};
use numpy::{PyArray1, PyArray2, PyReadonlyArray2, PyReadonlyArray3};
use numpy::{PyArrayMethods, PyUntypedArrayMethods};
use policy::AttentionNet;
use pyo3::exceptions::{PyFileNotFoundError, PyTypeError, PyValueError};
use pyo3::prelude::*;

use crate::convert::value_error;
use crate::env::{ROW, check_shape};

/// A loaded model.
#[pyclass(module = "groupnav._groupnav")]
pub struct PolicyCore {
    pub(crate) choice: Choice,
    agent: Agent,
    pub(crate) cfg: EnvConfig,
    metadata: String,
}

fn metadata_of(path: &Path) -> PyResult<String> {
    let format = policy::sail::file::format_of(path).map_err(value_error)?;
    let extra = if format == policy::sail::file::FORMAT {
        policy::sail::file::load(path).map_err(value_error)?.1.extra
    } else {
        policy::file::load(path).map_err(value_error)?.1.extra
    };
    serde_json::to_string(&extra).map_err(value_error)
}

#[pymethods]
impl PolicyCore {
    /// Loads `path`, a model file of any shipped kind, to act in `world` (or `config`);
    /// `shield` (`""`, or `"=HORIZON,MARGIN"`) puts it behind the safety layer.
    #[new]
    #[pyo3(signature = (path, world="paper", config=None, shield=None))]
    fn new(path: &str, world: &str, config: Option<&str>, shield: Option<&str>) -> PyResult<Self> {
        if !Path::new(path).exists() {
            return Err(PyFileNotFoundError::new_err(format!(
                "model file {path} does not exist"
            )));
        }
        let cfg = crate::world::base(world, config)?;
        let name = match shield {
            Some(params) => format!("learned={path}+shield{params}"),
            None => format!("learned={path}"),
        };
        let choice = Choice::parse(&name, &cfg).map_err(value_error)?;
        Ok(Self {
            agent: choice.make(),
            metadata: metadata_of(Path::new(path))?,
            choice,
            cfg,
        })
    }

    /// The model's name (its Table I row).
    #[getter]
    fn name(&self) -> String {
        self.choice.name().to_owned()
    }

    /// `actor-critic`, `sarl` or `socialnce`.
    #[getter]
    fn kind(&self) -> &'static str {
        match self.choice.unshielded() {
            Choice::Learned { .. } => "actor-critic",
            Choice::Lookahead { .. } => "sarl",
            Choice::Sail { .. } => "socialnce",
            Choice::BuiltIn(_) | Choice::Shielded { .. } => "built-in",
        }
    }

    /// The file's metadata (training config, acting rule, …) as JSON.
    fn metadata_json(&self) -> String {
        self.metadata.clone()
    }

    /// Pedestrian rows the network reads.
    #[getter]
    fn rows(&self) -> usize {
        groupnav_deploy::model_rows(&self.choice, &self.cfg)
    }

    /// Wall rows the network reads after the pedestrian rows (0: it cannot see walls).
    #[getter]
    fn wall_rows(&self) -> usize {
        match self.choice.unshielded() {
            Choice::Learned { net, .. } | Choice::Lookahead { net, .. } => net.config().max_walls,
            _ => 0,
        }
    }

    /// Whether the policy sees walls (a wall-aware network, or a built-in robot).
    #[getter]
    fn sees_walls(&self) -> bool {
        self.choice.sees_walls()
    }

    /// The attention network's outputs for a batch of observations `(B, rows + wall_rows,
    /// 14)`: logits `(B, 81)`, values `(B,)`, attention `(B, rows + wall_rows)`.
    #[allow(clippy::type_complexity)]
    fn forward<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray3<'_, f32>,
    ) -> PyResult<(
        Bound<'py, PyArray2<f32>>,
        Bound<'py, PyArray1<f32>>,
        Bound<'py, PyArray2<f32>>,
    )> {
        let (net, flat) = self.attention_net("forward()")?;
        let (b, out) = forward_batch(py, net, flat, &obs)?;
        let a = net.config().n_actions;
        let m = net.config().rows();
        Ok((
            PyArray1::from_vec(py, out.logits).reshape([b, a])?,
            PyArray1::from_vec(py, out.values),
            PyArray1::from_vec(py, out.attention).reshape([b, m])?,
        ))
    }

    /// Greedy discrete actions of the actor-critic for a batch `(B, rows, 14)`.
    fn act<'py>(
        &self,
        py: Python<'py>,
        obs: PyReadonlyArray3<'_, f32>,
    ) -> PyResult<Bound<'py, PyArray1<i64>>> {
        if matches!(self.choice, Choice::Shielded { .. }) {
            return Err(PyTypeError::new_err(format!(
                "act(obs) cannot apply the shield of `{}`: it needs the world state; use command(robot, goal, pedestrians)",
                self.choice.name()
            )));
        }
        let Choice::Learned { net, flat, .. } = &self.choice else {
            return Err(PyTypeError::new_err(format!(
                "act(obs) needs an actor-critic; `{}` is a {} model, which acts from the world state: use command(robot, goal, pedestrians)",
                self.choice.name(),
                self.kind()
            )));
        };
        let (_, out) = forward_batch(py, net, flat, &obs)?;
        let a = net.config().n_actions;
        let actions: Vec<i64> = out
            .logits
            .chunks_exact(a)
            .map(|l| policy::act::argmax(l) as i64)
            .collect();
        Ok(PyArray1::from_vec(py, actions))
    }

    /// The robot's velocity command (vx, vy) in m/s for the world-frame state: the robot's
    /// `(px, py, vx, vy)`, its goal `(gx, gy)`, each pedestrian's `(px, py, vx, vy)`
    /// (`(k, 4)`; k ≤ rows, or any number for a model that sees walls) and the static map's
    /// walls (polylines of `(x, y)` points, each with whether it is closed); what the
    /// environment's evaluation would do in that state.
    #[pyo3(signature = (robot, goal, pedestrians, walls=Vec::new()))]
    fn command(
        &mut self,
        robot: (f64, f64, f64, f64),
        goal: (f64, f64),
        pedestrians: PyReadonlyArray2<'_, f64>,
        walls: crate::convert::Polylines,
    ) -> PyResult<(f64, f64)> {
        let env = self.observed_env(robot, goal, pedestrians, walls)?;
        let v = groupnav_deploy::command(&mut self.agent, &env).map_err(value_error)?;
        Ok((v.x, v.y))
    }

    /// The value head's V(s) for the world-frame state (`command`'s arguments): the
    /// actor-critic's critic or SARL's value network.
    #[pyo3(signature = (robot, goal, pedestrians, walls=Vec::new()))]
    fn value(
        &mut self,
        robot: (f64, f64, f64, f64),
        goal: (f64, f64),
        pedestrians: PyReadonlyArray2<'_, f64>,
        walls: crate::convert::Polylines,
    ) -> PyResult<f64> {
        let env = self.observed_env(robot, goal, pedestrians, walls)?;
        let (net, flat) = self.attention_net("value()")?;
        let mut input = vec![0f32; net.config().rows() * net.config().input_width()];
        eval::acting::learned::layout(net.config()).write(
            &env,
            &mut Default::default(),
            &mut input,
        );
        Ok(net.forward_with(flat, &input, 1).values[0] as f64)
    }
}

impl PolicyCore {
    /// The attention network and its parameters (the actor-critic's or SARL's), for
    /// `what`, which needs them.
    fn attention_net(&self, what: &str) -> PyResult<(&Arc<AttentionNet>, &Arc<Vec<f32>>)> {
        match self.choice.unshielded() {
            Choice::Learned { net, flat, .. } | Choice::Lookahead { net, flat, .. } => {
                Ok((net, flat))
            }
            _ => Err(PyTypeError::new_err(format!(
                "{what} needs the attention network; `{}` is a {} model",
                self.choice.name(),
                self.kind()
            ))),
        }
    }

    /// An environment in the observed state ([`groupnav_deploy::observed_env`]): k
    /// pedestrians, no groups, the robot at its position and velocity heading for `goal`.
    fn observed_env(
        &self,
        robot: (f64, f64, f64, f64),
        goal: (f64, f64),
        pedestrians: PyReadonlyArray2<'_, f64>,
        walls: crate::convert::Polylines,
    ) -> PyResult<Env> {
        let mut cfg = self.cfg.clone();
        if !walls.is_empty() {
            cfg.scene.walls = crate::convert::wall_configs(walls);
            groupnav_deploy::check_map(&self.choice, &cfg.scene.walls).map_err(value_error)?;
        }
        let k = pedestrians.shape()[0];
        check_shape("pedestrians", pedestrians.shape(), &[k, 4])?;
        let p = pedestrians.as_array();
        let humans: Vec<(Vec2, Vec2)> = (0..k)
            .map(|i| {
                (
                    Vec2::new(p[[i, 0]], p[[i, 1]]),
                    Vec2::new(p[[i, 2]], p[[i, 3]]),
                )
            })
            .collect();
        groupnav_deploy::observed_env(
            &cfg,
            self.rows(),
            groupnav_deploy::reads_nearest(&self.choice),
            (Vec2::new(robot.0, robot.1), Vec2::new(robot.2, robot.3)),
            Vec2::new(goal.0, goal.1),
            &humans,
        )
        .map_err(|e| match e {
            groupnav_deploy::Error::Observation(m) => PyValueError::new_err(m),
            e => value_error(e),
        })
    }
}

/// The network's outputs for a batch of observations `(B, rows, 14)`, the GIL released.
fn forward_batch(
    py: Python<'_>,
    net: &AttentionNet,
    flat: &[f32],
    obs: &PyReadonlyArray3<'_, f32>,
) -> PyResult<(usize, policy::Output)> {
    let b = obs.shape()[0];
    check_shape("obs", obs.shape(), &[b, net.config().rows(), ROW])?;
    let input = obs.as_slice().map_err(value_error)?;
    if let Some(at) = input.iter().position(|x| !x.is_finite()) {
        let (w, rows) = (ROW, net.config().rows());
        return Err(PyValueError::new_err(format!(
            "obs[{}, {}, {}] = {}: observations must be finite",
            at / (w * rows),
            (at / w) % rows,
            at % w,
            input[at]
        )));
    }
    Ok((b, py.detach(|| net.forward_with(flat, input, b))))
}
