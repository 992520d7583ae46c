//! Which environment config a Python call names: a world (`paper`, `default`) or a TOML
//! file, then a setting's grouping and pedestrian count, and the observation's row count.

use std::path::Path;

use crowdnav::{EnvConfig, Grouping};
use pyo3::exceptions::{PyFileNotFoundError, PyValueError};
use pyo3::prelude::*;

/// The base config: `config` (a TOML file) if given, else the named world.
pub(crate) fn base(world: &str, config: Option<&str>) -> PyResult<EnvConfig> {
    if let Some(path) = config {
        let path = Path::new(path);
        if !path.exists() {
            return Err(PyFileNotFoundError::new_err(format!(
                "config file {} does not exist",
                path.display()
            )));
        }
        return EnvConfig::from_toml_file(path).map_err(|e| PyValueError::new_err(e.to_string()));
    }
    match world {
        "paper" => Ok(EnvConfig::paper()),
        "default" => Ok(EnvConfig::default()),
        _ => Err(PyValueError::new_err(format!(
            "world = {world:?}: expected \"paper\" or \"default\" (or config=FILE.toml)"
        ))),
    }
}

/// A count argument from Python (`humans`, `max_humans`): `None` stays `None`; a negative
/// value is a `ValueError` that names the argument (never pyo3's bare `OverflowError`).
pub(crate) fn count(name: &str, value: Option<i64>) -> PyResult<Option<usize>> {
    match value {
        Some(v) if v < 0 => Err(PyValueError::new_err(format!(
            "{name} = {v}: must be a count >= 0"
        ))),
        Some(v) => Ok(Some(v as usize)),
        None => Ok(None),
    }
}

/// Parses a grouping name.
pub(crate) fn grouping(name: &str) -> PyResult<Grouping> {
    match name {
        "single" => Ok(Grouping::Single),
        "stochastic" => Ok(Grouping::Stochastic),
        "none" => Ok(Grouping::None),
        _ => Err(PyValueError::new_err(format!(
            "setting = {name:?}: expected \"single\", \"stochastic\" or \"none\""
        ))),
    }
}

/// The config of one setting, as `cargo xtask eval` builds it: `base` with the grouping
/// and count (each `None` keeps the config's), then `max_humans` observation rows.
pub(crate) fn setting_config(
    base: &EnvConfig,
    setting: Option<&str>,
    humans: Option<usize>,
    max_humans: Option<usize>,
) -> PyResult<(EnvConfig, eval::Setting)> {
    let setting = eval::Setting {
        grouping: match setting {
            Some(s) => grouping(s)?,
            None => base.humans.grouping,
        },
        n_humans: humans.unwrap_or(base.humans.n_humans),
    };
    if setting.n_humans == 0 {
        return Err(PyValueError::new_err(
            "humans = 0: need at least one pedestrian",
        ));
    }
    let mut cfg = setting.config(base);
    if let Some(m) = max_humans {
        if m < setting.n_humans {
            return Err(PyValueError::new_err(format!(
                "max_humans = {m} is fewer than the setting's {} pedestrians",
                setting.n_humans
            )));
        }
        cfg.humans.max_humans = m;
    }
    cfg.validate()
        .map_err(|e| PyValueError::new_err(e.to_string()))?;
    Ok((cfg, setting))
}
