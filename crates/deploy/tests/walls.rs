//! The controller with a static map: a model that cannot see walls refuses one; a
//! wall-aware network replays a scenario's episode command for command (the environment's
//! own acting, walls and nearest pedestrians included) and acts on an empty view.

use std::path::{Path, PathBuf};

use crowdnav::{Action, Env, EnvConfig, Vec2};
use eval::{Choice, Policy as _};
use groupnav_deploy::{Controller, ControllerConfig, Detection, command, observed_env};
use policy::{AttentionNet, NetConfig};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

/// An untrained wall-aware network (its commands are as good as any for replaying).
fn wall_model(cfg: &EnvConfig) -> Choice {
    let net = AttentionNet::new(
        NetConfig {
            max_walls: 12,
            mlp_walls: vec![150, 100],
            ..NetConfig::default()
        },
        7,
    )
    .unwrap();
    let dir = std::env::temp_dir().join(format!("groupnav-deploy-walls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let path = dir.join("walls.safetensors");
    policy::file::save_reading(&net, "walls", "wall-rows/1", serde_json::Value::Null, &path)
        .unwrap();
    Choice::parse(&format!("learned={}", path.display()), cfg).unwrap()
}

fn scenario(name: &str) -> EnvConfig {
    EnvConfig::from_toml_file(&crowdnav::suite::path(&configs(), name)).unwrap()
}

#[test]
fn a_model_blind_to_walls_refuses_a_map() {
    let paper = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../models/group_aware.safetensors");
    let choice =
        Choice::parse(&format!("learned={}", paper.display()), &EnvConfig::paper()).unwrap();
    let mut ctl = Controller::new(
        choice.clone(),
        EnvConfig::paper(),
        Vec2::new(0.0, 4.0),
        ControllerConfig::default(),
    )
    .unwrap();
    let walls = scenario("narrow_doorway").scene.walls;
    let err = ctl.set_walls(walls.clone()).unwrap_err().to_string();
    assert!(err.contains("cannot see walls"), "{err}");
    let mut world = EnvConfig::paper();
    world.scene.walls = walls;
    let err = Controller::new(choice, world, Vec2::ZERO, ControllerConfig::default())
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("cannot see walls"), "{err}");
}

#[test]
fn a_wall_aware_model_replays_a_scenario_command_for_command() {
    for name in ["group_at_doorway", "crowd_navigation"] {
        let cfg = scenario(name);
        let choice = wall_model(&cfg);
        let mut env = Env::new(cfg.clone(), 5).unwrap();
        env.reset(2).unwrap();
        let mut agent = choice.make();
        let mut ctl = Controller::new(
            choice,
            cfg.clone(),
            env.robot().goal,
            ControllerConfig {
                speed_scale: 1.0,
                ..ControllerConfig::default()
            },
        )
        .unwrap();
        let mut compared = 0;
        for step in 0..60 {
            let seen: Vec<Detection> = env
                .present()
                .map(|i| Detection {
                    id: i as u64,
                    position: env.sim().positions()[i],
                    velocity: None,
                })
                .collect();
            let got = ctl.update(env.time(), env.robot().position, &seen).unwrap();
            // The evaluation's own action in the environment itself.
            let want = command(&mut agent, &env).unwrap();
            // From the second step on a track's finite difference is the simulator's
            // velocity (a pedestrian that just appeared has none yet).
            if step > 0 && !env.human_entered().iter().any(|e| *e) {
                assert!(
                    (got - want).length() < 1e-9,
                    "{name} step {step}: {got} vs {want}"
                );
                compared += 1;
            }
            if env.step(Action::Velocity(got)).unwrap().outcome.is_some() {
                break;
            }
        }
        assert!(compared > 5, "{name}: {compared}");
    }
}

#[test]
fn with_nobody_in_view_a_wall_aware_model_still_acts() {
    let cfg = scenario("narrow_doorway");
    let choice = wall_model(&cfg);
    let env = Env::new(cfg.clone(), 0).unwrap();
    let (robot, goal) = (env.robot().position, env.robot().goal);
    let mut ctl = Controller::new(
        choice.clone(),
        cfg.clone(),
        goal,
        ControllerConfig {
            speed_scale: 1.0,
            ..ControllerConfig::default()
        },
    )
    .unwrap();
    let got = ctl.update(0.0, robot, &[]).unwrap();
    let probe = observed_env(&cfg, 10, true, (robot, Vec2::ZERO), goal, &[]).unwrap();
    assert_eq!(probe.present().count(), 0);
    let mut agent = choice.make();
    let want = match agent.act(&probe) {
        Action::Discrete(a) => probe.action_space().velocity(a).unwrap(),
        Action::Velocity(v) => v,
    };
    assert_eq!(got, want);
}
