//! `cargo xtask eval --policy NAME [--policy NAME ...] [--setting single|stochastic|all]
//! [--humans 5|10|all] [--scenario NAME|all] [--trials 250] [--seed 0] [--out DIR]
//! [--trajectories]`: evaluates policies on the same scenes and writes Table I, or with
//! `--scenario` the suite's table (one row per scenario and policy).

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use crowdnav::{EnvConfig, Grouping};
use eval::{Setting, csv_with, latex_with, markdown_with};
use indicatif::{ProgressBar, ProgressStyle};

#[derive(clap::Args)]
pub(crate) struct Args {
    /// A built-in policy (`straight`, `orca`, `social-force`) or `learned=PATH`; repeat to
    /// compare several.
    #[arg(long = "policy", required = true)]
    policies: Vec<String>,
    /// Which grouping.
    #[arg(long, default_value = "all")]
    setting: String,
    /// How many pedestrians: 5, 10 or all.
    #[arg(long, default_value = "all")]
    humans: String,
    #[command(flatten)]
    trials: Trials,
    /// Output folder.
    #[arg(long, default_value = "out/eval")]
    out: PathBuf,
    /// Policy the t-tests compare against (default: the group-aware one, else the first).
    #[arg(long, default_value = "group-aware")]
    reference: String,
    /// Environment config (default: the shipped `configs/crowdnav.toml` values).
    #[arg(long)]
    config: Option<PathBuf>,
    /// Scripted scenarios instead of the paper's settings: a suite name
    /// (`configs/scenarios/NAME.toml`), several comma-separated, a scenario file, or `all`.
    #[arg(long, conflicts_with = "config")]
    scenario: Option<String>,
    /// Also write every step of every trial to `trajectories.jsonl`.
    #[arg(long)]
    trajectories: bool,
    /// Also write every trial as an MCAP file (Foxglove's schemas) into this folder.
    #[arg(long)]
    mcap: Option<PathBuf>,
}

impl Args {
    /// Whether the trials themselves are kept (for trajectories or recordings).
    fn keep_trials(&self) -> bool {
        self.trajectories || self.mcap.is_some()
    }
}

/// The trials every evaluating command runs, and the table's columns.
#[derive(clap::Args)]
pub(crate) struct Trials {
    /// Trials per setting and policy.
    #[arg(long, default_value_t = 250)]
    pub(crate) trials: u64,
    /// Master seed: trial i is episode i of this seed, for every policy.
    #[arg(long, default_value_t = 0)]
    pub(crate) seed: u64,
    /// The table's columns: `paper` (Table I's), `francis` (the field's standard set,
    /// docs/metrics.md) or `all`; `results.json` always carries every metric.
    #[arg(long, default_value = "paper")]
    pub(crate) metrics: String,
}

impl Trials {
    /// The table's columns, once the trial count is checked.
    pub(crate) fn columns(&self) -> Result<eval::Columns> {
        if self.trials == 0 {
            bail!("--trials 0: need at least one trial per setting and policy");
        }
        eval::Columns::parse(&self.metrics).map_err(|why| anyhow::anyhow!("--metrics {why}"))
    }
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let start = Instant::now();
    let columns = args.trials.columns()?;
    if let Some(names) = &args.scenario {
        return run_scenarios(args, names, start);
    }
    let cfg = match &args.config {
        Some(path) => EnvConfig::from_toml_file(path)?,
        None => EnvConfig::default(),
    };
    let policies = prepare(args, &cfg)?;
    let settings = settings(&args.setting, &args.humans)?;

    let (reports, settings_json, all_trials) = evaluate(
        &cfg,
        &policies,
        &settings,
        args.trials.trials,
        args.trials.seed,
        &args.reference,
        args.keep_trials(),
    )?;
    let results = serde_json::json!({
        "seed": args.trials.seed,
        "trials": args.trials.trials,
        "policies": args.policies,
        "reference": reports.first().map(|r| r.reference.clone()),
        "config_file": args.config.as_ref().map(|p| p.display().to_string()),
        "git_commit": git_commit(),
        // Each setting carries the configuration it ran (its grouping and pedestrian count).
        "settings": settings_json,
    });
    let tables = [
        ("table.md", markdown_with(&reports, columns)),
        ("table.tex", latex_with(&reports, columns)),
        ("table.csv", csv_with(&reports, columns)),
    ];
    write_outputs(args, &results, &tables, &all_trials, start)
}

/// The policies of `--policy`, each with its own row name, once the output folder is
/// writable.
fn prepare(args: &Args, cfg: &EnvConfig) -> Result<Vec<eval::Choice>> {
    let policies = args
        .policies
        .iter()
        .map(|name| eval::Choice::parse(name, cfg).with_context(|| format!("--policy {name}")))
        .collect::<Result<Vec<_>>>()?;
    unique_names(&policies)?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output folder {}", args.out.display()))?;
    check_writable(&args.out)?;
    Ok(policies)
}

/// Writes `results.json`, the tables (the first, Markdown, also printed) and, with
/// `--trajectories`, every trial as JSON lines.
fn write_outputs(
    args: &Args,
    results: &serde_json::Value,
    tables: &[(&str, String)],
    all_trials: &[Vec<eval::Trial>],
    start: Instant,
) -> Result<()> {
    write_atomic(
        &args.out.join("results.json"),
        serde_json::to_string_pretty(results)?.as_bytes(),
    )?;
    for (file, text) in tables {
        write_atomic(&args.out.join(file), text.as_bytes())?;
    }
    if args.trajectories {
        let mut text = String::new();
        for t in all_trials.iter().flatten() {
            text.push_str(&serde_json::to_string(t)?);
            text.push('\n');
        }
        write_atomic(&args.out.join("trajectories.jsonl"), text.as_bytes())?;
    }
    if let Some(dir) = &args.mcap {
        let files = groupnav_record::write_trials(dir, all_trials.iter().flatten())?;
        eprintln!("wrote {} MCAP recordings to {}", files.len(), dir.display());
    }
    if let Some((_, md)) = tables.first() {
        println!("{md}");
    }
    let files: Vec<&str> = std::iter::once("results.json")
        .chain(tables.iter().map(|(f, _)| *f))
        .chain(args.trajectories.then_some("trajectories.jsonl"))
        .collect();
    eprintln!(
        "wrote {}/{{{}}} in {:.1} s",
        args.out.display(),
        files.join(", "),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// `--scenario`: every policy on every named scenario, the suite's table.
fn run_scenarios(args: &Args, names: &str, start: Instant) -> Result<()> {
    let cfgs = crate::scenarios::load_scenarios(names)?;
    let policies = prepare(args, &cfgs[0])?;
    let (trials, seed) = (args.trials.trials, args.trials.seed);
    let bar = progress_bar(trials * (cfgs.len() * policies.len()) as u64);
    let (reports, json, all_trials) = eval::evaluate_scenarios(
        &cfgs,
        &policies,
        trials,
        seed,
        &args.reference,
        args.keep_trials(),
        &|e| match e {
            eval::Progress::Started(name) => bar.set_message(name),
            eval::Progress::Trial => bar.inc(1),
        },
    )?;
    bar.finish_and_clear();
    let results = serde_json::json!({
        "seed": seed,
        "trials": trials,
        "policies": args.policies,
        "scenarios": names,
        "reference": reports.first().map(|r| r.reference.clone()),
        "git_commit": git_commit(),
        "settings": json,
    });
    let tables = [
        ("table.md", eval::scenario_markdown(&reports)),
        ("table.csv", csv_with(&reports, eval::Columns::All)),
    ];
    write_outputs(args, &results, &tables, &all_trials, start)
}

fn progress_bar(total: u64) -> ProgressBar {
    let bar = ProgressBar::new(total);
    bar.set_style(
        ProgressStyle::with_template("{elapsed_precise} [{bar:40}] {pos}/{len} trials {msg}")
            .expect("valid template")
            .progress_chars("=> "),
    );
    bar
}

/// Every policy on every setting (`eval::evaluate`), with a progress bar.
pub(crate) fn evaluate(
    cfg: &EnvConfig,
    policies: &[eval::Choice],
    settings: &[Setting],
    trials: u64,
    seed: u64,
    reference: &str,
    outputs: bool,
) -> Result<eval::Evaluated> {
    let bar = progress_bar(trials * (settings.len() * policies.len()) as u64);
    let out = eval::evaluate(
        cfg,
        policies,
        settings,
        trials,
        seed,
        reference,
        outputs,
        &|e| match e {
            eval::Progress::Started(name) => bar.set_message(name),
            eval::Progress::Trial => bar.inc(1),
        },
    )?;
    bar.finish_and_clear();
    Ok(out)
}

fn settings(setting: &str, humans: &str) -> Result<Vec<Setting>> {
    let groupings = match setting {
        "single" => vec![Grouping::Single],
        "stochastic" => vec![Grouping::Stochastic],
        "all" => vec![Grouping::Single, Grouping::Stochastic],
        other => bail!("--setting {other}: expected single, stochastic or all"),
    };
    let counts = match humans {
        "all" => vec![5, 10],
        n => vec![
            n.parse::<usize>()
                .ok()
                .filter(|n| *n > 0)
                .with_context(|| format!("--humans {n}: expected a positive number or all"))?,
        ],
    };
    Ok(groupings
        .iter()
        .flat_map(|&g| {
            counts.iter().map(move |&n| Setting {
                grouping: g,
                n_humans: n,
            })
        })
        .collect())
}

/// Every row needs its own name.
pub(crate) fn unique_names(policies: &[eval::Choice]) -> Result<()> {
    let mut names: Vec<&str> = policies.iter().map(|p| p.name()).collect();
    names.sort_unstable();
    if let Some(w) = names.windows(2).find(|w| w[0] == w[1]) {
        bail!(
            "two policies are named `{}`: every row needs its own name",
            w[0]
        );
    }
    Ok(())
}

pub(crate) fn check_writable(dir: &Path) -> Result<()> {
    let probe = dir.join(".write-test");
    std::fs::write(&probe, b"")
        .with_context(|| format!("output folder {} is not writable", dir.display()))?;
    std::fs::remove_file(&probe).ok();
    Ok(())
}

/// Writes to a temporary sibling, then renames: a reader never sees half a file.
pub(crate) fn write_atomic(path: &Path, bytes: &[u8]) -> Result<()> {
    groupnav_files::write_atomic(path, bytes)
        .with_context(|| format!("cannot write {}", path.display()))
}

/// The workspace's commit, if it is a git checkout.
pub(crate) fn git_commit() -> Option<String> {
    groupnav_train::git_commit(&crate::workspace_root())
}
