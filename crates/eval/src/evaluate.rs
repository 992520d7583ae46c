//! Evaluating named policies on every setting: what `cargo xtask eval` and
//! `groupnav.evaluate` report (each policy parsed by [`crate::acting::Choice`]).

use crowdnav::EnvConfig;

use crate::{Choice, Error, Result};

/// What [`evaluate`] reports as it goes.
#[derive(Debug, Clone)]
pub enum Progress {
    /// A policy starts on a setting (`setting policy`).
    Started(String),
    /// One trial finished (from any thread).
    Trial,
}

/// Per-setting reports, their JSON (each with the setting's `env_config`, as
/// `results.json` carries them) and every policy's trials (setting-major:
/// `trials[s · policies + p]`).
pub type Evaluated = (
    Vec<crate::SettingReport>,
    Vec<serde_json::Value>,
    Vec<Vec<crate::Trial>>,
);

/// Runs every policy on the same scenes of every setting: what `cargo xtask eval` and
/// `groupnav.evaluate` report.
/// With `outputs`, every trial also records what the policy computed at each step (its
/// logits or action values, for `--trajectories`).
#[allow(clippy::too_many_arguments)]
pub fn evaluate(
    cfg: &EnvConfig,
    policies: &[Choice],
    settings: &[crate::Setting],
    trials: u64,
    seed: u64,
    reference: &str,
    outputs: bool,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Evaluated> {
    let scenes: Vec<Scenes> = settings
        .iter()
        .map(|s| Scenes {
            what: "setting",
            name: s.name(),
            spec: *s,
            cfg: s.config(cfg),
        })
        .collect();
    evaluate_scenes(
        &scenes, policies, trials, seed, reference, outputs, progress,
    )
}

/// One row group of a report: a setting of a base config, or a scripted scenario.
struct Scenes {
    /// `setting` or `scenario`, for errors.
    what: &'static str,
    name: String,
    spec: crate::Setting,
    cfg: EnvConfig,
}

/// Every policy on the same trials of every entry of `scenes`, every policy checked to fit
/// every entry before anything runs.
fn evaluate_scenes(
    scenes: &[Scenes],
    policies: &[Choice],
    trials: u64,
    seed: u64,
    reference: &str,
    outputs: bool,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Evaluated> {
    for scene in scenes {
        for policy in policies {
            policy.check_fits(&scene.cfg).map_err(|e| match e {
                Error::Model { path, message } => Error::Model {
                    path,
                    message: format!("in {} {}: {message}", scene.what, scene.name),
                },
                e => e,
            })?;
        }
    }
    let (mut reports, mut json, mut all) = (Vec::new(), Vec::new(), Vec::new());
    for scene in scenes {
        let mut runs: Vec<(String, Vec<crate::Trial>)> = Vec::new();
        for policy in policies {
            progress(Progress::Started(format!(
                "{} {}",
                scene.name,
                policy.name()
            )));
            let t = crate::run_config_recording(
                &scene.cfg,
                &scene.name,
                seed,
                trials,
                policy.name(),
                || policy.make(),
                &|| progress(Progress::Trial),
                outputs,
            )?;
            runs.push((policy.name().to_owned(), t));
        }
        let report = crate::SettingReport::named(scene.name.clone(), scene.spec, &runs, reference);
        json.push(report_json(&report, &scene.cfg));
        reports.push(report);
        all.extend(runs.into_iter().map(|(_, t)| t));
    }
    Ok((reports, json, all))
}

/// A setting's report as `results.json` carries it: the report with the setting's
/// `env_config`.
pub fn report_json(report: &crate::SettingReport, env: &EnvConfig) -> serde_json::Value {
    let mut value = serde_json::to_value(report).expect("a report serialises");
    value["env_config"] = serde_json::to_value(env).expect("a config serialises");
    value
}

/// Runs every policy on the same scenes of every scripted scenario (each config as it is,
/// its rows named after its `[scenario]`): what `cargo xtask eval --scenario` and
/// `groupnav.evaluate(scenario=...)` report. Learned models that cannot see walls are
/// refused in scenes with walls, before anything runs.
#[allow(clippy::too_many_arguments)]
pub fn evaluate_scenarios(
    scenarios: &[EnvConfig],
    policies: &[Choice],
    trials: u64,
    seed: u64,
    reference: &str,
    outputs: bool,
    progress: &(dyn Fn(Progress) + Sync),
) -> Result<Evaluated> {
    let scenes: Vec<Scenes> = scenarios
        .iter()
        .map(|c| Scenes {
            what: "scenario",
            name: c
                .scenario
                .as_ref()
                .map_or_else(|| "custom".to_owned(), |s| s.name.clone()),
            spec: crate::Setting {
                grouping: c.humans.grouping,
                n_humans: c.humans.n_humans,
            },
            cfg: c.clone(),
        })
        .collect();
    evaluate_scenes(
        &scenes, policies, trials, seed, reference, outputs, progress,
    )
}
