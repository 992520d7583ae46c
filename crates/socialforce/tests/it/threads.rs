//! The crowd settings work on chunks of a large crowd on rayon's threads: the same
//! trajectories to the bit on any number of them.

use socialforce::scenarios::crowd_room;
use socialforce::{Sim, SocialForceConfig};

fn run(threads: usize, walking: bool) -> Vec<u64> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    let scene = crowd_room(2_500, walking, 1.3);
    let mut cfg = SocialForceConfig::crowd();
    cfg.scene.step_width = 0.01;
    let mut sim = Sim::new(cfg, &scene.agents, &scene.groups, &scene.obstacles).unwrap();
    pool.install(|| sim.step_n(4));
    sim.positions()
        .iter()
        .chain(sim.velocities())
        .flat_map(|p| [p.x.to_bits(), p.y.to_bits()])
        .collect()
}

#[test]
fn a_crowd_steps_alike_on_any_number_of_threads() {
    for walking in [false, true] {
        let one = run(1, walking);
        for threads in [2, 3] {
            assert!(
                run(threads, walking) == one,
                "{threads} threads, walking {walking}"
            );
        }
    }
}
