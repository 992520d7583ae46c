//! Bad input is a typed error at construction that names the agent, group, obstacle or field.

use socialforce::{Agent, Error, Segment, Sim, SocialForceConfig, Vec2};

fn agent(x: f64) -> Agent {
    Agent::new(
        Vec2::new(x, 0.0),
        Vec2::new(1.0, 0.0),
        Vec2::new(x + 5.0, 0.0),
    )
}

fn build(agents: &[Agent], groups: &[Vec<usize>], walls: &[Segment]) -> Result<Sim, Error> {
    Sim::new(SocialForceConfig::default(), agents, groups, walls)
}

#[test]
fn non_finite_agent_fields_name_agent_and_field() {
    let mut a = [agent(0.0), agent(1.0)];
    a[1].velocity.y = f64::NAN;
    let err = build(&a, &[], &[]).unwrap_err();
    assert!(
        matches!(
            err,
            Error::NonFiniteAgent {
                agent: 1,
                field: "velocity",
                ..
            }
        ),
        "{err}"
    );
    assert!(err.to_string().contains("agent 1"));

    let mut a = [agent(0.0)];
    a[0].goal.x = f64::INFINITY;
    assert!(matches!(
        build(&a, &[], &[]).unwrap_err(),
        Error::NonFiniteAgent {
            agent: 0,
            field: "goal",
            ..
        }
    ));
    let a = [agent(0.0).with_preferred_speed(-1.0)];
    assert!(matches!(
        build(&a, &[], &[]).unwrap_err(),
        Error::NegativeSpeed { agent: 0, .. }
    ));
}

#[test]
fn bad_groups() {
    let a = [agent(0.0), agent(1.0), agent(2.0)];
    assert!(matches!(
        build(&a, &[vec![0, 3]], &[]).unwrap_err(),
        Error::GroupIndexOutOfRange {
            group: 0,
            agent: 3,
            n_agents: 3
        }
    ));
    assert!(matches!(
        build(&a, &[vec![0], vec![1, 2, 1]], &[]).unwrap_err(),
        Error::GroupRepeatedAgent { group: 1, agent: 1 }
    ));
    assert!(matches!(
        build(&a, &[vec![]], &[]).unwrap_err(),
        Error::EmptyGroup { group: 0 }
    ));
}

#[test]
fn bad_walls() {
    let a = [agent(0.0)];
    let p = Vec2::new(1.0, 1.0);
    let err = build(
        &a,
        &[],
        &[Segment::new(Vec2::ZERO, Vec2::X), Segment::new(p, p)],
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::BadObstacle { obstacle: 1, .. }),
        "{err}"
    );
    let err = build(
        &a,
        &[],
        &[Segment::new(Vec2::ZERO, Vec2::new(f64::NAN, 0.0))],
    )
    .unwrap_err();
    assert!(
        matches!(err, Error::BadObstacle { obstacle: 0, .. }),
        "{err}"
    );
}

#[test]
fn bad_config_value() {
    let mut cfg = SocialForceConfig::default();
    cfg.desired_force.relaxation_time = 0.0;
    let err = Sim::new(cfg, &[agent(0.0)], &[], &[]).unwrap_err();
    assert!(
        err.to_string().contains("desired_force.relaxation_time"),
        "{err}"
    );
}

#[test]
fn degenerate_scenes_stay_finite() {
    for cfg in [
        SocialForceConfig::default(),
        SocialForceConfig::pysocialforce(),
    ] {
        // No agents, no walls.
        let mut sim = Sim::new(cfg.clone(), &[], &[], &[]).unwrap();
        sim.step_n(3);
        assert_eq!(sim.n_agents(), 0);
        // Two agents on one spot with equal velocities (NaN in PySocialForce), one on its goal.
        let same = Agent::new(
            Vec2::new(1.0, 1.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(6.0, 1.0),
        );
        let on_goal = Agent::new(
            Vec2::new(3.0, 3.0),
            Vec2::new(0.5, 0.0),
            Vec2::new(3.0, 3.0),
        );
        let mut sim = Sim::new(cfg.clone(), &[same, same, on_goal], &[vec![0, 2]], &[]).unwrap();
        sim.step_n(20);
        assert!(
            sim.positions()
                .iter()
                .chain(sim.velocities())
                .all(|v| v.is_finite())
        );
        assert_eq!(
            sim.positions()[2],
            Vec2::new(3.0, 3.0),
            "an agent on its goal stays there"
        );
    }
}

#[test]
fn malformed_toml_names_file_line_and_key() {
    let dir = std::env::temp_dir().join(format!("socialforce-bad-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("bad.toml");
    std::fs::write(
        &path,
        "profile = \"corrected\"\n\n[social_force]\nfactr = 5.1\n",
    )
    .unwrap();
    let err = SocialForceConfig::from_toml_file(&path)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("bad.toml") && err.contains("factr") && err.contains("line 4"),
        "{err}"
    );
    std::fs::write(&path, "profile = \"python\"\n").unwrap();
    let err = SocialForceConfig::from_toml_file(&path)
        .unwrap_err()
        .to_string();
    assert!(err.contains("profile") || err.contains("python"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bad_state_updates() {
    let mut sim = build(&[agent(0.0), agent(1.0)], &[], &[]).unwrap();
    let err = sim.set_agent(2, Vec2::ZERO, Vec2::ZERO).unwrap_err();
    assert!(
        matches!(
            err,
            Error::AgentOutOfRange {
                agent: 2,
                n_agents: 2
            }
        ),
        "{err}"
    );
    let err = sim
        .set_agent(0, Vec2::new(f64::NAN, 0.0), Vec2::ZERO)
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::NonFiniteAgent {
                agent: 0,
                field: "position",
                ..
            }
        ),
        "{err}"
    );
    let err = sim
        .set_state(&[Vec2::ZERO], &[Vec2::ZERO, Vec2::ZERO])
        .unwrap_err();
    assert!(
        matches!(
            err,
            Error::WrongLength {
                field: "position",
                got: 1,
                n_agents: 2
            }
        ),
        "{err}"
    );
    // Nothing changed after the rejected updates.
    assert_eq!(sim.positions()[0], Vec2::new(0.0, 0.0));
}
