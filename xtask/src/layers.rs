//! The layer table of the workspace and its check against `cargo metadata`.
//!
//! A crate may depend (normally, at build time, or as a dev-dependency) only on workspace
//! crates of a strictly lower layer; every member must be in [`LAYERS`] and in the table of
//! `docs/ARCHITECTURE.md` with the same layer; each crate sits at its true layer (one above
//! its highest workspace dependency, L0 without any); and no candle crate may be reachable from the
//! simulation crates.

use std::collections::BTreeMap;
use std::path::Path;
use std::process::Command;

use anyhow::{Context, Result, bail};
use serde_json::Value;

/// Workspace crates and their layers (docs/ARCHITECTURE.md holds the same table).
pub(crate) const LAYERS: &[(&str, u32)] = &[
    ("groupnav-files", 0),
    ("crowd-geom", 0),
    ("socialforce", 1),
    ("crowdnav", 2),
    ("policy", 1),
    ("eval", 3),
    ("groupnav-benches", 3),
    ("trainer", 4),
    ("groupnav-viz", 4),
    ("groupnav-deploy", 4),
    ("groupnav-record", 4),
    ("groupnav-ros", 5),
    ("ppo", 5),
    ("baselines", 5),
    ("groupnav-train", 6),
    ("xtask", 7),
    ("groupnav-py", 7),
];

/// Crates that must never see candle, directly or through any dependency.
const CANDLE_FREE: &[&str] = &["crowd-geom", "socialforce", "crowdnav"];

fn metadata(root: &Path, no_deps: bool) -> Result<Value> {
    let cargo = std::env::var("CARGO").unwrap_or_else(|_| "cargo".into());
    let mut cmd = Command::new(cargo);
    cmd.current_dir(root)
        .args(["metadata", "--format-version", "1"]);
    if no_deps {
        cmd.arg("--no-deps");
    }
    let out = cmd.output().context("cannot run cargo metadata")?;
    if !out.status.success() {
        bail!(
            "cargo metadata failed: {}",
            String::from_utf8_lossy(&out.stderr)
        );
    }
    serde_json::from_slice(&out.stdout).context("cargo metadata printed invalid JSON")
}

/// Layer of each crate in the table of `docs/ARCHITECTURE.md` (rows `| `name` | L<n> | …`).
fn documented_layers(root: &Path) -> Result<BTreeMap<String, u32>> {
    let path = root.join("docs/ARCHITECTURE.md");
    let text = std::fs::read_to_string(&path)
        .with_context(|| format!("cannot read {}", path.display()))?;
    let mut table = BTreeMap::new();
    for line in text.lines() {
        let cells: Vec<&str> = line.split('|').map(str::trim).collect();
        if cells.len() < 4 {
            continue;
        }
        let (name, layer) = (cells[1], cells[2]);
        if let (Some(name), Some(layer)) = (
            name.strip_prefix('`').and_then(|n| n.strip_suffix('`')),
            layer.strip_prefix('L').and_then(|l| l.parse::<u32>().ok()),
        ) {
            table.insert(name.to_owned(), layer);
        }
    }
    Ok(table)
}

/// Runs every layer check; the error lists all violations.
pub(crate) fn check(root: &Path) -> Result<()> {
    let rank: BTreeMap<&str, u32> = LAYERS.iter().copied().collect();
    let documented = documented_layers(root)?;
    let meta = metadata(root, true)?;
    let members: Vec<&Value> = meta["packages"]
        .as_array()
        .context("no packages")?
        .iter()
        .collect();
    let names: Vec<&str> = members.iter().filter_map(|p| p["name"].as_str()).collect();
    let mut problems = Vec::new();
    for (name, layer) in LAYERS {
        match documented.get(*name) {
            Some(l) if l == layer => {}
            Some(l) => problems.push(format!(
                "{name}: layer {layer} in xtask/src/layers.rs, L{l} in docs/ARCHITECTURE.md"
            )),
            None => problems.push(format!(
                "{name}: missing from the table in docs/ARCHITECTURE.md"
            )),
        }
    }
    for package in &members {
        let name = package["name"].as_str().unwrap_or("?");
        let Some(&own) = rank.get(name) else {
            problems.push(format!(
                "{name}: workspace member missing from the layer table"
            ));
            continue;
        };
        let mut highest: Option<u32> = None;
        for dep in package["dependencies"].as_array().into_iter().flatten() {
            let dep_name = dep["name"].as_str().unwrap_or("?");
            if !names.contains(&dep_name) {
                continue;
            }
            let kind = dep["kind"].as_str().unwrap_or("normal");
            let dep_rank = rank.get(dep_name).copied().unwrap_or(u32::MAX);
            highest = highest.max(Some(dep_rank));
            if dep_rank >= own {
                problems.push(format!(
                    "{name} (L{own}) has a {kind} dependency on {dep_name} (L{dep_rank}): only lower layers are allowed"
                ));
            }
        }
        // Each crate sits at its true layer: one above its highest dependency (L0 without).
        let true_layer = highest.map_or(0, |h| h.saturating_add(1));
        if own != true_layer {
            problems.push(format!(
                "{name} is labelled L{own}, but its highest workspace dependency puts it at L{true_layer}"
            ));
        }
    }
    problems.extend(candle_violations(root)?);
    if problems.is_empty() {
        Ok(())
    } else {
        bail!("layer violations:\n  {}", problems.join("\n  "))
    }
}

/// Walks the resolved dependency graph from each candle-free crate.
fn candle_violations(root: &Path) -> Result<Vec<String>> {
    let meta = metadata(root, false)?;
    let nodes = meta["resolve"]["nodes"]
        .as_array()
        .context("no resolve graph")?;
    let name_of = |id: &str| -> String {
        meta["packages"]
            .as_array()
            .and_then(|ps| ps.iter().find(|p| p["id"] == id))
            .and_then(|p| p["name"].as_str())
            .unwrap_or("?")
            .to_owned()
    };
    let deps: BTreeMap<&str, Vec<&str>> = nodes
        .iter()
        .filter_map(|n| {
            let id = n["id"].as_str()?;
            let ds = n["deps"]
                .as_array()?
                .iter()
                .filter(|d| {
                    d["dep_kinds"]
                        .as_array()
                        .is_some_and(|ks| ks.iter().any(|k| k["kind"].is_null()))
                })
                .filter_map(|d| d["pkg"].as_str())
                .collect();
            Some((id, ds))
        })
        .collect();
    let mut problems = Vec::new();
    for id in deps.keys() {
        let name = name_of(id);
        if !CANDLE_FREE.contains(&name.as_str()) {
            continue;
        }
        let mut stack = vec![*id];
        let mut seen = std::collections::BTreeSet::new();
        while let Some(cur) = stack.pop() {
            if !seen.insert(cur) {
                continue;
            }
            let cur_name = name_of(cur);
            if cur_name.starts_with("candle") {
                problems.push(format!(
                    "{name} reaches {cur_name}: the simulation crates must never see candle"
                ));
                break;
            }
            stack.extend(deps.get(cur).into_iter().flatten());
        }
    }
    Ok(problems)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn workspace_respects_its_layers() {
        check(&crate::workspace_root()).unwrap();
    }

    #[test]
    fn architecture_table_is_parsed() {
        let table = documented_layers(&crate::workspace_root()).unwrap();
        assert_eq!(table.get("socialforce"), Some(&1));
        assert_eq!(table.len(), LAYERS.len());
    }
}
