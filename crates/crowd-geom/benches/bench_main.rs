//! Criterion benches of the geometry kernels that run every environment step.

use criterion::{Criterion, criterion_group, criterion_main};
use crowd_geom::{ConvexHull, Vec2, closest_approach_discs};
use std::hint::black_box;

fn kernels(c: &mut Criterion) {
    let members = [
        Vec2::new(0.0, 0.0),
        Vec2::new(0.8, 0.1),
        Vec2::new(0.4, 0.7),
        Vec2::new(0.3, 0.3),
    ];
    let mut hull = ConvexHull::from_points(&members);
    c.bench_function("hull_recompute_4", |b| {
        b.iter(|| hull.recompute(black_box(&members)))
    });
    let hull = ConvexHull::from_points(&members);
    c.bench_function("distance_point_hull_4", |b| {
        b.iter(|| hull.distance_to_point(black_box(Vec2::new(2.0, 1.0))))
    });
    c.bench_function("closest_approach_discs", |b| {
        b.iter(|| {
            closest_approach_discs(
                black_box(Vec2::new(0.0, -4.0)),
                black_box(Vec2::new(0.0, 1.0)),
                0.3,
                black_box(Vec2::new(1.0, -3.0)),
                black_box(Vec2::new(-1.0, 0.0)),
                0.3,
                0.25,
            )
        })
    });
}

criterion_group!(benches, kernels);
criterion_main!(benches);
