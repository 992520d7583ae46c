//! `cargo xtask sf-replay FILE.json [--profile pysocialforce|corrected] [--steps N]`: runs a
//! scenario in the PySocialForce golden format and prints `{"positions", "velocities"}` laid
//! out `[frame][agent][2]`, frame 0 being the input.
//!
//! `cargo xtask sf-replay --crowd N [--walls] --write FILE.json [--steps S]` writes the
//! benchmarks' circle-crossing scene of N agents (`socialforce::scenarios::circle_crossing`)
//! in that format instead, for whole-process timings against PySocialForce
//! (`xtask/python/replay_pysocialforce.py`, `docs/perf.md`).

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde::Serialize;
use socialforce::{Profile, ReplayScenario};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario file (its `inputs` and `config` are read).
    #[arg(required_unless_present = "crowd")]
    file: Option<PathBuf>,
    /// Write the benchmarks' circle-crossing scene of this many agents to `--write`
    /// instead of replaying a file.
    #[arg(long, requires = "write", conflicts_with = "file")]
    crowd: Option<usize>,
    /// With `--crowd`: four 10 m walls around the origin.
    #[arg(long, requires = "crowd")]
    walls: bool,
    /// With `--crowd`: where to write the scene.
    #[arg(long, requires = "crowd")]
    write: Option<PathBuf>,
    /// Which profile runs it.
    #[arg(long, value_enum, default_value = "pysocialforce")]
    profile: ProfileArg,
    /// Number of steps (default: the file's `inputs.steps`).
    #[arg(long)]
    steps: Option<usize>,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum ProfileArg {
    Pysocialforce,
    Corrected,
}

#[derive(Serialize)]
struct Output {
    positions: Vec<Vec<[f64; 2]>>,
    velocities: Vec<Vec<[f64; 2]>>,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    if let (Some(n), Some(path)) = (args.crowd, &args.write) {
        return write_crowd(n, args.walls, args.steps.unwrap_or(100), path);
    }
    let file = args.file.as_ref().context("a scenario file is needed")?;
    let text =
        std::fs::read_to_string(file).with_context(|| format!("cannot read {}", file.display()))?;
    let scenario: ReplayScenario = serde_json::from_str(&text)
        .with_context(|| format!("{} is not a scenario in the golden format", file.display()))?;
    let profile = match args.profile {
        ProfileArg::Pysocialforce => Profile::PySocialForce,
        ProfileArg::Corrected => Profile::Corrected,
    };
    let mut sim = scenario
        .build(profile)
        .with_context(|| format!("invalid scenario {}", file.display()))?;
    let steps = args.steps.unwrap_or(scenario.inputs.steps);
    let mut out = Output {
        positions: Vec::with_capacity(steps + 1),
        velocities: Vec::with_capacity(steps + 1),
    };
    let frame = |xs: &[socialforce::Vec2]| xs.iter().map(|v| [v.x, v.y]).collect::<Vec<_>>();
    out.positions.push(frame(sim.positions()));
    out.velocities.push(frame(sim.velocities()));
    for _ in 0..steps {
        sim.step();
        out.positions.push(frame(sim.positions()));
        out.velocities.push(frame(sim.velocities()));
    }
    let stdout = std::io::stdout().lock();
    serde_json::to_writer(stdout, &out).context("cannot write the trajectory")?;
    println!();
    Ok(())
}

/// Writes the circle-crossing scene of `n` agents as a scenario file with PySocialForce's
/// default parameters (no `config`), `steps` steps long.
fn write_crowd(n: usize, walls: bool, steps: usize, path: &std::path::Path) -> Result<()> {
    let scene = socialforce::scenarios::circle_crossing(n, walls);
    let inputs = socialforce::ReplayInputs {
        initial_state: scene
            .agents
            .iter()
            .map(|a| a.to_pysocialforce().to_vec())
            .collect(),
        groups: scene.groups,
        obstacles: scene
            .obstacles
            .iter()
            .map(|s| s.to_pysocialforce())
            .collect(),
        steps,
    };
    let scenario = ReplayScenario {
        inputs,
        config: None,
    };
    let text = serde_json::to_string(&scenario).context("cannot serialise the scene")?;
    crate::eval_cmd::write_atomic(path, text.as_bytes())?;
    eprintln!("wrote {} ({n} agents, {steps} steps)", path.display());
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_written_crowd_replays_as_the_benchmarks_scene() {
        let dir = std::env::temp_dir().join(format!("groupnav-crowd-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let path = dir.join("crowd.json");
        write_crowd(12, true, 7, &path).unwrap();
        let scenario: ReplayScenario =
            serde_json::from_str(&std::fs::read_to_string(&path).unwrap()).unwrap();
        assert_eq!(scenario.inputs.steps, 7);
        let scene = socialforce::scenarios::circle_crossing(12, true);
        assert_eq!(scenario.inputs.groups, scene.groups);
        assert_eq!(scenario.inputs.obstacles.len(), 4);
        let sim = scenario.build(Profile::Corrected).unwrap();
        let want: Vec<_> = scene.agents.iter().map(|a| a.position).collect();
        assert_eq!(sim.positions(), &want[..]);
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
