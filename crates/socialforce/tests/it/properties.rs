//! Property tests over random scenes: every output stays finite, the corrected social force
//! is antisymmetric and rotation invariant, speeds respect the cap, and the pair cut-off
//! changes nothing beyond its documented bound.

use proptest::prelude::*;
use socialforce::{Agent, Profile, Segment, Sim, SocialForceConfig, Vec2};

fn vec2(range: f64) -> impl Strategy<Value = Vec2> {
    (-range..range, -range..range).prop_map(|(x, y)| Vec2::new(x, y))
}

fn agents(max: usize) -> impl Strategy<Value = Vec<Agent>> {
    prop::collection::vec(
        (
            vec2(6.0),
            vec2(1.5),
            vec2(6.0),
            prop::option::of(0.0..2.0f64),
        ),
        0..max,
    )
    .prop_map(|xs| {
        xs.into_iter()
            .map(|(p, v, g, s)| Agent {
                preferred_speed: s,
                ..Agent::new(p, v, g)
            })
            .collect()
    })
}

/// Consecutive agents grouped into twos and threes.
fn groups_for(n: usize) -> Vec<Vec<usize>> {
    let mut groups = Vec::new();
    let mut i = 0;
    while i + 1 < n {
        let k = if i % 5 == 0 { 3 } else { 2 }.min(n - i);
        groups.push((i..i + k).collect());
        i += k;
    }
    groups
}

fn rotate(v: Vec2, angle: f64) -> Vec2 {
    Vec2::from_angle(angle).rotate(v)
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(64))]

    #[test]
    fn every_output_is_finite(agents in agents(12), walls in prop::collection::vec((vec2(6.0), vec2(6.0)), 0..3), pyprofile in any::<bool>()) {
        let walls: Vec<Segment> = walls.into_iter().filter(|(a, b)| a != b).map(|(a, b)| Segment::new(a, b)).collect();
        let cfg = if pyprofile { SocialForceConfig::pysocialforce() } else { SocialForceConfig::default() };
        let groups = groups_for(agents.len());
        let mut sim = Sim::new(cfg, &agents, &groups, &walls).unwrap();
        for _ in 0..10 {
            sim.step();
            prop_assert!(sim.positions().iter().chain(sim.velocities()).all(|v| v.is_finite()));
            let f = sim.forces();
            prop_assert!(f.social.iter().chain(&f.desired).chain(&f.obstacle).chain(&f.group_coherence).chain(&f.group_repulsive).all(|v| v.is_finite()));
            for (v, cap) in sim.velocities().iter().zip(sim.max_speeds()) {
                prop_assert!(v.length() <= cap * (1.0 + 1e-12) + 1e-12);
            }
        }
    }

    #[test]
    fn corrected_pair_forces_are_equal_and_opposite(pi in vec2(5.0), vi in vec2(1.5), pj in vec2(5.0), vj in vec2(1.5)) {
        let mut cfg = SocialForceConfig::default();
        cfg.social_force.pair_force_epsilon = 0.0;
        let agents = [Agent::new(pi, vi, Vec2::ZERO), Agent::new(pj, vj, Vec2::ZERO)];
        let sim = Sim::new(cfg, &agents, &[], &[]).unwrap();
        let fij = sim.social_force_between(0, 1);
        let fji = sim.social_force_between(1, 0);
        prop_assert!((fij + fji).length() <= 1e-12 * fij.length().max(1.0), "{fij:?} vs {fji:?}");
    }

    #[test]
    fn corrected_social_force_is_rotation_invariant(agents in agents(8), angle in 0.0..std::f64::consts::TAU) {
        let cfg = SocialForceConfig::default();
        let rotated: Vec<Agent> = agents.iter().map(|a| Agent {
            position: rotate(a.position, angle),
            velocity: rotate(a.velocity, angle),
            goal: rotate(a.goal, angle),
            ..*a
        }).collect();
        let mut sim = Sim::new(cfg.clone(), &agents, &[], &[]).unwrap();
        let mut rot = Sim::new(cfg, &rotated, &[], &[]).unwrap();
        sim.compute_forces();
        rot.compute_forces();
        for (f, g) in sim.forces().social.iter().zip(&rot.forces().social) {
            prop_assert!((rotate(*f, angle) - *g).length() <= 1e-9 * f.length().max(1.0), "{f:?} vs {g:?}");
        }
    }

    #[test]
    fn pair_cutoff_stays_within_its_bound(agents in agents(30)) {
        let cut = SocialForceConfig::default();
        let mut exact = cut.clone();
        exact.social_force.pair_force_epsilon = 0.0;
        let n = agents.len();
        let mut a = Sim::new(cut.clone(), &agents, &[], &[]).unwrap();
        let mut b = Sim::new(exact, &agents, &[], &[]).unwrap();
        a.compute_forces();
        b.compute_forces();
        let bound = n as f64 * cut.social_force.pair_force_epsilon + 1e-12;
        for (f, g) in a.forces().social.iter().zip(&b.forces().social) {
            prop_assert!((*f - *g).length() <= bound, "{f:?} vs {g:?}");
        }
    }

    #[test]
    fn profiles_agree_where_no_quirk_applies(pi in vec2(5.0), vi in vec2(1.5), pj in vec2(5.0), vj in vec2(1.5)) {
        // The social pair force differs between profiles only through the angle wrap.
        let mut py = SocialForceConfig::pysocialforce();
        py.social_force.pair_force_epsilon = 0.0;
        let mut co = SocialForceConfig { profile: Profile::Corrected, ..py.clone() };
        co.social_force.pair_force_epsilon = 0.0;
        let agents = [Agent::new(pi, vi, Vec2::ZERO), Agent::new(pj, vj, Vec2::ZERO)];
        let s_py = Sim::new(py, &agents, &[], &[]).unwrap();
        let s_co = Sim::new(co, &agents, &[], &[]).unwrap();
        let d = pi - pj;
        let e = d / d.length();
        let w = 2.0 * (vj - vi) + e;
        let raw = w.y.atan2(w.x) - e.y.atan2(e.x);
        if raw.abs() < std::f64::consts::PI - 1e-6 {
            let (f, g) = (s_py.social_force_between(0, 1), s_co.social_force_between(0, 1));
            prop_assert!((f - g).length() <= 1e-12 * f.length().max(1.0), "{f:?} vs {g:?}");
        }
    }
}
