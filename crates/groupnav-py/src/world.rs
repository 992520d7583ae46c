//! Which environment config a Python call names: a world (`paper`, `default`) or a TOML
//! file, then a setting's grouping and pedestrian count, and the observation's row count;
//! or a scripted scenario of the suite (embedded) or from a file.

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

/// A scenario's config: a suite name (the embedded `configs/scenarios/NAME.toml`) or the
/// path of a scenario file.
pub(crate) fn scenario(name: &str) -> PyResult<EnvConfig> {
    if name.ends_with(".toml") {
        return base("default", Some(name));
    }
    let file = format!("configs/scenarios/{name}.toml");
    let Some((_, bytes)) = crate::shipped::FILES.iter().find(|(p, _)| *p == file) else {
        let names: Vec<&str> = crowdnav::suite::names().collect();
        return Err(PyValueError::new_err(format!(
            "scenario = {name:?}: not in the suite ({}), nor a .toml file",
            names.join(", ")
        )));
    };
    let text = std::str::from_utf8(bytes).map_err(|e| PyValueError::new_err(e.to_string()))?;
    EnvConfig::from_toml_str(text, Path::new(&file))
        .map_err(|e| PyValueError::new_err(e.to_string()))
}

/// The config and the name of what a Python call names: `scenario` if given (its own
/// pedestrians; `max_humans` may widen the observation), else the world or file with a
/// setting ([`setting_config`]).
pub(crate) fn resolve(
    world: &str,
    config: Option<&str>,
    scenario_name: Option<&str>,
    setting: Option<&str>,
    humans: Option<usize>,
    max_humans: Option<usize>,
) -> PyResult<(EnvConfig, String)> {
    let Some(name) = scenario_name else {
        let base = base(world, config)?;
        let (cfg, setting) = setting_config(&base, setting, humans, max_humans)?;
        return Ok((cfg, setting.name()));
    };
    if config.is_some() {
        return Err(PyValueError::new_err(
            "give scenario= or config=, not both (a scenario file is a config: scenario=\"FILE.toml\")",
        ));
    }
    let mut cfg = scenario(name)?;
    if let Some(m) = max_humans {
        if m < cfg.humans.n_humans {
            return Err(PyValueError::new_err(format!(
                "max_humans = {m} is fewer than the scenario's {} pedestrian slots",
                cfg.humans.n_humans
            )));
        }
        cfg.humans.max_humans = m;
    }
    let label = cfg
        .scenario
        .as_ref()
        .map_or_else(|| name.to_owned(), |s| s.name.clone());
    Ok((cfg, label))
}

/// [`resolve`] for an observation of `max_walls` wall rows: with walls (`wall-rows/1`) the
/// pedestrian rows read the nearest `max_humans`, so the rows may be fewer than the
/// pedestrians and the config keeps its own slots; without, exactly [`resolve`].
#[allow(clippy::too_many_arguments)]
pub(crate) fn resolve_rows(
    world: &str,
    config: Option<&str>,
    scenario_name: Option<&str>,
    setting: Option<&str>,
    humans: Option<usize>,
    max_humans: Option<usize>,
    max_walls: usize,
) -> PyResult<(EnvConfig, String, crowdnav::InputLayout)> {
    if max_walls == 0 {
        let (cfg, name) = resolve(world, config, scenario_name, setting, humans, max_humans)?;
        let layout = crowdnav::InputLayout::of_env(&cfg);
        return Ok((cfg, name, layout));
    }
    let (cfg, name) = resolve(world, config, scenario_name, setting, humans, None)?;
    let rows = max_humans.unwrap_or(cfg.humans.max_humans);
    Ok((cfg, name, crowdnav::InputLayout::wall_rows(rows, max_walls)))
}

/// The scenario suite's names, in the suite's order (Francis et al.'s, then the group
/// stressors).
#[pyfunction]
pub(crate) fn scenario_names() -> Vec<&'static str> {
    crowdnav::suite::names().collect()
}
