//! `cargo xtask table1 [--trials 250] [--seed 0] [--out DIR]`: the paper's comparison in one
//! command. Evaluates the shipped group-aware policy, SARL, SocialNCE without and with the
//! contrastive loss, groupnav's own recipe (issue #17; no paper numbers) and the
//! group-unaware control on the same scenes of the four settings
//! in the paper's world, and writes Table I (Markdown, LaTeX, CSV, JSON) with two-tailed
//! Welch t-tests against the group-aware policy, the paper's numbers beside ours, and the
//! Fig. 4 pair (SARL and group-aware on one scene, with the distance and speed series).
//! With `--from-scratch` it first trains the paper's five models into `DIR/runs/`
//! (`from_scratch.rs`) and evaluates those.

use std::path::{Path, PathBuf};
use std::time::Instant;

use anyhow::{Context, Result, bail};
use crowdnav::EnvConfig;
use eval::metrics::{Metric, metric};
use eval::{Setting, Trial, run_trial};

use crate::eval_cmd::{check_writable, evaluate, git_commit, unique_names, write_atomic};

/// The six rows: the paper's four in its order, then groupnav's recipe and the control,
/// which the paper lacks.
const MODELS: [&str; 6] = [
    "models/group_aware.safetensors",
    "models/sarl.safetensors",
    "models/socialnce_nocl.safetensors",
    "models/socialnce.safetensors",
    "models/groupnav.safetensors",
    "models/group_unaware.safetensors",
];

#[derive(clap::Args)]
pub(crate) struct Args {
    #[command(flatten)]
    trials: crate::eval_cmd::Trials,
    /// Output folder.
    #[arg(long, default_value = "out/table1")]
    out: PathBuf,
    /// Environment config (default: the paper's world).
    #[arg(long, default_value = "configs/paper.toml")]
    config: PathBuf,
    /// Model files, one row each (default: the six shipped models of Table I).
    #[arg(long = "model")]
    models: Vec<PathBuf>,
    /// Setting of the Fig. 4 pair.
    #[arg(long, default_value = "single/5")]
    figure_setting: String,
    /// Train the paper's five models from their shipped configs into `OUT/runs/` first
    /// (resumes an interrupted job) and evaluate those.
    #[arg(long, conflicts_with = "models")]
    from_scratch: bool,
    /// Runs trained side by side with --from-scratch.
    #[arg(long, default_value_t = 2, requires = "from_scratch")]
    lanes: usize,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    let start = Instant::now();
    let columns = args.trials.columns()?;
    let root = crate::workspace_root();
    let config = if args.config.is_absolute() {
        args.config.clone()
    } else {
        root.join(&args.config)
    };
    let cfg = EnvConfig::from_toml_file(&config)?;
    let models: Vec<PathBuf> = if args.from_scratch {
        crate::from_scratch::train_all(&args.out, args.lanes)?
    } else if args.models.is_empty() {
        MODELS.iter().map(|m| root.join(m)).collect()
    } else {
        args.models.clone()
    };
    let policies = load_models(&models, &cfg)?;
    let figure = Setting::parse(&args.figure_setting)
        .map_err(|why| anyhow::anyhow!("--figure-setting {why}"))?;
    std::fs::create_dir_all(&args.out)
        .with_context(|| format!("cannot create output folder {}", args.out.display()))?;
    check_writable(&args.out)?;

    let settings = Setting::PAPER;
    let (reports, settings_json, trials) = evaluate(
        &cfg,
        &policies,
        &settings,
        args.trials.trials,
        args.trials.seed,
        "group-aware",
        false,
    )?;
    let eval_s = start.elapsed().as_secs_f64();
    let results = serde_json::json!({
        "seed": args.trials.seed,
        "trials": args.trials.trials,
        "models": models.iter().map(|m| m.display().to_string()).collect::<Vec<_>>(),
        "reference": "group-aware",
        "config_file": args.config.display().to_string(),
        "git_commit": git_commit(),
        "evaluation_s": eval_s,
        "settings": settings_json,
    });
    write_atomic(
        &args.out.join("results.json"),
        serde_json::to_string_pretty(&results)?.as_bytes(),
    )?;
    let beside = write_tables(args, &reports, columns)?;
    let s = settings.iter().position(|x| *x == figure);
    let figure_note = match s {
        Some(s) => fig4(args, &cfg, &policies, figure, &trials[s * policies.len()..])?,
        None => None,
    }
    .unwrap_or_else(|| String::from("no Fig. 4 pair (it needs group-aware and sarl rows)"));
    println!("{beside}");
    eprintln!("{figure_note}");
    eprintln!(
        "wrote {}/{{results.json, table.md, table.tex, table.csv, table_vs_paper.md, table_vs_paper.csv, fig4.png}}: evaluation {eval_s:.1} s, total {:.1} s",
        args.out.display(),
        start.elapsed().as_secs_f64()
    );
    Ok(())
}

/// The policies of the model files, one row each (names unique); `PATH+shield` (or
/// `PATH+shield=HORIZON,MARGIN`) puts a model behind the safety layer.
fn load_models(models: &[PathBuf], cfg: &EnvConfig) -> Result<Vec<eval::Choice>> {
    let policies = models
        .iter()
        .map(|m| {
            let text = m.display().to_string();
            if let Some(at) = text.rfind("+shield")
                && Path::new(&text[..at]).exists()
            {
                return Ok(eval::Choice::parse(&format!("learned={text}"), cfg)?);
            }
            if !m.exists() {
                bail!(
                    "model file {} is missing (train it: see docs/training.md and docs/baselines.md)",
                    m.display()
                );
            }
            Ok(eval::Choice::parse(
                &format!("learned={}", m.display()),
                cfg,
            )?)
        })
        .collect::<Result<Vec<_>>>()?;
    unique_names(&policies)?;
    Ok(policies)
}

/// Writes the table in every format and the comparison with the paper; returns the latter
/// (Markdown) for the terminal.
fn write_tables(
    args: &Args,
    reports: &[eval::SettingReport],
    columns: eval::Columns,
) -> Result<String> {
    let md = eval::markdown_with(reports, columns);
    let beside = eval::paper::markdown_beside_paper(reports);
    write_atomic(&args.out.join("table.md"), md.as_bytes())?;
    write_atomic(
        &args.out.join("table.tex"),
        eval::latex_with(reports, columns).as_bytes(),
    )?;
    write_atomic(
        &args.out.join("table.csv"),
        eval::csv_with(reports, columns).as_bytes(),
    )?;
    write_atomic(&args.out.join("table_vs_paper.md"), beside.as_bytes())?;
    write_atomic(
        &args.out.join("table_vs_paper.csv"),
        eval::paper::csv_beside_paper(reports).as_bytes(),
    )?;
    Ok(beside)
}

/// Fig. 4: the first trial of the figure's setting where SARL succeeds through a group and
/// the group-aware policy succeeds around every group (else the first both succeed), drawn
/// to `fig4.png`; `trials` are the setting's, one list per policy. Its note, or `None`
/// without a group-aware and a SARL row or a trial both succeed in.
fn fig4(
    args: &Args,
    cfg: &EnvConfig,
    policies: &[eval::Choice],
    figure: Setting,
    trials: &[Vec<Trial>],
) -> Result<Option<String>> {
    let name = |k: usize| policies[k].name();
    let ga = (0..policies.len()).find(|k| name(*k) == "group-aware");
    let sarl = (0..policies.len()).find(|k| name(*k) == "sarl");
    let (Some(ga), Some(sarl)) = (ga, sarl) else {
        return Ok(None);
    };
    let (tg, ts) = (&trials[ga], &trials[sarl]);
    let ok = |t: &Trial| t.outcome == crowdnav::Outcome::Success;
    let groups = |t: &Trial| metric(t, Metric::GroupIntersections);
    let pick = (0..tg.len())
        .find(|&i| ok(&tg[i]) && ok(&ts[i]) && groups(&tg[i]) == 0.0 && groups(&ts[i]) > 0.0)
        .or_else(|| (0..tg.len()).find(|&i| ok(&tg[i]) && ok(&ts[i])));
    let Some(i) = pick else {
        return Ok(None);
    };
    let c = figure.config(cfg);
    let mut pair = Vec::new();
    for k in [sarl, ga] {
        let mut agent = policies[k].make();
        pair.push(run_trial(
            &c,
            &figure.name(),
            args.trials.seed,
            i as u64,
            name(k),
            &mut agent,
        )?);
    }
    let path = args.out.join("fig4.png");
    groupnav_viz::register_font();
    groupnav_viz::draw_trials(&pair, &path)?;
    Ok(Some(format!(
        "fig4.png: {} trial {i} (seed {}), SARL {} group intersection(s), group-aware {}",
        figure.name(),
        args.trials.seed,
        groups(&ts[i]),
        groups(&tg[i])
    )))
}
