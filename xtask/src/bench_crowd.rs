//! `cargo xtask bench socialforce --crowd [--vs-jupedsim]`: the corrected profile at crowd
//! scale (1,000 to 100,000 agents in a walled room, `socialforce::scenarios::crowd_room`),
//! side by side with JuPedSim 1.4.2's `SocialForceModel` on the same agents and walls,
//! each crowd timed in JuPedSim right before groupnav (`--rounds R`: R times over,
//! alternating, the speed-up the median of the rounds' own ratios).
//!
//! One iteration is one force evaluation and update of every agent, at JuPedSim's time
//! step (0.01 s) for both. Two states: every agent at rest (JuPedSim's own benchmark) and
//! every agent walking at 1.3 m/s towards the exit (a converging flow: the widest
//! velocity spread, so the longest reaches). JuPedSim is installed into
//! `target/jupedsim-venv` on first use.

use std::io::Write;
use std::time::{Duration, Instant};

use anyhow::{Context, Result};
use groupnav_benches::median_f64;
use serde::Serialize;
use socialforce::scenarios::crowd_room;
use socialforce::{Sim, SocialForceConfig};

/// The crowd sizes timed (`--max-agents` drops the larger ones).
const CROWDS: [usize; 5] = [1_000, 3_000, 10_000, 30_000, 100_000];
/// JuPedSim's default time step, used by both simulators.
const DT: f64 = 0.01;
/// Iterations before timing starts.
const WARMUP: usize = 5;
/// Iterations timed per sample, the same for every crowd: the agents accelerate from the
/// start (their reaches, so their candidates, grow), so that crowds timed over different
/// windows would not compare per agent. Each sample starts from the same warmed-up state.
const STEPS_PER_SAMPLE: usize = 10;
/// Preferred (and, walking, initial) speed of every agent, m/s.
const SPEED: f64 = 1.3;

#[derive(Serialize)]
struct CrowdRow {
    case: String,
    /// Threads groupnav ran on (JuPedSim: one).
    threads: usize,
    n_agents: usize,
    walking: bool,
    samples: usize,
    /// Rounds of JuPedSim and groupnav one after the other (`--rounds`): the times are the
    /// medians over them, the speed-up the median of their ratios.
    rounds: usize,
    median_step_us: f64,
    ns_per_agent: f64,
    candidate_pairs_per_agent: f64,
    candidate_pairs_per_s: f64,
    /// The largest difference, over agents, between the social force with the crowd's
    /// settings (pairs skipped, single precision) and with every pair in double precision
    /// (`pair_force_epsilon = 0`), m/s² (up to 10,000 agents).
    largest_skipped_force: Option<f64>,
    jupedsim_step_us: Option<f64>,
    speedup_vs_jupedsim: Option<f64>,
}

/// One crowd: its name, the scene and how it is timed.
struct Crowd {
    name: String,
    n: usize,
    walking: bool,
    steps_per_sample: usize,
    samples: usize,
}

fn crowds(max_agents: Option<usize>, passes: usize) -> Vec<Crowd> {
    let mut out = Vec::new();
    for n in CROWDS
        .into_iter()
        .filter(|&n| max_agents.is_none_or(|m| n <= m))
    {
        for walking in [false, true] {
            out.push(Crowd {
                name: format!("crowd/n{n}/{}", if walking { "walking" } else { "rest" }),
                n,
                walking,
                steps_per_sample: STEPS_PER_SAMPLE,
                samples: passes.max(1) * if n >= 30_000 { 3 } else { 5 },
            });
        }
    }
    out
}

fn config() -> SocialForceConfig {
    let mut cfg = SocialForceConfig::crowd();
    cfg.scene.step_width = DT;
    cfg
}

fn build(c: &Crowd) -> Result<Sim> {
    let scene = crowd_room(c.n, c.walking, SPEED);
    let mut sim = Sim::new(config(), &scene.agents, &scene.groups, &scene.obstacles)?;
    sim.step_n(WARMUP);
    Ok(sim)
}

/// The largest change in any agent's social force that the crowd settings' skipping makes,
/// against every pair evaluated, on `sim`'s state.
fn largest_skipped_force(sim: &Sim, c: &Crowd) -> Result<f64> {
    let scene = crowd_room(c.n, c.walking, SPEED);
    let mut cfg = config();
    cfg.social_force.pair_force_epsilon = 0.0;
    // Every pair, in double precision: what the crowd settings approximate.
    cfg.social_force.single_precision = false;
    let mut every = Sim::new(cfg, &scene.agents, &scene.groups, &scene.obstacles)?;
    every.set_state(sim.positions(), sim.velocities())?;
    every.compute_forces();
    let mut crowd = sim.clone();
    crowd.compute_forces();
    Ok(crowd
        .forces()
        .social
        .iter()
        .zip(&every.forces().social)
        .map(|(a, b)| (*a - *b).length())
        .fold(0.0, f64::max))
}

/// Median time per iteration over `samples` copies of `sim`, and the candidate pairs of
/// the last iteration.
fn time(sim: &Sim, c: &Crowd) -> (Duration, u64) {
    let mut times = Vec::with_capacity(c.samples);
    let mut candidates = 0;
    for _ in 0..c.samples {
        let mut s = sim.clone();
        let t = Instant::now();
        s.step_n(c.steps_per_sample);
        times.push(t.elapsed() / c.steps_per_sample as u32);
        candidates = s.social_candidates();
    }
    (groupnav_benches::median(&times), candidates)
}

pub(crate) fn run(
    max_agents: Option<usize>,
    passes: usize,
    rounds: usize,
    vs: bool,
    threads: &[usize],
    json: bool,
) -> Result<()> {
    anyhow::ensure!(rounds > 0, "--rounds: 0 rounds time nothing");
    let pools = threads
        .iter()
        .map(|&t| {
            anyhow::ensure!(t > 0, "--threads: {t} is not a number of threads");
            Ok((t, rayon::ThreadPoolBuilder::new().num_threads(t).build()?))
        })
        .collect::<Result<Vec<_>>>()?;
    let list = crowds(max_agents, passes);
    let mut rows = Vec::new();
    for c in &list {
        let sim = build(c)?;
        let skipped = (c.n <= 10_000)
            .then(|| largest_skipped_force(&sim, c))
            .transpose()?;
        // Seconds per iteration by round: JuPedSim's, and groupnav's on each pool.
        let mut peer = Vec::with_capacity(rounds);
        let mut ours = vec![Vec::with_capacity(rounds); pools.len()];
        let mut candidates = 0;
        for _ in 0..rounds {
            // JuPedSim on this crowd just before groupnav, not every crowd's first: on a
            // shared machine the load drifts over the minutes a whole pass takes.
            if vs {
                let t = time_jupedsim(std::slice::from_ref(c))?;
                let t = t.get(&c.name).copied();
                peer.push(t.with_context(|| format!("JuPedSim gave no time for {}", c.name))?);
            }
            for ((_, pool), ours) in pools.iter().zip(&mut ours) {
                let (step, last) = pool.install(|| time(&sim, c));
                ours.push(step.as_secs_f64());
                candidates = last;
            }
        }
        for ((threads, _), ours) in pools.iter().zip(&ours) {
            let s = median_f64(ours);
            let speedup = (!peer.is_empty()).then(|| {
                let ratios: Vec<f64> = peer.iter().zip(ours).map(|(p, o)| p / o).collect();
                median_f64(&ratios)
            });
            rows.push(CrowdRow {
                case: c.name.clone(),
                threads: *threads,
                n_agents: c.n,
                walking: c.walking,
                samples: c.samples,
                rounds,
                median_step_us: s * 1e6,
                ns_per_agent: s * 1e9 / c.n as f64,
                candidate_pairs_per_agent: candidates as f64 / c.n as f64,
                candidate_pairs_per_s: candidates as f64 / s,
                largest_skipped_force: skipped,
                jupedsim_step_us: (!peer.is_empty()).then(|| median_f64(&peer) * 1e6),
                speedup_vs_jupedsim: speedup,
            });
            if !json {
                print_row(rows.last().expect("just pushed"), rows.len() == 1);
            }
        }
    }
    if json {
        println!("{}", serde_json::to_string_pretty(&rows)?);
    }
    Ok(())
}

fn print_row(r: &CrowdRow, header: bool) {
    if header {
        println!(
            "{:<22} {:>7} {:>7} {:>6} {:>12} {:>10} {:>12} {:>13} {:>14} {:>9}",
            "case",
            "threads",
            "samples",
            "rounds",
            "step (µs)",
            "ns/agent",
            "pairs/agent",
            "skipped m/s²",
            "jupedsim (µs)",
            "speedup"
        );
    }
    let peer = r
        .jupedsim_step_us
        .map_or("-".to_owned(), |v| format!("{v:.0}"));
    let speedup = r
        .speedup_vs_jupedsim
        .map_or("-".to_owned(), |v| format!("{v:.1}x"));
    let skipped = r
        .largest_skipped_force
        .map_or("-".to_owned(), |v| format!("{v:.1e}"));
    println!(
        "{:<22} {:>7} {:>7} {:>6} {:>12.1} {:>10.1} {:>12.1} {:>13} {:>14} {:>9}",
        r.case,
        r.threads,
        r.samples,
        r.rounds,
        r.median_step_us,
        r.ns_per_agent,
        r.candidate_pairs_per_agent,
        skipped,
        peer,
        speedup
    );
    let _ = std::io::stdout().flush();
}

/// Installs JuPedSim 1.4.2 into `target/jupedsim-venv` if needed and times every crowd
/// there: median seconds per iteration by name.
fn time_jupedsim(list: &[Crowd]) -> Result<std::collections::BTreeMap<String, f64>> {
    let jobs: Vec<serde_json::Value> = list
        .iter()
        .map(|c| {
            let scene = crowd_room(c.n, c.walking, SPEED);
            let side = scene.obstacles[1].start.x;
            let goal = scene.agents[0].goal;
            let pos: Vec<[f64; 2]> = scene.agents.iter().map(|a| a.position.into()).collect();
            let vel: Vec<[f64; 2]> = scene.agents.iter().map(|a| a.velocity.into()).collect();
            serde_json::json!({
                "name": c.name, "side": side, "positions": pos, "velocities": vel,
                "goal": [goal.x, goal.y], "desired_speed": SPEED, "dt": DT, "warmup": WARMUP,
                "steps_per_sample": c.steps_per_sample, "samples": c.samples.min(3),
            })
        })
        .collect();
    crate::bench::run_peer(
        &crate::bench::Peer {
            venv: "target/jupedsim-venv",
            import: "jupedsim, shapely",
            packages: &["jupedsim==1.4.2", "shapely"],
            script: "xtask/python/time_jupedsim.py",
            name: "JuPedSim",
        },
        &jobs,
    )
}
