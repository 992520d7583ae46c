//! `cargo xtask render --policy NAME --setting S --humans N --trial I --out FILE.png|.gif
//! [--compare NAME2]`: draws one evaluated trial (trajectories, or an animation), or two
//! policies on the same scene side by side with the paper's Fig. 4 (right) time series.

use std::path::PathBuf;

use anyhow::{Context, Result, bail};
use crowdnav::{EnvConfig, Grouping};
use eval::{Setting, run_trial};
use groupnav_viz::{draw_trials, register_font};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Policy to draw.
    #[arg(long)]
    policy: String,
    /// Second policy, drawn beside the first on the same scene.
    #[arg(long)]
    compare: Option<String>,
    /// `single` or `stochastic`.
    #[arg(long, default_value = "stochastic")]
    setting: String,
    /// Number of pedestrians.
    #[arg(long, default_value_t = 5)]
    humans: usize,
    /// Trial (episode) index.
    #[arg(long, default_value_t = 0)]
    trial: u64,
    /// Master seed (as for `cargo xtask eval`).
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// Output: `.png` (trajectories) or `.gif` (animation).
    #[arg(long)]
    out: PathBuf,
    /// Environment config (default: the shipped `configs/crowdnav.toml` values;
    /// `configs/paper.toml` for the paper's world).
    #[arg(long)]
    config: Option<PathBuf>,
    /// A suite scenario (`configs/scenarios/NAME.toml`) or scenario file instead of a
    /// setting: its walls are drawn too.
    #[arg(long, conflicts_with_all = ["config"])]
    scenario: Option<String>,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    register_font();
    let grouping = match args.setting.as_str() {
        "single" => Grouping::Single,
        "stochastic" => Grouping::Stochastic,
        other => bail!("--setting {other}: expected single or stochastic"),
    };
    let setting = Setting {
        grouping,
        n_humans: args.humans,
    };
    let (cfg, name) = match &args.scenario {
        Some(s) => {
            let cfg = crate::scenarios::load_scenario(s)?;
            let name = cfg
                .scenario
                .as_ref()
                .map_or_else(|| s.clone(), |x| x.name.clone());
            (cfg, name)
        }
        None => {
            let base = match &args.config {
                Some(path) => EnvConfig::from_toml_file(path)?,
                None => EnvConfig::default(),
            };
            (setting.config(&base), setting.name())
        }
    };
    cfg.validate().context("invalid setting")?;
    let mut trials = Vec::new();
    for policy in std::iter::once(&args.policy).chain(args.compare.as_ref()) {
        let choice = eval::Choice::parse(policy, &cfg)?;
        choice.check_fits(&cfg)?;
        let mut agent = choice.make();
        trials.push(run_trial(
            &cfg,
            &name,
            args.seed,
            args.trial,
            choice.name(),
            &mut agent,
        )?);
    }
    draw_trials(&trials, &args.out)?;
    for t in &trials {
        eprintln!("{}: {:?} after {:.2} s", t.policy, t.outcome, t.duration());
    }
    eprintln!("wrote {}", args.out.display());
    Ok(())
}
