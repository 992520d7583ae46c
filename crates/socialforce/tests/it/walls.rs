//! The corrected profile's wall force against a sum over every segment written out here,
//! and a simulator rebuilt on the same walls ([`Sim::with_agents`]) against a new one.

use socialforce::{Agent, Profile, Segment, Sim, SocialForceConfig, Vec2};

/// A hall of short segments with pillars: many walls, most far from any one agent.
fn hall() -> Vec<Segment> {
    let mut walls = Vec::new();
    let corners = [
        Vec2::new(-12.0, -6.0),
        Vec2::new(12.0, -6.0),
        Vec2::new(12.0, 6.0),
        Vec2::new(-12.0, 6.0),
    ];
    for k in 0..4 {
        let (a, b) = (corners[k], corners[(k + 1) % 4]);
        let n = ((b - a).length() / 0.5).round() as usize;
        for i in 0..n {
            let t = |i: usize| a + (b - a) * (i as f64 / n as f64);
            walls.push(Segment::new(t(i), t(i + 1)));
        }
    }
    for i in 0..7 {
        for j in 0..3 {
            let c = Vec2::new(-9.0 + 3.0 * i as f64, -3.0 + 3.0 * j as f64);
            let corner =
                |k: usize| c + Vec2::from_angle(std::f64::consts::TAU * k as f64 / 6.0) * 0.3;
            for k in 0..6 {
                walls.push(Segment::new(corner(k), corner(k + 1)));
            }
        }
    }
    walls
}

/// `factor · Σ ê·exp(−(d − r)/σ)` over every segment with `d < threshold + 2r`, in order.
fn every_segment(cfg: &SocialForceConfig, walls: &[Segment], p: Vec2) -> Vec2 {
    let (r, o) = (cfg.scene.agent_radius, &cfg.obstacle_force);
    let mut f = Vec2::ZERO;
    for s in walls {
        let d = s.end - s.start;
        let t = ((p - s.start).dot(d) / d.length_squared()).clamp(0.0, 1.0);
        let e = p - (s.start + d * t);
        let dist = e.length();
        if dist < o.threshold + 2.0 * r {
            let dir = if dist > 0.0 {
                e / dist
            } else {
                Vec2::new(-d.y, d.x) / d.length()
            };
            f += dir * (-(dist - r) / o.sigma).exp();
        }
    }
    f * o.factor
}

fn corrected() -> SocialForceConfig {
    SocialForceConfig {
        profile: Profile::Corrected,
        ..SocialForceConfig::default()
    }
}

#[test]
fn the_wall_force_is_the_sum_over_every_segment() {
    let cfg = corrected();
    let walls = hall();
    // Agents everywhere in and around the hall: beside walls, on them, inside pillars,
    // far outside.
    let mut agents = Vec::new();
    for i in 0..61 {
        for j in 0..37 {
            let p = Vec2::new(
                -15.0 + 0.5 * i as f64 + 0.013 * j as f64,
                -9.0 + 0.5 * j as f64,
            );
            agents.push(Agent::new(p, Vec2::ZERO, Vec2::new(20.0, 0.0)));
        }
    }
    agents.push(Agent::new(Vec2::new(-9.0, -3.0), Vec2::ZERO, Vec2::ZERO));
    agents.push(Agent::new(walls[3].start, Vec2::ZERO, Vec2::ZERO));
    agents.push(Agent::new(Vec2::new(1.0e4, -3.0e4), Vec2::ZERO, Vec2::ZERO));
    let mut sim = Sim::new(cfg.clone(), &agents, &[], &walls).unwrap();
    sim.compute_forces();
    let mut pushed = 0;
    for (a, got) in agents.iter().zip(&sim.forces().obstacle) {
        let want = every_segment(&cfg, &walls, a.position);
        assert!(
            (*got - want).length() <= 1e-12 * want.length().max(1.0),
            "at {:?}: {got:?} against {want:?}",
            a.position
        );
        assert_eq!(*got, sim.obstacle_force_at(a.position));
        pushed += usize::from(want != Vec2::ZERO);
    }
    assert!(pushed > agents.len() / 2, "{pushed} of {}", agents.len());
}

#[test]
fn a_simulator_on_the_same_walls_steps_as_a_new_one() {
    let walls = hall();
    let agents = |shift: f64| -> Vec<Agent> {
        (0..30)
            .map(|k| {
                let p = Vec2::new(-10.5 + 0.7 * k as f64, -4.5 + shift + 0.3 * (k % 7) as f64);
                Agent::new(
                    p,
                    Vec2::new(0.5, 0.1 * (k % 3) as f64),
                    Vec2::new(-p.x, -p.y),
                )
            })
            .collect()
    };
    let groups = vec![vec![0, 1, 2], vec![5, 6]];
    for profile in [Profile::Corrected, Profile::PySocialForce] {
        let cfg = SocialForceConfig {
            profile,
            ..SocialForceConfig::default()
        };
        let mut first = Sim::new(cfg.clone(), &agents(0.0), &groups, &walls).unwrap();
        first.step_n(5);
        let mut rebuilt = first.with_agents(&agents(0.4), &groups).unwrap();
        let mut new = Sim::new(cfg, &agents(0.4), &groups, &walls).unwrap();
        assert_eq!(rebuilt.steps(), 0);
        for _ in 0..40 {
            rebuilt.step();
            new.step();
        }
        assert_eq!(rebuilt.positions(), new.positions(), "{profile:?}");
        assert_eq!(rebuilt.velocities(), new.velocities(), "{profile:?}");
        assert_eq!(rebuilt.forces(), new.forces(), "{profile:?}");
        assert_eq!(rebuilt.walls(), new.walls());
        // Its inputs are checked as a new simulator's are.
        assert!(first.with_agents(&agents(0.0), &[vec![0, 99]]).is_err());
        let mut bad = agents(0.0);
        bad[3].position.x = f64::NAN;
        assert!(first.with_agents(&bad, &[]).is_err());
    }
}
