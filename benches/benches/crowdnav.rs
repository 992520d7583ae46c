//! Criterion bench of one environment step (step and observation under a fixed action) with
//! 5 and 10 pedestrians.

use criterion::{Criterion, Throughput, criterion_group, criterion_main};
use groupnav_benches::{bench_action, crowdnav_cases};

fn env_step(c: &mut Criterion) {
    let mut group = c.benchmark_group("crowdnav_step");
    group.throughput(Throughput::Elements(1));
    for case in crowdnav_cases().into_iter().filter(|c| c.n_envs == 1) {
        let mut env = crowdnav::Env::new(case.config(), 0).unwrap();
        let mut obs = vec![0f32; env.joint_state_len()];
        let mut mask = vec![0f32; env.config().humans.max_humans];
        let action = bench_action(&env);
        group.bench_function(case.name(), |b| {
            b.iter(|| {
                let step = env.step(action).unwrap();
                if step.outcome.is_some() {
                    let next = env.episode() + 1;
                    env.reset(next).unwrap();
                }
                env.write_joint_state(&mut obs, &mut mask);
            })
        });
    }
    group.finish();
}

criterion_group!(benches, env_step);
criterion_main!(benches);
