//! `cargo xtask scenarios`: the scenario suite and the paper's crossings.
//! `--list` lists the suite; `--scenario NAME --render FILE.png` draws a scene of one;
//! `--scenario NAME|all --check` runs its episodes with ORCA and the straight robot in both
//! simulator profiles and fails if a pedestrian's move crosses a wall at any step;
//! `--setting single|stochastic --humans N [--scenario circle|square]` prints the group
//! statistics of K sampled crossings (`--json`), `--render` draws one.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use crowdnav::{Env, EnvConfig, Grouping, Outcome, ScenarioKind, policies, sample_scene, suite};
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
    /// `circle` (the paper's crossing), `square`, a suite scenario's name
    /// (`configs/scenarios/NAME.toml`), a scenario file, or `all` (with `--check`).
    #[arg(long, default_value = "circle")]
    scenario: String,
    /// List the suite: name, family, pedestrians, walls, what it tests.
    #[arg(long)]
    list: bool,
    /// Run every episode with ORCA and the straight robot in both profiles, checking at
    /// every step that no pedestrian crosses a wall.
    #[arg(long)]
    check: bool,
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

/// The config of a suite scenario's name, or of a scenario file's path.
pub(crate) fn load_scenario(name: &str) -> Result<EnvConfig> {
    let path = if name.ends_with(".toml") {
        PathBuf::from(name)
    } else {
        let path = suite::path(&crate::workspace_root().join("configs"), name);
        if !path.exists() {
            bail!(
                "unknown scenario `{name}`: not in configs/scenarios/ (try `cargo xtask scenarios --list`)"
            );
        }
        path
    };
    Ok(EnvConfig::from_toml_file(&path)?)
}

/// `all`: every suite scenario; else the named one(s), comma-separated.
pub(crate) fn load_scenarios(names: &str) -> Result<Vec<EnvConfig>> {
    if names == "all" {
        return suite::names().map(load_scenario).collect();
    }
    names.split(',').map(|n| load_scenario(n.trim())).collect()
}

fn list() -> Result<()> {
    println!(
        "{:<24} {:<9} {:>5} {:>5}  what it tests",
        "scenario", "family", "peds", "walls"
    );
    for name in suite::names() {
        let cfg = load_scenario(name)?;
        let spec = cfg
            .scenario
            .as_ref()
            .context("a suite file has a [scenario]")?;
        println!(
            "{:<24} {:<9} {:>5} {:>5}  {}",
            name,
            spec.family,
            cfg.humans.n_humans,
            cfg.scene.walls.len(),
            spec.description
        );
    }
    Ok(())
}

/// Episodes of every scenario with ORCA and the straight robot, both profiles: no present
/// pedestrian's move crosses a wall at any step.
fn check(cfgs: &[EnvConfig], episodes: u64, seed: u64) -> Result<()> {
    use rayon::prelude::*;
    for cfg in cfgs {
        let name = cfg.scenario.as_ref().map_or("custom", |s| s.name.as_str());
        let mut outcomes = [0usize; 3];
        let mut undone = 0u64;
        let mut steps = 0u64;
        for profile in [
            socialforce::Profile::Corrected,
            socialforce::Profile::PySocialForce,
        ] {
            for robot in [policies::orca, policies::straight] {
                let mut c = cfg.clone();
                c.socialforce.profile = profile;
                let results: Vec<Result<(Outcome, u64, u64)>> = (0..episodes)
                    .into_par_iter()
                    .map(|episode| check_episode(&c, seed, episode, robot, name))
                    .collect();
                for r in results {
                    let (outcome, kept, n) = r?;
                    undone += kept;
                    steps += n;
                    match outcome {
                        Outcome::Success => outcomes[0] += 1,
                        Outcome::Collision => outcomes[1] += 1,
                        _ => outcomes[2] += 1,
                    }
                }
            }
        }
        println!(
            "{name:<24} {} episodes x 4 runs: no pedestrian crossed a wall; {undone} moves undone in {steps} steps (robot: success {}, collision {}, other {})",
            episodes, outcomes[0], outcomes[1], outcomes[2]
        );
    }
    Ok(())
}

fn check_episode(
    cfg: &EnvConfig,
    seed: u64,
    episode: u64,
    robot: fn(&Env) -> crowdnav::Action,
    name: &str,
) -> Result<(Outcome, u64, u64)> {
    let mut env = Env::new(cfg.clone(), seed)?;
    env.reset(episode)?;
    let segments = env.walls().segments().to_vec();
    loop {
        let before = env.human_positions().to_vec();
        let active = env.human_active().to_vec();
        let step = env.step(robot(&env))?;
        for (i, (a, b)) in before.iter().zip(env.human_positions()).enumerate() {
            if !(active[i] && env.human_active()[i]) || env.human_entered()[i] {
                continue;
            }
            if let Some(s) = segments
                .iter()
                .find(|s| crowd_geom::intersect_segment_segment(*a, *b, s.start, s.end))
            {
                bail!("{name} episode {episode}: pedestrian {i} crossed {s:?} from {a:?} to {b:?}");
            }
        }
        if let Some(outcome) = step.outcome {
            if outcome == Outcome::NonFinite {
                bail!("{name} episode {episode}: a non-finite state");
            }
            return Ok((outcome, env.kept_off_walls(), env.steps()));
        }
    }
}

fn render_scenario(cfg: &EnvConfig, args: &Args, path: &std::path::Path) -> Result<()> {
    let scene = sample_scene(cfg, args.seed, args.episode)?;
    let spec = cfg.scenario.as_ref().context("a scenario config")?;
    let title = format!("{} · episode {}", spec.name, args.episode);
    groupnav_viz::draw_scene(&scene, &cfg.scene.walls, cfg.humans.radius, &title, path)?;
    eprintln!("wrote {}", path.display());
    Ok(())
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
    if args.list {
        return list();
    }
    let crossing = match args.scenario.as_str() {
        "circle" => Some(ScenarioKind::CircleCrossing),
        "square" => Some(ScenarioKind::SquareCrossing),
        _ => None,
    };
    if crossing.is_none() {
        let cfgs = load_scenarios(&args.scenario)?;
        if args.check {
            return check(&cfgs, args.episodes, args.seed);
        }
        let Some(path) = &args.render else {
            bail!("with a suite scenario, give --render FILE.png, --check or --list");
        };
        if cfgs.len() != 1 {
            bail!("--render draws one scenario, not `{}`", args.scenario);
        }
        return render_scenario(&cfgs[0], args, path);
    }
    let mut cfg = EnvConfig::default();
    cfg.humans.n_humans = args.humans;
    cfg.humans.max_humans = cfg.humans.max_humans.max(args.humans);
    cfg.humans.grouping = match args.setting {
        Setting::Single => Grouping::Single,
        Setting::Stochastic => Grouping::Stochastic,
    };
    cfg.scene.kind = crossing.expect("a crossing");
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
        groupnav_viz::draw_scene(&scene, &[], cfg.humans.radius, &title, path)?;
        eprintln!("wrote {}", path.display());
    }
    Ok(())
}
