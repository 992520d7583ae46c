//! Conversions between Rust values and Python ones: outcomes, reward terms, errors, walls.

use crowdnav::{Action, Outcome, RewardTerms};
use pyo3::exceptions::PyValueError;
use pyo3::prelude::*;
use pyo3::types::PyDict;

/// The outcome's name as `results.json` writes it.
pub(crate) fn outcome_name(o: Outcome) -> &'static str {
    match o {
        Outcome::Success => "success",
        Outcome::Collision => "collision",
        Outcome::Timeout => "timeout",
        Outcome::NonFinite => "non_finite",
        Outcome::InvalidAction => "invalid_action",
    }
}

/// Gymnasium's split of an episode's end: a time limit truncates, anything else
/// terminates.
pub(crate) fn ends(o: Option<Outcome>) -> (bool, bool) {
    match o {
        None => (false, false),
        Some(Outcome::Timeout) => (false, true),
        Some(_) => (true, false),
    }
}

/// The outcome as a small code for arrays: 0 none, then the order of [`outcome_name`].
pub(crate) fn outcome_code(o: Option<Outcome>) -> i8 {
    match o {
        None => 0,
        Some(Outcome::Success) => 1,
        Some(Outcome::Collision) => 2,
        Some(Outcome::Timeout) => 3,
        Some(Outcome::NonFinite) => 4,
        Some(Outcome::InvalidAction) => 5,
    }
}

/// The five reward terms as a dict.
pub(crate) fn terms_dict<'py>(py: Python<'py>, t: &RewardTerms) -> PyResult<Bound<'py, PyDict>> {
    let d = PyDict::new(py);
    d.set_item("progress", t.progress)?;
    d.set_item("goal", t.goal)?;
    d.set_item("discomfort", t.discomfort)?;
    d.set_item("collision", t.collision)?;
    d.set_item("group", t.group)?;
    Ok(d)
}

/// Any displayable error as a `ValueError`.
pub(crate) fn value_error(e: impl std::fmt::Display) -> PyErr {
    PyValueError::new_err(e.to_string())
}

/// Discrete action indices checked against `Discrete(n)`; the error names the first one
/// out of range and where it is.
pub(crate) fn discrete_actions(actions: &[i64], n: usize) -> PyResult<Vec<Action>> {
    actions
        .iter()
        .enumerate()
        .map(|(k, &a)| {
            if a < 0 || a as usize >= n {
                let at = if actions.len() > 1 {
                    format!(" (entry {k})")
                } else {
                    String::new()
                };
                return Err(PyValueError::new_err(format!(
                    "action {a}{at} is out of range: Discrete({n}) takes 0..{}",
                    n - 1
                )));
            }
            Ok(Action::Discrete(a as usize))
        })
        .collect()
}

/// A static map from Python: `(points, closed)` polylines as walls.
pub(crate) type Polylines = Vec<(Vec<(f64, f64)>, bool)>;

/// The walls of `Polylines`.
pub(crate) fn wall_configs(walls: Polylines) -> Vec<crowdnav::WallConfig> {
    walls
        .into_iter()
        .map(|(points, closed)| crowdnav::WallConfig {
            points: points.into_iter().map(|(x, y)| [x, y]).collect(),
            closed,
        })
        .collect()
}
