//! Criterion benches of the simulator step at a few sizes (the full grid of cases lives in the
//! top-level `benches/` crate and `cargo xtask bench socialforce`).

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use socialforce::scenarios::circle_crossing;
use socialforce::{Profile, Sim, SocialForceConfig};

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("sim_step");
    for profile in [Profile::Corrected, Profile::PySocialForce] {
        for n in [10, 50, 200] {
            let scene = circle_crossing(n, false);
            let cfg = SocialForceConfig {
                profile,
                ..SocialForceConfig::default()
            };
            let sim = Sim::new(cfg, &scene.agents, &scene.groups, &scene.obstacles).unwrap();
            group.throughput(Throughput::Elements(n as u64));
            group.bench_function(format!("{profile:?}/{n}"), |b| {
                b.iter_batched_ref(|| sim.clone(), |s| s.step(), BatchSize::SmallInput)
            });
        }
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
