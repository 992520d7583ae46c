//! `cargo xtask bench socialforce [--json] [--vs-pysocialforce]`: times `Sim::step` on the
//! benchmark cases (release build, one thread) and prints medians and agent-steps per
//! second; optionally times PySocialForce 1.1.2 on the same scenes in the same run.

use std::io::Write;
use std::process::{Command, Stdio};

use anyhow::{Context, Result, bail};
use groupnav_benches::{SocialForceCase, WARMUP_STEPS, median, socialforce_cases, time_steps};
use serde::Serialize;
use socialforce::Profile;
use socialforce::scenarios::circle_crossing;

#[derive(clap::Args)]
pub(crate) struct Args {
    /// Which suite: `socialforce`, `crowdnav`, `train`, `sarl`, `snce` or `python` (the
    /// Python package's `python -m groupnav.bench`, with `$PYTHON` or `python3`).
    suite: String,
    /// Print JSON instead of a table.
    #[arg(long)]
    json: bool,
    /// Also time PySocialForce 1.1.2 (installed into target/pysocialforce-venv) on the same
    /// scenes and print the ratio.
    #[arg(long)]
    vs_pysocialforce: bool,
    /// Only cases with at most this many agents.
    #[arg(long)]
    max_agents: Option<usize>,
    /// `socialforce`: the crowd cases instead (1,000 to 100,000 agents in a walled room,
    /// the corrected profile's crowd settings).
    #[arg(long)]
    crowd: bool,
    /// With `--crowd`: also time JuPedSim 1.4.2 (installed into target/jupedsim-venv) on
    /// the same agents and walls.
    #[arg(long, requires = "crowd")]
    vs_jupedsim: bool,
    /// With `--crowd`: the numbers of threads to time groupnav on, each crowd on each (the
    /// crowd settings work on chunks of a large crowd on rayon's threads, with the same
    /// results on any number; JuPedSim runs on one).
    #[arg(long, requires = "crowd", value_delimiter = ',', default_value = "1")]
    threads: Vec<usize>,
    /// With `--crowd`: rounds per crowd, each timing JuPedSim (with `--vs-jupedsim`) and
    /// then groupnav on every thread count, one right after the other. Each reports the
    /// median over the rounds, and the speed-up is the median of the rounds' own ratios, so
    /// that a machine whose load drifts spoils a round, not the ratio.
    #[arg(long, requires = "crowd", default_value_t = 1)]
    rounds: usize,
    /// Only cases whose name contains this.
    #[arg(long)]
    filter: Option<String>,
    /// Passes over all cases; each case reports the median of its per-pass medians, so that
    /// a noisy moment of a shared machine spoils one pass, not the result.
    #[arg(long, default_value_t = 3)]
    passes: usize,
    /// Time budget per case and pass in seconds (more samples, steadier medians).
    #[arg(long, default_value_t = 0.5)]
    budget: f64,
}

/// Consecutive steps timed per sample (8 s of simulated time after the warm-up).
const STEPS_PER_SAMPLE: usize = 20;

#[derive(Serialize)]
struct Row {
    case: String,
    profile: &'static str,
    cutoff_m: Option<f64>,
    n_agents: usize,
    walls: bool,
    samples: usize,
    median_step_us: f64,
    agent_steps_per_s: f64,
    pysocialforce_step_us: Option<f64>,
    speedup_vs_pysocialforce: Option<f64>,
}

pub(crate) fn run(args: &Args) -> Result<()> {
    match args.suite.as_str() {
        "socialforce" if args.crowd => {
            return crate::bench_crowd::run(
                args.max_agents,
                args.passes,
                args.rounds,
                args.vs_jupedsim,
                &args.threads,
                args.json,
            );
        }
        "socialforce" => {}
        "crowdnav" => return run_crowdnav(args),
        "train" => return run_train(args),
        "sarl" => return run_sarl(args),
        "snce" => return crate::bench_snce::run(args.json),
        "python" => return run_python(args),
        other => {
            bail!(
                "unknown bench suite `{other}` (available: socialforce, crowdnav, train, sarl, snce, python)"
            )
        }
    }
    let cases: Vec<SocialForceCase> = socialforce_cases()
        .into_iter()
        .filter(|c| args.max_agents.is_none_or(|m| c.n_agents <= m))
        .filter(|c| {
            args.filter
                .as_ref()
                .is_none_or(|f| c.name().contains(f.as_str()))
        })
        .collect();
    let python = if args.vs_pysocialforce {
        Some(time_pysocialforce(&cases)?)
    } else {
        None
    };
    let mut rows = Vec::new();
    let sims: Vec<_> = cases.iter().map(SocialForceCase::build).collect();
    let samples: Vec<usize> = sims
        .iter()
        .map(|sim| {
            let probe = median(&time_steps(sim, STEPS_PER_SAMPLE, 3));
            let per_sample = probe.as_secs_f64() * STEPS_PER_SAMPLE as f64;
            ((args.budget / per_sample.max(1e-9)) as usize).clamp(11, 2001)
        })
        .collect();
    let mut per_pass: Vec<Vec<std::time::Duration>> = vec![Vec::new(); cases.len()];
    for _ in 0..args.passes.max(1) {
        for (k, sim) in sims.iter().enumerate() {
            per_pass[k].push(median(&time_steps(sim, STEPS_PER_SAMPLE, samples[k])));
        }
    }
    for (k, case) in cases.iter().enumerate() {
        let samples = samples[k] * args.passes.max(1);
        let step = median(&per_pass[k]);
        let step_s = step.as_secs_f64();
        let py = python.as_ref().and_then(|p| p.get(&py_key(case)).copied());
        rows.push(Row {
            case: case.name(),
            profile: match case.profile {
                Profile::PySocialForce => "pysocialforce",
                Profile::Corrected => "corrected",
            },
            cutoff_m: case.cutoff,
            n_agents: case.n_agents,
            walls: case.walls,
            samples,
            median_step_us: step_s * 1e6,
            agent_steps_per_s: case.n_agents as f64 / step_s,
            pysocialforce_step_us: py.map(|s| s * 1e6),
            speedup_vs_pysocialforce: py.map(|s| s / step_s),
        });
        if !args.json {
            print_row(rows.last().expect("just pushed"), rows.len() == 1);
        }
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    Ok(())
}

#[derive(Serialize)]
struct EnvRow {
    case: String,
    n_humans: usize,
    grouping: String,
    n_envs: usize,
    threads: usize,
    median_step_us: f64,
    env_steps_per_s: f64,
    /// PySocialForce 1.1.2 stepping the same pedestrians and walls (scenes with walls, with
    /// `--vs-pysocialforce`), median µs per step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pysocialforce_step_us: Option<f64>,
    /// Its time over the environment step's.
    #[serde(skip_serializing_if = "Option::is_none")]
    speedup_vs_pysocialforce: Option<f64>,
}

/// Environment steps per second: one `Env` (one thread), and a `VecEnv` of 16 on rayon's
/// pool (`RAYON_NUM_THREADS`, both cores by default). Each sample runs 2000 steps, resets
/// included; the median of the samples is reported.
fn run_crowdnav(args: &Args) -> Result<()> {
    use groupnav_benches::{crowdnav_cases, time_env_steps, time_vec_env_steps};
    let mut rows = Vec::new();
    let cases: Vec<_> = crowdnav_cases()
        .into_iter()
        .filter(|c| {
            args.filter
                .as_ref()
                .is_none_or(|f| c.name().contains(f.as_str()))
        })
        .collect();
    let samples = ((args.budget / 0.01) as usize).clamp(5, 101);
    let mut per_pass: Vec<Vec<std::time::Duration>> = vec![Vec::new(); cases.len()];
    for _ in 0..args.passes.max(1) {
        for (k, case) in cases.iter().enumerate() {
            let times: Vec<std::time::Duration> = if case.n_envs == 1 {
                let mut env = crowdnav::Env::new(case.config(), 0)?;
                env.set_recording(case.record);
                time_env_steps(&mut env, 200);
                (0..samples)
                    .map(|_| time_env_steps(&mut env, 2000))
                    .collect()
            } else {
                let mut venv = crowdnav::VecEnv::new(&case.config(), 0, case.n_envs)?;
                time_vec_env_steps(&mut venv, 20);
                (0..samples)
                    .map(|_| time_vec_env_steps(&mut venv, 2000 / case.n_envs))
                    .collect()
            };
            per_pass[k].push(median(&times));
        }
    }
    let python = if args.vs_pysocialforce {
        let jobs = cases
            .iter()
            .filter(|c| c.walls.is_some())
            .map(|c| {
                Ok(pysocialforce_job(
                    &c.name(),
                    &crowdnav::Env::new(c.config(), 0)?,
                ))
            })
            .collect::<Result<Vec<_>>>()?;
        Some(run_pysocialforce_jobs(&jobs)?)
    } else {
        None
    };
    for (k, case) in cases.into_iter().enumerate() {
        let times = &per_pass[k];
        let step = median(times).as_secs_f64();
        let py = python.as_ref().and_then(|p| p.get(&case.name()).copied());
        let row = EnvRow {
            pysocialforce_step_us: py.map(|s| s * 1e6),
            speedup_vs_pysocialforce: py.map(|s| s / step),
            case: case.name(),
            n_humans: case.n_humans,
            grouping: format!("{:?}", case.grouping).to_lowercase(),
            n_envs: case.n_envs,
            threads: if case.n_envs == 1 {
                1
            } else {
                rayon::current_num_threads()
            },
            median_step_us: step * 1e6,
            env_steps_per_s: 1.0 / step,
        };
        if !args.json {
            if rows.is_empty() {
                println!(
                    "{:<24} {:>8} {:>14} {:>16}",
                    "case", "threads", "step (µs)", "env steps/s"
                );
            }
            println!(
                "{:<24} {:>8} {:>14.3} {:>16.0}{}",
                row.case,
                row.threads,
                row.median_step_us,
                row.env_steps_per_s,
                match (row.pysocialforce_step_us, row.speedup_vs_pysocialforce) {
                    (Some(p), Some(x)) => format!("   PySocialForce {p:.1} µs: {x:.0}x"),
                    _ => String::new(),
                }
            );
        }
        rows.push(row);
    }
    if args.json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    Ok(())
}

fn print_row(r: &Row, header: bool) {
    if header {
        println!(
            "{:<30} {:>7} {:>12} {:>16} {:>14} {:>9}",
            "case", "samples", "step (µs)", "agent-steps/s", "pysf step (µs)", "speedup"
        );
    }
    let py = r
        .pysocialforce_step_us
        .map_or("-".to_owned(), |v| format!("{v:.1}"));
    let speedup = r
        .speedup_vs_pysocialforce
        .map_or("-".to_owned(), |v| format!("{v:.0}x"));
    println!(
        "{:<30} {:>7} {:>12.3} {:>16.0} {:>14} {:>9}",
        r.case, r.samples, r.median_step_us, r.agent_steps_per_s, py, speedup
    );
    let _ = std::io::stdout().flush();
}

/// PySocialForce runs each scene once: the key ignores the Rust profile.
fn py_key(case: &SocialForceCase) -> String {
    format!(
        "n{}/{}",
        case.n_agents,
        if case.walls { "walls" } else { "open" }
    )
}

/// Installs PySocialForce into `target/pysocialforce-venv` if needed and times every scene
/// there (up to 200 agents: beyond that one step takes seconds).
fn time_pysocialforce(
    cases: &[SocialForceCase],
) -> Result<std::collections::BTreeMap<String, f64>> {
    let mut seen = std::collections::BTreeSet::new();
    let mut jobs = Vec::new();
    for case in cases.iter().filter(|c| c.n_agents <= 200) {
        let key = py_key(case);
        if !seen.insert(key.clone()) {
            continue;
        }
        let scene = circle_crossing(case.n_agents, case.walls);
        let state: Vec<[f64; 6]> = scene.agents.iter().map(|a| a.to_pysocialforce()).collect();
        let obstacles: Vec<[f64; 4]> = scene
            .obstacles
            .iter()
            .map(|o| o.to_pysocialforce())
            .collect();
        let samples = if case.n_agents >= 100 { 3 } else { 7 };
        jobs.push(serde_json::json!({
            "name": key, "initial_state": state, "groups": scene.groups, "obstacles": obstacles,
            "warmup": WARMUP_STEPS, "steps_per_sample": STEPS_PER_SAMPLE, "samples": samples,
        }));
    }
    run_pysocialforce_jobs(&jobs)
}

/// The pedestrians and walls of an environment's current episode as a PySocialForce job
/// (the robot left out): for `bench crowdnav --vs-pysocialforce`.
fn pysocialforce_job(name: &str, env: &crowdnav::Env) -> serde_json::Value {
    let sim = env.sim();
    let n = env.config().humans.n_humans;
    let state: Vec<[f64; 6]> = (0..n)
        .map(|i| {
            let (p, v, g) = (sim.positions()[i], sim.velocities()[i], sim.goals()[i]);
            [p.x, p.y, v.x, v.y, g.x, g.y]
        })
        .collect();
    let groups: Vec<&Vec<usize>> = env.scene().multi_member_groups().collect();
    let obstacles: Vec<[f64; 4]> = env
        .walls()
        .segments()
        .iter()
        .map(|o| o.to_pysocialforce())
        .collect();
    serde_json::json!({
        "name": name, "initial_state": state, "groups": groups, "obstacles": obstacles,
        "warmup": 2, "steps_per_sample": 5, "samples": 5,
    })
}

/// Runs PySocialForce timing jobs (installing it into `target/pysocialforce-venv` first if
/// needed): the median seconds per step of each, by name.
fn run_pysocialforce_jobs(
    jobs: &[serde_json::Value],
) -> Result<std::collections::BTreeMap<String, f64>> {
    run_peer(
        &Peer {
            venv: "target/pysocialforce-venv",
            import: "pysocialforce",
            packages: &["pysocialforce==1.1.2", "matplotlib"],
            script: "xtask/python/time_pysocialforce.py",
            name: "PySocialForce",
        },
        jobs,
    )
}

/// A peer simulator timed from Python: its virtual environment (under the workspace root),
/// the module that shows it is installed, what pip installs, and its timing script.
pub(crate) struct Peer {
    pub(crate) venv: &'static str,
    pub(crate) import: &'static str,
    pub(crate) packages: &'static [&'static str],
    pub(crate) script: &'static str,
    pub(crate) name: &'static str,
}

/// Installs `peer` into its virtual environment if needed, feeds its script `jobs` as JSON
/// on stdin (in `target/`) and returns the `{name: seconds}` it prints.
pub(crate) fn run_peer(
    peer: &Peer,
    jobs: &[serde_json::Value],
) -> Result<std::collections::BTreeMap<String, f64>> {
    let root = crate::workspace_root();
    let venv = root.join(peer.venv);
    let python = venv.join("bin/python");
    if !python.exists() {
        eprintln!(
            "installing {} into {} ...",
            peer.packages.join(" "),
            venv.display()
        );
        run_checked(
            Command::new("python3").args(["-m", "venv"]).arg(&venv),
            "python3 -m venv",
        )?;
    }
    let have = Command::new(&python)
        .args(["-c", &format!("import {}", peer.import)])
        .output()?;
    if !have.status.success() {
        run_checked(
            Command::new(&python)
                .args(["-m", "pip", "install", "-q"])
                .args(peer.packages),
            &format!("pip install {}", peer.packages.join(" ")),
        )?;
    }
    eprintln!("timing {} on {} scenes ...", peer.name, jobs.len());
    let mut child = Command::new(&python)
        .arg(root.join(peer.script))
        .current_dir(root.join("target"))
        .stdin(Stdio::piped())
        .stdout(Stdio::piped())
        .stderr(Stdio::inherit())
        .spawn()
        .with_context(|| format!("cannot start the {} timing script", peer.name))?;
    child
        .stdin
        .take()
        .context("no stdin")?
        .write_all(serde_json::to_string(jobs)?.as_bytes())?;
    let out = child.wait_with_output()?;
    if !out.status.success() {
        bail!("the {} timing script failed", peer.name);
    }
    serde_json::from_slice(&out.stdout)
        .with_context(|| format!("the {} timing script printed invalid JSON", peer.name))
}

/// `cargo xtask bench python [--json]`: the Python package's own benchmark
/// (`python -m groupnav.bench`), run by `$PYTHON` (default `python3`), which must have the
/// package installed (`pip install .`).
fn run_python(args: &Args) -> Result<()> {
    let python = std::env::var("PYTHON").unwrap_or_else(|_| "python3".to_owned());
    let mut cmd = Command::new(&python);
    cmd.args(["-m", "groupnav.bench"]);
    if args.json {
        cmd.arg("--json");
    }
    run_checked(
        cmd.current_dir(crate::workspace_root()),
        &format!("{python} -m groupnav.bench (install the package first: pip install .)"),
    )
}

pub(crate) fn run_checked(cmd: &mut Command, what: &str) -> Result<()> {
    let status = cmd.status().with_context(|| format!("cannot run {what}"))?;
    if !status.success() {
        bail!("{what} failed");
    }
    Ok(())
}

/// `cargo xtask bench train [--json]`: 20 PPO iterations of the shipped config (paper's
/// world, 64 × 16 steps, 3 epochs of 4 minibatches) after 2 warm-up iterations; prints env
/// steps per second end to end and the split between simulation, rollout and update.
fn run_train(args: &Args) -> Result<()> {
    let spec =
        groupnav_train::RunSpec::new("configs/train/group_aware.toml", crate::workspace_root());
    let (mut cfg, env) = groupnav_train::resolve(&spec)?;
    let timed = 20;
    cfg.iterations = 7000;
    let mut trainer = ppo::Trainer::new(cfg.clone(), &env)?;
    for _ in 0..2 {
        trainer.iterate()?;
    }
    let (mut sim, mut rollout, mut update) = (0.0, 0.0, 0.0);
    let mut parts = ppo::UpdateParts::default();
    let mut per_iter = Vec::with_capacity(timed);
    policy::attention::profile::enable(true);
    let start = std::time::Instant::now();
    for _ in 0..timed {
        let t = std::time::Instant::now();
        let it = trainer.iterate()?;
        per_iter.push(t.elapsed().as_secs_f64());
        sim += it.sim_s;
        rollout += it.rollout_s;
        update += it.update_s;
        parts += it.update_parts;
    }
    let wall = start.elapsed().as_secs_f64();
    let layers: serde_json::Map<String, serde_json::Value> = policy::attention::profile::report()
        .into_iter()
        .map(|(name, s)| (name.to_owned(), (s / timed as f64).into()))
        .collect();
    policy::attention::profile::enable(false);
    per_iter.sort_by(f64::total_cmp);
    let median = per_iter[timed / 2];
    // Acting latency: one robot, 10 pedestrians, observation written and the argmax taken,
    // on the calling thread.
    // The same behind the shield (its defaults: the policy's action checked once), and its
    // worst case (a margin no action keeps: all 81 ranked and checked), side by side.
    let (act_us, shield_us, shield_worst_us, walls_us) =
        acting_latencies(std::sync::Arc::new(trainer.network().clone()), &env)?;
    let steps = (cfg.ppo.n_envs * cfg.ppo.n_steps) as f64;
    let report = serde_json::json!({
        "iterations": timed,
        "env_steps_per_iteration": steps,
        "threads": rayon::current_num_threads(),
        "median_iteration_s": median,
        "env_steps_per_s": steps / median,
        "mean_env_steps_per_s": steps * timed as f64 / wall,
        "split_s_per_iteration": {
            "simulation": sim / timed as f64,
            "rollout_network": rollout / timed as f64,
            "update": update / timed as f64,
        },
        "update_split_s_per_iteration": {
            "gather": parts.gather_s / timed as f64,
            "forward": parts.forward_s / timed as f64,
            "loss": parts.loss_s / timed as f64,
            "backward": parts.backward_s / timed as f64,
            "optimizer": parts.optimizer_s / timed as f64,
        },
        "fused_pass_thread_s_per_iteration": layers,
        "minutes_for_7000_iterations": 7000.0 * median / 60.0,
        "act_latency_batch1_10_pedestrians_us": act_us,
        "act_latency_shield_batch1_10_pedestrians_us": shield_us,
        "act_latency_shield_worst_case_batch1_10_pedestrians_us": shield_worst_us,
        "act_latency_walls_batch1_10_pedestrians_12_walls_us": walls_us,
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "PPO iteration (64 x 16 steps, 3 x 4 minibatches of 256): median {:.3} s = {:.0} env steps/s; per iteration: simulation {:.3} s, rollout network {:.3} s, update {:.3} s (gather {:.3}, forward {:.3}, losses {:.3}, backward {:.3}, optimiser {:.3}); 7000 iterations ≈ {:.1} min; acting (batch 1, 10 pedestrians): {:.1} µs, behind the shield {:.1} µs (worst case, all 81 checked: {:.1} µs), wall-aware with 12 wall rows {:.1} µs",
            median,
            steps / median,
            sim / timed as f64,
            rollout / timed as f64,
            update / timed as f64,
            parts.gather_s / timed as f64,
            parts.forward_s / timed as f64,
            parts.loss_s / timed as f64,
            parts.backward_s / timed as f64,
            parts.optimizer_s / timed as f64,
            7000.0 * median / 60.0,
            act_us,
            shield_us,
            shield_worst_us,
            walls_us
        );
    }
    Ok(())
}

/// Acting latency at batch 1 (10 pedestrians, µs, medians of 50 × 100 calls on the calling
/// thread): bare, behind the shield, behind a shield no action satisfies (all 81 ranked
/// and checked), and a wall-aware network of the same layers with 12 wall rows, every one
/// real (the robot in a corridor; guide, sensing and observation included), interleaved.
fn acting_latencies(
    net: std::sync::Arc<policy::AttentionNet>,
    env: &crowdnav::EnvConfig,
) -> Result<(f64, f64, f64, f64)> {
    use eval::Policy;
    use eval::acting::shield::{ShieldConfig, Shielded};
    // (The reward does not enter acting.)
    let mut e = crowdnav::Env::new(eval::Setting::PAPER[1].config(env), 0)?;
    e.reset(0)?;
    let mut learned = eval::Learned::new(net.clone())?;
    let mut shielded = Shielded::new(eval::Learned::new(net.clone())?, ShieldConfig::default());
    let worst = ShieldConfig {
        margin: 1e3,
        ..ShieldConfig::default()
    };
    let walls_cfg = policy::NetConfig {
        max_walls: 12,
        mlp_walls: vec![150, 100],
        ..net.config().clone()
    };
    let mut walls = eval::Learned::new(std::sync::Arc::new(policy::AttentionNet::new(
        walls_cfg, 1,
    )?))?;
    let mut corridor = eval::Setting::PAPER[1].config(env);
    for x in [-1.5, 1.5] {
        corridor.scene.walls.push(crowdnav::WallConfig {
            points: vec![[x, -8.0], [x, 8.0]],
            closed: false,
        });
    }
    let mut w = crowdnav::Env::new(corridor, 0)?;
    w.reset(0)?;
    let mut shielded_worst = Shielded::new(eval::Learned::new(net)?, worst);
    let mut samples = [Vec::new(), Vec::new(), Vec::new(), Vec::new()];
    for _ in 0..50 {
        for (k, (p, e)) in [
            (&mut learned as &mut dyn Policy, &e),
            (&mut shielded, &e),
            (&mut shielded_worst, &e),
            (&mut walls, &w),
        ]
        .into_iter()
        .enumerate()
        {
            let t = std::time::Instant::now();
            for _ in 0..100 {
                std::hint::black_box(p.act(e));
            }
            samples[k].push(t.elapsed().as_secs_f64() / 100.0 * 1e6);
        }
    }
    let seen = walls.attention[10..].iter().filter(|a| **a > 0.0).count();
    anyhow::ensure!(
        seen == 12,
        "the corridor case sees {seen} wall rows, not 12"
    );
    let median = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let [a, b, c, d] = &mut samples;
    Ok((median(a), median(b), median(c), median(d)))
}

/// The machine's matrix speed: a 512³ f32 product through candle, median of 20 (FLOP/s).
fn matrix_flops_per_s() -> Result<f64> {
    use candle_core::{Device, Tensor};
    let n = 512;
    let a = Tensor::ones((n, n), candle_core::DType::F32, &Device::Cpu)?;
    let mut times = Vec::new();
    for _ in 0..22 {
        let t = std::time::Instant::now();
        std::hint::black_box(a.matmul(&a)?);
        times.push(t.elapsed().as_secs_f64());
    }
    times.sort_by(f64::total_cmp);
    Ok(2.0 * (n * n * n) as f64 / times[times.len() / 2])
}

/// `cargo xtask bench sarl [--json]`: SARL's training cost on the shipped config. Times the
/// ORCA demonstrations (300 episodes), imitation minibatches, reinforcement episodes
/// (lookahead acting and the 100 updates after each) on a network after one imitation
/// epoch; projects the full run and compares it with its arithmetic floor (FLOPs of every
/// forward and backward pass over the machine's matrix speed).
fn run_sarl(args: &Args) -> Result<()> {
    let spec = groupnav_train::RunSpec::new("configs/train/sarl.toml", crate::workspace_root());
    let (full, env) = groupnav_train::resolve_sarl(&spec)?;
    let mut cfg = full.clone();
    cfg.il.episodes = 300;
    cfg.il.epochs = 1;
    cfg.rl.episodes = 24;
    cfg.log.eval_every = 0;
    let mut trainer = baselines::SarlTrainer::new(cfg.clone(), &env)?;
    let t = std::time::Instant::now();
    let baselines::Progress::Demonstrations { samples, .. } = trainer.advance()? else {
        bail!("the first unit is the demonstrations")
    };
    let demo_s = t.elapsed().as_secs_f64();
    let t = std::time::Instant::now();
    trainer.advance()?;
    let epoch_s = t.elapsed().as_secs_f64();
    let il_batch_s = epoch_s / samples.div_ceil(cfg.il.batch_size) as f64;
    let (mut act_per_step, mut update_per_batch) = (Vec::new(), Vec::new());
    let (mut steps, mut timed) = (0u64, 0u64);
    for k in 0..cfg.rl.episodes {
        let baselines::Progress::Episode(ep) = trainer.advance()? else {
            bail!("reinforcement episodes follow the imitation epoch")
        };
        if k >= 4 {
            act_per_step.push(ep.act_s / ep.steps as f64);
            update_per_batch.push(ep.update_s / cfg.rl.train_batches as f64);
            steps += ep.steps;
            timed += 1;
        }
    }
    let med = |v: &mut Vec<f64>| {
        v.sort_by(f64::total_cmp);
        v[v.len() / 2]
    };
    let (act_step, rl_batch) = (med(&mut act_per_step), med(&mut update_per_batch));
    // The full run: its demonstration episodes, its epochs over the memory they fill (the
    // timed episodes' samples scaled up, at most the capacity), its RL episodes of as many
    // steps as the timed ones took, each followed by its updates.
    let il_samples = (samples as f64 * full.il.episodes as f64 / cfg.il.episodes as f64)
        .min(full.rl.capacity as f64);
    let steps_per_episode = steps as f64 / timed.max(1) as f64;
    let projected = demo_s * full.il.episodes as f64 / cfg.il.episodes as f64
        + full.il.epochs as f64 * (il_samples / full.il.batch_size as f64).ceil() * il_batch_s
        + full.rl.episodes as f64
            * (steps_per_episode * act_step + full.rl.train_batches as f64 * rl_batch);
    // Floor: 7.5 pedestrians on average (5 and 10 alternate); backward = 2 × forward.
    let f = policy::Layout::new(&full.net).forward_flops(7.5);
    let flops = 3.0 * f * full.il.epochs as f64 * il_samples
        + 3.0 * f * (full.rl.episodes * full.rl.train_batches) as f64 * full.rl.batch_size as f64
        + f * full.rl.episodes as f64 * steps_per_episode * full.net.n_actions as f64;
    let speed = matrix_flops_per_s()?;
    let floor = flops / speed;
    let report = serde_json::json!({
        "threads": rayon::current_num_threads(),
        "demonstrations_s_per_episode": demo_s / cfg.il.episodes as f64,
        "imitation_batch_s": il_batch_s,
        "rl_update_batch_s": rl_batch,
        "rl_act_s_per_step": act_step,
        "rl_steps_timed": steps,
        "rl_steps_per_episode": steps_per_episode,
        "imitation_samples_projected": il_samples,
        "projected_full_run_h": projected / 3600.0,
        "flop_full_run": flops,
        "matrix_flop_per_s": speed,
        "floor_h": floor / 3600.0,
        "ratio_to_floor": projected / floor,
    });
    if args.json {
        println!("{}", serde_json::to_string_pretty(&report)?);
    } else {
        println!(
            "SARL: demonstrations {:.1} ms/episode, imitation batch {:.2} ms, RL update batch {:.2} ms, lookahead act {:.2} ms/step; full run ≈ {:.2} h; floor {:.2e} FLOP at {:.0} GFLOP/s = {:.2} h; ratio {:.2}",
            1e3 * demo_s / cfg.il.episodes as f64,
            1e3 * il_batch_s,
            1e3 * rl_batch,
            1e3 * act_step,
            projected / 3600.0,
            flops,
            speed / 1e9,
            floor / 3600.0,
            projected / floor
        );
    }
    Ok(())
}
