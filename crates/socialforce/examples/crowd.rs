//! Steps the crowd room (`socialforce::scenarios::crowd_room`) with the crowd settings and
//! prints the median (and fastest) time per step: a quick way to profile the corrected profile
//! at scale.
//!
//! `cargo run --release -p socialforce --example crowd -- [AGENTS] [STEPS] [walking] [double]`
//! (`double`: the pair forces in double precision, where the crowd settings take single).
//! A crowd of more than 512 agents steps on rayon's threads (`RAYON_NUM_THREADS=1` for
//! one core), with the same positions on any number of them.

use std::time::Instant;

use socialforce::scenarios::crowd_room;
use socialforce::{Sim, SocialForceConfig};

fn main() -> Result<(), socialforce::Error> {
    let mut args = std::env::args().skip(1);
    let n: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(10_000);
    let steps: usize = args.next().and_then(|a| a.parse().ok()).unwrap_or(200);
    let flags: Vec<String> = args.collect();
    let walking = flags.iter().any(|a| a == "walking");
    let mut cfg = SocialForceConfig::crowd();
    if flags.iter().any(|a| a == "double") {
        cfg.social_force.single_precision = false;
    }
    cfg.scene.step_width = 0.01;
    let scene = crowd_room(n, walking, 1.3);
    let mut sim = Sim::new(cfg, &scene.agents, &scene.groups, &scene.obstacles)?;
    sim.step_n(5);
    let mut times = Vec::with_capacity(steps);
    for _ in 0..steps {
        let t = Instant::now();
        sim.step();
        times.push(t.elapsed().as_secs_f64() * 1e6);
    }
    times.sort_by(f64::total_cmp);
    // FNV-1a over the final positions' bits: equal between two builds when they step alike.
    let digest = sim
        .positions()
        .iter()
        .fold(0xcbf2_9ce4_8422_2325_u64, |h, p| {
            [p.x, p.y]
                .iter()
                .fold(h, |h, c| (h ^ c.to_bits()).wrapping_mul(0x100_0000_01b3))
        });
    println!(
        "{n} agents ({}): median {:.0} us per step over {steps} steps (fastest {:.0}), {:.1} candidate pairs per agent, positions {digest:016x}",
        if walking { "walking" } else { "rest" },
        times[steps / 2],
        times[0],
        sim.social_candidates() as f64 / n as f64
    );
    Ok(())
}
