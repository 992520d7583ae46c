//! Property tests: distances are non-negative and consistent, hulls contain their points.

use crowd_geom::{
    ConvexHull, Real, Vec2, closest_approach_discs, distance_point_polygon, distance_point_segment,
};
use proptest::prelude::*;

fn point() -> impl Strategy<Value = Vec2> {
    (-10.0..10.0f64, -10.0..10.0f64).prop_map(|(x, y)| Vec2::new(x, y))
}

proptest! {
    #[test]
    fn segment_distance_is_symmetric_in_the_ends_and_bounded(p in point(), a in point(), b in point()) {
        let d = distance_point_segment(p, a, b);
        prop_assert!(d >= 0.0);
        prop_assert!((d - distance_point_segment(p, b, a)).abs() <= 1e-12);
        prop_assert!(d <= (p - a).length() + 1e-12);
        prop_assert!(d <= (p - b).length() + 1e-12);
    }

    #[test]
    fn hull_contains_every_input_point(pts in prop::collection::vec(point(), 1..12), q in point()) {
        let hull = ConvexHull::from_points(&pts);
        for p in &pts {
            prop_assert!(hull.distance_to_point(*p) <= 1e-9, "{p:?} outside {:?}", hull.vertices());
        }
        // The hull's distance never exceeds the distance to its nearest input point.
        let nearest = pts.iter().map(|p| (q - *p).length()).fold(Real::INFINITY, Real::min);
        prop_assert!(hull.distance_to_point(q) <= nearest + 1e-9);
        prop_assert!(hull.distance_to_point(q) >= 0.0);
    }

    #[test]
    fn polygon_distance_is_1_lipschitz(pts in prop::collection::vec(point(), 3..10), p in point(), q in point()) {
        let hull = ConvexHull::from_points(&pts);
        let dp = distance_point_polygon(p, hull.vertices());
        let dq = distance_point_polygon(q, hull.vertices());
        prop_assert!((dp - dq).abs() <= (p - q).length() + 1e-9);
    }

    #[test]
    fn closest_approach_is_symmetric_and_below_the_end_gaps(
        pa in point(), va in point(), pb in point(), vb in point(), dt in 0.0..1.0f64,
    ) {
        let gap = closest_approach_discs(pa, va, 0.3, pb, vb, 0.2, dt);
        let swapped = closest_approach_discs(pb, vb, 0.2, pa, va, 0.3, dt);
        prop_assert!((gap - swapped).abs() <= 1e-9);
        prop_assert!(gap <= (pb - pa).length() - 0.5 + 1e-9);
        prop_assert!(gap <= ((pb + vb * dt) - (pa + va * dt)).length() - 0.5 + 1e-9);
    }
}

proptest! {
    #[test]
    fn hull_has_the_vertices_parry_finds(pts in prop::collection::vec(point(), 3..12)) {
        let ours = ConvexHull::from_points(&pts);
        let theirs = parry2d_f64::transformation::convex_hull(&pts);
        if theirs.len() >= 3 {
            // Same polygon: every vertex of one is a vertex of the other, up to collinear
            // points parry may keep.
            for v in ours.vertices() {
                prop_assert!(theirs.iter().any(|w| (*v - *w).length() < 1e-12), "{v:?} not in {theirs:?}");
            }
            for w in &theirs {
                prop_assert!(ours.distance_to_point(*w) < 1e-9);
            }
        }
    }
}
