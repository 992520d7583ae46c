//! `cargo xtask scenarios --setting single|stochastic --humans N --episodes K --seed S
//! [--json] [--render FILE.png]`: samples K scenes and prints their group statistics;
//! `--render` draws one of them.

use std::path::PathBuf;

use anyhow::{Context, Result};
use crowdnav::{EnvConfig, Grouping, ScenarioKind, sample_scene};
use serde::Serialize;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Grouping: one group of everyone, or Poisson group sizes.
    #[arg(long, value_enum, default_value = "stochastic")]
    setting: Setting,
    /// Number of pedestrians.
    #[arg(long, default_value_t = 5)]
    humans: usize,
    /// Number of scenes to sample.
    #[arg(long, default_value_t = 250)]
    episodes: u64,
    /// Master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Circle (the paper's) or square crossing.
    #[arg(long, value_enum, default_value = "circle")]
    scenario: Scenario,
    /// Print JSON instead of text.
    #[arg(long)]
    json: bool,
    /// Draw one scene into this PNG file.
    #[arg(long)]
    render: Option<PathBuf>,
    /// Which episode `--render` draws.
    #[arg(long, default_value_t = 0)]
    episode: u64,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Setting {
    Single,
    Stochastic,
}

#[derive(Clone, Copy, clap::ValueEnum)]
enum Scenario {
    Circle,
    Square,
}

#[derive(Serialize)]
struct Stats {
    setting: &'static str,
    humans: usize,
    episodes: u64,
    seed: u64,
    /// Groups per scene, individuals (groups of one) included: the paper's "# Groups".
    mean_groups: f64,
    /// Groups of two or more per scene.
    mean_multi_member_groups: f64,
    /// Mean size of the groups of two or more.
    mean_multi_member_group_size: f64,
    /// Share of pedestrians who walk in a group of two or more.
    share_in_groups: f64,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let mut cfg = EnvConfig::default();
    cfg.humans.n_humans = args.humans;
    cfg.humans.max_humans = cfg.humans.max_humans.max(args.humans);
    cfg.humans.grouping = match args.setting {
        Setting::Single => Grouping::Single,
        Setting::Stochastic => Grouping::Stochastic,
    };
    cfg.scene.kind = match args.scenario {
        Scenario::Circle => ScenarioKind::CircleCrossing,
        Scenario::Square => ScenarioKind::SquareCrossing,
    };
    cfg.validate().context("invalid scenario settings")?;
    let (mut groups, mut multi, mut multi_members) = (0usize, 0usize, 0usize);
    for episode in 0..args.episodes {
        let scene = sample_scene(&cfg, args.seed, episode)?;
        groups += scene.groups.len();
        for g in scene.multi_member_groups() {
            multi += 1;
            multi_members += g.len();
        }
    }
    let k = args.episodes.max(1) as f64;
    let stats = Stats {
        setting: match args.setting {
            Setting::Single => "single",
            Setting::Stochastic => "stochastic",
        },
        humans: args.humans,
        episodes: args.episodes,
        seed: args.seed,
        mean_groups: groups as f64 / k,
        mean_multi_member_groups: multi as f64 / k,
        mean_multi_member_group_size: if multi > 0 {
            multi_members as f64 / multi as f64
        } else {
            0.0
        },
        share_in_groups: multi_members as f64 / (k * args.humans as f64),
    };
    if args.json {
        println!("{}", serde_json::to_string_pretty(&stats)?);
    } else {
        println!(
            "{} setting, {} pedestrians, {} episodes (seed {}):\n  groups per scene (individuals included): {:.3}\n  groups of 2+ per scene: {:.3}, mean size {:.3}\n  pedestrians in groups of 2+: {:.1} %",
            stats.setting,
            stats.humans,
            stats.episodes,
            stats.seed,
            stats.mean_groups,
            stats.mean_multi_member_groups,
            stats.mean_multi_member_group_size,
            100.0 * stats.share_in_groups
        );
    }
    if let Some(path) = &args.render {
        let scene = sample_scene(&cfg, args.seed, args.episode)?;
        let title = format!(
            "{} setting, {} pedestrians, episode {}",
            stats.setting, args.humans, args.episode
        );
        groupnav_viz::draw_scene(&scene, cfg.humans.radius, &title, path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
