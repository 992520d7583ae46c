//! The periodic greedy evaluation every trainer runs on its validation scenes (never Table
//! I's seed): each distinct setting of the run, and per setting its successes, collisions
//! and group intersections.

use crowdnav::EnvConfig;

use crate::{Metric, Policy, Result, Setting, run_setting};

/// One setting's totals: (setting name, successes, collisions, group intersections).
pub type ValidationRow = (String, f64, f64, f64);

/// Runs `trials` trials of seed `seed` of every distinct setting among `configs` (in their
/// order) with the policies `make` builds.
pub fn validate<P: Policy>(
    configs: &[EnvConfig],
    seed: u64,
    trials: u64,
    name: &str,
    make: impl Fn() -> P + Sync,
) -> Result<Vec<ValidationRow>> {
    let mut rows = Vec::new();
    let mut seen = Vec::new();
    for c in configs {
        let setting = Setting {
            grouping: c.humans.grouping,
            n_humans: c.humans.n_humans,
        };
        if seen.contains(&setting) {
            continue;
        }
        seen.push(setting);
        let trials = run_setting(c, setting, seed, trials, name, &make, &|| {})?;
        let total = |m: Metric| {
            trials
                .iter()
                .map(|t| crate::metrics::metric(t, m))
                .sum::<f64>()
        };
        rows.push((
            setting.name(),
            total(Metric::Success),
            total(Metric::Collision),
            total(Metric::GroupIntersections),
        ));
    }
    Ok(rows)
}
