//! Aggregation over trials, t-tests against a reference policy, and Table I in Markdown,
//! LaTeX and CSV.

use std::collections::BTreeMap;
use std::fmt::Write as _;

use serde::Serialize;

use crate::metrics::{Better, Metric, metric};
use crate::stats::{mean, std_dev, welch_t_test};
use crate::{Real, Setting, Trial};

/// One metric of one policy in one setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct MetricSummary {
    /// Mean over the trials where it is defined (time to goal: successful trials only).
    pub mean: Real,
    /// Sample standard deviation over the same trials.
    pub std: Real,
    /// Sum over the trials (what Table I shows for counts).
    pub total: Real,
    /// Trials where it is defined.
    pub n: usize,
    /// Per-trial values, trial 0 first (NaN written as null where undefined).
    pub values: Vec<Real>,
    /// Two-tailed Welch p-value against the reference policy (`None` for the reference).
    pub p_value: Option<Real>,
}

/// One policy in one setting.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct PolicyReport {
    /// Policy name.
    pub policy: String,
    /// Every metric by its key.
    pub metrics: BTreeMap<&'static str, MetricSummary>,
}

/// One setting: every policy on the same trials.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct SettingReport {
    /// E.g. `single/5`.
    pub setting: String,
    /// The setting.
    #[serde(skip)]
    pub spec: Setting,
    /// Trials per policy.
    pub trials: usize,
    /// Policy the t-tests compare against.
    pub reference: String,
    /// In the order given.
    pub policies: Vec<PolicyReport>,
}

impl SettingReport {
    /// Summarises each policy's trials; `reference` (or the first policy, if it is absent)
    /// is the one every other policy is t-tested against.
    pub fn new(spec: Setting, runs: &[(String, Vec<Trial>)], reference: &str) -> Self {
        Self::named(spec.name(), spec, runs, reference)
    }

    /// [`SettingReport::new`] under another name (a scenario's), `spec` giving its
    /// pedestrian count and grouping.
    pub fn named(
        name: String,
        spec: Setting,
        runs: &[(String, Vec<Trial>)],
        reference: &str,
    ) -> Self {
        let reference = runs
            .iter()
            .find(|(name, _)| name == reference)
            .or(runs.first())
            .map_or(String::new(), |(name, _)| name.clone());
        let values =
            |trials: &[Trial], m: Metric| trials.iter().map(|t| metric(t, m)).collect::<Vec<_>>();
        let ref_trials: &[Trial] = runs
            .iter()
            .find(|(n, _)| *n == reference)
            .map_or(&[], |(_, t)| t);
        let policies = runs
            .iter()
            .map(|(name, trials)| {
                let metrics = Metric::ALL
                    .iter()
                    .map(|&m| {
                        let v = values(trials, m);
                        let p_value = (*name != reference)
                            .then(|| welch_t_test(&v, &values(ref_trials, m)).ok().map(|t| t.p))
                            .flatten();
                        let n = v.iter().filter(|x| x.is_finite()).count();
                        let total = v.iter().filter(|x| x.is_finite()).sum();
                        (
                            m.key(),
                            MetricSummary {
                                mean: mean(&v),
                                std: std_dev(&v),
                                total,
                                n,
                                values: v,
                                p_value,
                            },
                        )
                    })
                    .collect();
                PolicyReport {
                    policy: name.clone(),
                    metrics,
                }
            })
            .collect();
        Self {
            setting: name,
            spec,
            trials: runs.first().map_or(0, |(_, t)| t.len()),
            reference,
            policies,
        }
    }
}

/// Table I's columns: header, metric, decimals.
pub(crate) const COLUMNS: [(&str, Metric, usize); 11] = [
    ("Successes", Metric::Success, 0),
    ("Collisions", Metric::Collision, 0),
    ("Timeouts", Metric::Timeout, 0),
    ("Mean time (s)†", Metric::TimeToGoal, 2),
    ("Mean robot vel. (m/s)", Metric::RobotVelocity, 3),
    ("Mean ped. vel. (m/s)", Metric::PedestrianVelocity, 3),
    ("Mean ped. angle (deg)", Metric::PedestrianAngle, 2),
    ("Group intersections", Metric::GroupIntersections, 0),
    ("Individual discomfort", Metric::IndividualDiscomfort, 2),
    ("Ped. social force", Metric::PedestrianSocialForce, 3),
    ("Robot social force", Metric::RobotSocialForce, 3),
];

/// The Francis et al. (2023) table: outcomes, path efficiency, motion quality, safety and
/// comfort, groups.
pub(crate) const FRANCIS: [(&str, Metric, usize); 16] = [
    ("Successes", Metric::Success, 0),
    ("Collisions", Metric::Collision, 0),
    ("Timeouts", Metric::Timeout, 0),
    ("SPL", Metric::Spl, 3),
    ("Path length ratio†", Metric::PathLengthRatio, 3),
    ("Path irregularity (rad/m)", Metric::PathIrregularity, 3),
    ("Time not moving (s)", Metric::TimeNotMoving, 2),
    ("Failures to progress", Metric::FailureToProgress, 0),
    ("Mean accel. (m/s²)", Metric::AccelerationMean, 2),
    ("Max jerk (m/s³)", Metric::JerkMax, 1),
    ("Min TTC (s)‡", Metric::MinTimeToCollision, 2),
    ("Min distance (m)", Metric::MinDistance, 3),
    ("Personal space share", Metric::PersonalSpace, 3),
    (
        "Personal space compliance",
        Metric::PersonalSpaceCompliance,
        3,
    ),
    ("Group space share", Metric::GroupSpaceShare, 3),
    ("Longest group stay (s)", Metric::GroupSpaceLongest, 2),
];

/// The columns of the remaining metrics, for `all`.
const REST: [(&str, Metric, usize); 12] = [
    ("Discomfort frequency", Metric::DiscomfortFrequency, 3),
    ("Min separation (m)", Metric::MinSeparation, 3),
    ("Path length (m)", Metric::PathLength, 2),
    ("Mean jerk (m/s³)", Metric::Jerk, 1),
    ("Max accel. (m/s²)", Metric::AccelerationMax, 2),
    ("Heading change (rad)", Metric::HeadingChange, 2),
    ("Intimate space share", Metric::IntimateSpace, 3),
    ("Social space share", Metric::SocialSpace, 3),
    ("Pedestrian collisions", Metric::CollisionPedestrian, 0),
    ("Wall collisions", Metric::CollisionWall, 0),
    ("# Groups (mean)", Metric::Groups, 3),
    ("Mean time (s)†", Metric::TimeToGoal, 2),
];

/// Which metrics a table shows (`--metrics`); `results.json` always carries all.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub enum Columns {
    /// Table I's eleven (the default).
    #[default]
    Paper,
    /// The field's standard set (Francis et al. 2023, SocNavBench, SPL).
    Francis,
    /// Every metric.
    All,
}

impl Columns {
    /// Parses `paper`, `francis` or `all`.
    pub fn parse(s: &str) -> std::result::Result<Self, String> {
        match s {
            "paper" => Ok(Self::Paper),
            "francis" => Ok(Self::Francis),
            "all" => Ok(Self::All),
            _ => Err(format!("`{s}`: expected paper, francis or all")),
        }
    }

    /// The columns: header, metric, decimals.
    pub fn list(self) -> Vec<(&'static str, Metric, usize)> {
        match self {
            Self::Paper => COLUMNS.to_vec(),
            Self::Francis => FRANCIS.to_vec(),
            Self::All => {
                let mut all = COLUMNS.to_vec();
                for c in FRANCIS.iter().chain(&REST) {
                    if !all.iter().any(|a| a.1 == c.1) {
                        all.push(*c);
                    }
                }
                all
            }
        }
    }
}

/// What a cell shows: the total for counts, the mean otherwise.
pub(crate) fn shown(s: &MetricSummary, m: Metric) -> Real {
    if m.is_count() { s.total } else { s.mean }
}

/// Whether policy `k` has the best value of column `m` in this setting (ties all best).
fn is_best(rep: &SettingReport, k: usize, m: Metric) -> bool {
    let vals: Vec<Real> = rep
        .policies
        .iter()
        .map(|p| shown(&p.metrics[m.key()], m))
        .collect();
    let v = vals[k];
    if !v.is_finite() || rep.policies.len() < 2 {
        return false;
    }
    match m.better() {
        Better::Higher => vals.iter().all(|x| !x.is_finite() || *x <= v),
        Better::Lower => vals.iter().all(|x| !x.is_finite() || *x >= v),
        Better::Neither => false,
    }
}

fn groups_cell(rep: &SettingReport, p: &PolicyReport) -> String {
    match rep.spec.grouping {
        crowdnav::Grouping::Single => "1".to_owned(),
        _ => format!("{:.3}", p.metrics[Metric::Groups.key()].mean),
    }
}

/// Table I in Markdown: best value of each column in bold, `*` where p < 0.05 against the
/// reference policy.
pub fn markdown(reports: &[SettingReport]) -> String {
    markdown_with(reports, Columns::Paper)
}

/// [`markdown`] with the chosen columns.
pub fn markdown_with(reports: &[SettingReport], columns: Columns) -> String {
    let cols = columns.list();
    let mut out = String::new();
    let header: Vec<&str> = ["Method", "# Groups", "# Peds"]
        .into_iter()
        .chain(cols.iter().map(|c| c.0))
        .collect();
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
    for rep in reports {
        for (k, p) in rep.policies.iter().enumerate() {
            let mut cells = vec![
                p.policy.clone(),
                groups_cell(rep, p),
                rep.spec.n_humans.to_string(),
            ];
            for &(_, m, decimals) in &cols {
                let s = &p.metrics[m.key()];
                let mut cell = fmt_num(shown(s, m), decimals);
                if s.p_value.is_some_and(|pv| pv < 0.05) {
                    cell.push('*');
                }
                if is_best(rep, k, m) {
                    cell = format!("**{cell}**");
                }
                cells.push(cell);
            }
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(
        out,
        "\n{} trials per setting; counts are totals over the trials, other columns means per trial. † over successful trials only.{} * p < 0.05 (two-tailed Welch t-test against {}). Bold: best in the setting.",
        reports.first().map_or(0, |r| r.trials),
        if columns == Columns::Paper {
            ""
        } else {
            " ‡ over trials with some pedestrian on a collision course."
        },
        reports.first().map_or("-", |r| r.reference.as_str())
    );
    out
}

/// Table I in LaTeX (a `tabular` to `\input`).
pub fn latex(reports: &[SettingReport]) -> String {
    latex_with(reports, Columns::Paper)
}

/// [`latex`] with the chosen columns.
pub fn latex_with(reports: &[SettingReport], columns: Columns) -> String {
    let cols = columns.list();
    let mut out = String::new();
    let n_cols = 3 + cols.len();
    let _ = writeln!(out, "\\begin{{tabular}}{{|{}}}", "l|".repeat(n_cols));
    let _ = writeln!(out, "\\hline");
    let header: Vec<String> = ["Method", "\\# Groups", "\\# Peds"]
        .into_iter()
        .map(str::to_owned)
        .chain(
            cols.iter()
                .map(|c| c.0.replace('†', "$^\\dagger$").replace('‡', "$^\\ddagger$")),
        )
        .collect();
    let _ = writeln!(out, "{} \\\\ \\hline", header.join(" & "));
    for rep in reports {
        for (k, p) in rep.policies.iter().enumerate() {
            let mut cells = vec![
                p.policy.replace('_', "\\_"),
                groups_cell(rep, p),
                rep.spec.n_humans.to_string(),
            ];
            for &(_, m, decimals) in &cols {
                let s = &p.metrics[m.key()];
                let mut cell = fmt_num(shown(s, m), decimals);
                if is_best(rep, k, m) {
                    cell = format!("\\textbf{{{cell}}}");
                }
                if s.p_value.is_some_and(|pv| pv < 0.05) {
                    cell.push_str("$^*$");
                }
                cells.push(cell);
            }
            let _ = writeln!(out, "{} \\\\", cells.join(" & "));
        }
        let _ = writeln!(out, "\\hline");
    }
    let _ = writeln!(out, "\\end{{tabular}}");
    out
}

/// The scenario suite's table in Markdown: one row per (scenario, policy), with the
/// outcomes split by what was hit, time to goal, path length and group intersections.
pub fn scenario_markdown(reports: &[SettingReport]) -> String {
    let cols: [(&str, Metric, usize, bool); 8] = [
        ("Success", Metric::Success, 0, true),
        ("Coll. (people)", Metric::CollisionPedestrian, 0, true),
        ("Coll. (walls)", Metric::CollisionWall, 0, true),
        ("Timeout", Metric::Timeout, 0, true),
        ("Time to goal (s)†", Metric::TimeToGoal, 2, false),
        ("Path length (m)", Metric::PathLength, 2, false),
        ("Group intersections", Metric::GroupIntersections, 0, true),
        ("Min. separation (m)", Metric::MinSeparation, 2, false),
    ];
    let mut out = String::from("| Scenario | Method |");
    for c in &cols {
        let _ = write!(out, " {} |", c.0);
    }
    let _ = writeln!(out, "\n|{}", "---|".repeat(cols.len() + 2));
    for rep in reports {
        for (k, p) in rep.policies.iter().enumerate() {
            let _ = write!(out, "| {} | {} |", rep.setting, p.policy);
            for &(_, m, decimals, total) in &cols {
                let s = &p.metrics[m.key()];
                let mut cell = fmt_num(if total { s.total } else { s.mean }, decimals);
                if is_best(rep, k, m) {
                    cell = format!("**{cell}**");
                }
                let _ = write!(out, " {cell} |");
            }
            out.push('\n');
        }
    }
    let _ = writeln!(
        out,
        "\n{} trials per scenario and policy; counts are totals over the trials, other columns means per trial († over successful trials only). Bold: best in the scenario.",
        reports.first().map_or(0, |r| r.trials)
    );
    out
}

/// Table I as CSV: one row per (setting, policy), each column's value and p-value.
pub fn csv(reports: &[SettingReport]) -> String {
    csv_with(reports, Columns::Paper)
}

/// [`csv`] with the chosen columns.
pub fn csv_with(reports: &[SettingReport], columns: Columns) -> String {
    let cols = columns.list();
    let mut out = String::from("method,setting,groups,pedestrians");
    for &(_, m, _) in &cols {
        let key = m.key().trim_start_matches("eval/");
        let _ = write!(out, ",{key},{key}_p");
    }
    out.push('\n');
    for rep in reports {
        for p in &rep.policies {
            let _ = write!(
                out,
                "{},{},{},{}",
                p.policy,
                rep.setting,
                groups_cell(rep, p),
                rep.spec.n_humans
            );
            for &(_, m, _) in &cols {
                let s = &p.metrics[m.key()];
                let pv = s.p_value.map_or(String::new(), |v| format!("{v:.6}"));
                let _ = write!(out, ",{},{pv}", shown(s, m));
            }
            out.push('\n');
        }
    }
    out
}

pub(crate) fn fmt_num(v: Real, decimals: usize) -> String {
    if v.is_finite() {
        format!("{v:.decimals$}")
    } else {
        "–".to_owned()
    }
}
