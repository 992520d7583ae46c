//! The paper's Table I (its published numbers, `data/paper_table1.csv`) and our results
//! beside it, cell by cell.

use std::fmt::Write as _;

use crowdnav::Grouping;

use crate::report::{COLUMNS, fmt_num, shown};
use crate::{Real, Setting, SettingReport};

/// One row of the paper's Table I.
#[derive(Debug, Clone, PartialEq)]
pub struct PaperRow {
    /// The paper's method name, e.g. `SocialNCE (w/o CL)`.
    pub method: String,
    /// Its setting.
    pub setting: Setting,
    /// The 11 columns of Table I, in its order (successes … robot social force).
    pub values: [Real; 11],
}

const CSV: &str = include_str!("../data/paper_table1.csv");

/// The paper's 16 rows (4 methods × 4 settings).
pub fn paper_rows() -> Vec<PaperRow> {
    CSV.lines()
        .skip(1)
        .filter(|l| !l.trim().is_empty())
        .map(|line| {
            let cells: Vec<&str> = line.split(',').collect();
            let num = |k: usize| {
                cells[k]
                    .parse::<Real>()
                    .expect("the shipped CSV is numeric")
            };
            let groups = num(1);
            let setting = Setting {
                grouping: if groups == 1.0 {
                    Grouping::Single
                } else {
                    Grouping::Stochastic
                },
                n_humans: num(2) as usize,
            };
            let mut values = [0.0; 11];
            for (k, v) in values.iter_mut().enumerate() {
                *v = num(3 + k);
            }
            PaperRow {
                method: cells[0].to_owned(),
                setting,
                values,
            }
        })
        .collect()
}

/// The paper's method for one of our model names.
pub fn paper_method(policy: &str) -> Option<&'static str> {
    match policy {
        "group-aware" => Some("Group-Aware (ours)"),
        "sarl" => Some("SARL"),
        "socialnce-nocl" => Some("SocialNCE (w/o CL)"),
        "socialnce" => Some("SocialNCE"),
        _ => None,
    }
}

fn paper_value(rows: &[PaperRow], policy: &str, setting: Setting, k: usize) -> Option<Real> {
    let method = paper_method(policy)?;
    rows.iter()
        .find(|r| r.method == method && r.setting == setting)
        .map(|r| r.values[k])
}

/// Markdown: per setting, each policy's row with every cell `ours (paper)` (`–` where the
/// paper has no such row), `*` where p < 0.05 against the reference policy.
pub fn markdown_beside_paper(reports: &[SettingReport]) -> String {
    let rows = paper_rows();
    let mut out = String::new();
    let header: Vec<&str> = ["Setting", "Method"]
        .into_iter()
        .chain(COLUMNS.iter().map(|c| c.0))
        .collect();
    let _ = writeln!(out, "| {} |", header.join(" | "));
    let _ = writeln!(out, "|{}", "---|".repeat(header.len()));
    for rep in reports {
        for p in &rep.policies {
            let mut cells = vec![rep.setting.clone(), p.policy.clone()];
            for (k, (_, m, decimals)) in COLUMNS.iter().enumerate() {
                let s = &p.metrics[m.key()];
                let mut cell = fmt_num(shown(s, *m), *decimals);
                if s.p_value.is_some_and(|pv| pv < 0.05) {
                    cell.push('*');
                }
                let paper = paper_value(&rows, &p.policy, rep.spec, k)
                    .map_or("–".to_owned(), |v| fmt_num(v, *decimals));
                cells.push(format!("{cell} ({paper})"));
            }
            let _ = writeln!(out, "| {} |", cells.join(" | "));
        }
    }
    let _ = writeln!(
        out,
        "\nOurs (paper's Table I, 250 trials per setting). Ours: {} trials per setting; counts are totals, other columns means per trial; † successful trials only. * p < 0.05, two-tailed Welch t-test against {}.",
        reports.first().map_or(0, |r| r.trials),
        reports.first().map_or("-", |r| r.reference.as_str())
    );
    out
}

/// CSV in long form: setting, method, metric, ours, paper (empty where it has none),
/// p-value against the reference.
pub fn csv_beside_paper(reports: &[SettingReport]) -> String {
    let rows = paper_rows();
    let mut out = String::from("setting,method,metric,ours,paper,p_value\n");
    for rep in reports {
        for p in &rep.policies {
            for (k, (_, m, _)) in COLUMNS.iter().enumerate() {
                let s = &p.metrics[m.key()];
                let paper = paper_value(&rows, &p.policy, rep.spec, k)
                    .map_or(String::new(), |v| v.to_string());
                let pv = s.p_value.map_or(String::new(), |v| format!("{v:.6}"));
                let _ = writeln!(
                    out,
                    "{},{},{},{},{paper},{pv}",
                    rep.setting,
                    p.policy,
                    m.key(),
                    shown(s, *m)
                );
            }
        }
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_papers_table_has_four_methods_in_four_settings() {
        let rows = paper_rows();
        assert_eq!(rows.len(), 16);
        for policy in ["group-aware", "sarl", "socialnce-nocl", "socialnce"] {
            for s in Setting::PAPER {
                let v = paper_value(&rows, policy, s, 0).unwrap();
                assert!(v > 100.0 && v <= 250.0, "{policy} {s:?}: {v}");
                // Successes + collisions + timeouts = 250 trials.
                let total: Real = (0..3)
                    .map(|k| paper_value(&rows, policy, s, k).unwrap())
                    .sum();
                assert_eq!(total, 250.0, "{policy} {}", s.name());
            }
        }
        assert_eq!(
            paper_value(&rows, "group-unaware", Setting::PAPER[0], 0),
            None
        );
        // Spot check: the paper's group-aware policy in single/10 succeeds 232 times.
        assert_eq!(
            paper_value(&rows, "group-aware", Setting::PAPER[1], 0),
            Some(232.0)
        );
    }
}
