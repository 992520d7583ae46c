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
    for setting in settings {
        let c = setting.config(cfg);
        for policy in policies {
            policy.check_fits(&c).map_err(|e| match e {
                Error::Model { path, message } => Error::Model {
                    path,
                    message: format!("in setting {}: {message}", setting.name()),
                },
                e => e,
            })?;
        }
    }
    let (mut reports, mut json, mut all) = (Vec::new(), Vec::new(), Vec::new());
    for setting in settings {
        let mut runs: Vec<(String, Vec<crate::Trial>)> = Vec::new();
        for policy in policies {
            progress(Progress::Started(format!(
                "{} {}",
                setting.name(),
                policy.name()
            )));
            let t = crate::run_setting_recording(
                cfg,
                *setting,
                seed,
                trials,
                policy.name(),
                || policy.make(),
                &|| progress(Progress::Trial),
                outputs,
            )?;
            runs.push((policy.name().to_owned(), t));
        }
        let report = crate::SettingReport::new(*setting, &runs, reference);
        json.push(report_json(&report, &setting.config(cfg)));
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
