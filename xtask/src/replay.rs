//! `cargo xtask sf-replay FILE.json [--profile pysocialforce|corrected] [--steps N]`: runs a
//! scenario in the PySocialForce golden format and prints `{"positions", "velocities"}` laid
//! out `[frame][agent][2]`, frame 0 being the input.

use std::path::PathBuf;

use anyhow::{Context, Result};
use serde::Serialize;
use socialforce::{Profile, ReplayScenario};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Scenario file (its `inputs` and `config` are read).
    file: PathBuf,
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
    let text = std::fs::read_to_string(&args.file)
        .with_context(|| format!("cannot read {}", args.file.display()))?;
    let scenario: ReplayScenario = serde_json::from_str(&text).with_context(|| {
        format!(
            "{} is not a scenario in the golden format",
            args.file.display()
        )
    })?;
    let profile = match args.profile {
        ProfileArg::Pysocialforce => Profile::PySocialForce,
        ProfileArg::Corrected => Profile::Corrected,
    };
    let mut sim = scenario
        .build(profile)
        .with_context(|| format!("invalid scenario {}", args.file.display()))?;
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
