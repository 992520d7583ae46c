//! Criterion bench of one `socialforce::Sim::step` per case (throughput in agent-steps).

use criterion::{BatchSize, Criterion, Throughput, criterion_group, criterion_main};
use groupnav_benches::socialforce_cases;

fn step(c: &mut Criterion) {
    let mut group = c.benchmark_group("socialforce_step");
    for case in socialforce_cases() {
        let sim = case.build();
        group.throughput(Throughput::Elements(case.n_agents as u64));
        group.bench_function(case.name(), |b| {
            b.iter_batched_ref(|| sim.clone(), |s| s.step(), BatchSize::SmallInput)
        });
    }
    group.finish();
}

criterion_group!(benches, step);
criterion_main!(benches);
