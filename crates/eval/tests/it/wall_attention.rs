//! A wall-aware network's attention comes back to whom its rows held: pedestrian weights
//! in their slots, wall rows as the pieces the robot sensed (within range of where it was
//! when it acted), the two together one softmax.

use std::path::Path;

use crowdnav::EnvConfig;
use policy::{AttentionNet, NetConfig};

fn wall_model(dir: &Path) -> String {
    let net = AttentionNet::new(
        NetConfig {
            max_walls: 12,
            mlp_walls: vec![150, 100],
            ..NetConfig::default()
        },
        11,
    )
    .unwrap();
    let path = dir.join("walls.safetensors");
    policy::file::save_reading(&net, "walls", "wall-rows/1", serde_json::Value::Null, &path)
        .unwrap();
    format!("learned={}", path.display())
}

#[test]
fn wall_rows_come_back_as_the_pieces_sensed_and_people_in_their_slots() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let dir = std::env::temp_dir().join(format!("groupnav-eval-walls-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    for name in ["narrow_doorway", "group_in_corridor"] {
        let cfg = EnvConfig::from_toml_file(&crowdnav::suite::path(&root, name)).unwrap();
        let choice = eval::Choice::parse(&wall_model(&dir), &cfg).unwrap();
        let trial = eval::run_trial(&cfg, name, 3, 0, "walls", &mut choice.make()).unwrap();
        assert_eq!(trial.attention.len(), trial.steps.len());
        assert_eq!(trial.wall_attention.len(), trial.steps.len());
        let mut blind = 0;
        for (k, (people, walls)) in trial
            .attention
            .iter()
            .zip(&trial.wall_attention)
            .enumerate()
        {
            assert_eq!(people.len(), cfg.humans.n_humans);
            assert!(walls.len() <= 12);
            blind += usize::from(walls.is_empty());
            let at = match k {
                0 => trial.robot_start,
                _ => trial.steps[k - 1].robot_position,
            };
            for w in walls {
                let d = crowd_geom::distance_point_segment(at, w.a, w.b);
                assert!(
                    d <= crowdnav::WALL_RANGE + 1e-9,
                    "{name} step {k}: piece at {d} m"
                );
                assert!((w.a - w.b).length() <= crowdnav::WALL_PIECE + 1e-9);
            }
            let total: f32 =
                people.iter().sum::<f32>() + walls.iter().map(|w| w.weight).sum::<f32>();
            assert!(
                (total - 1.0).abs() < 1e-4,
                "{name} step {k}: weights sum to {total}"
            );
        }
        if name == "group_in_corridor" {
            // A 2.5 m corridor: its walls are within 4 m at every step.
            assert_eq!(
                blind,
                0,
                "{name}: {blind} of {} steps sensed no wall",
                trial.steps.len()
            );
        }
    }
}

#[test]
fn a_goal_frame_model_acts_in_its_own_frame_and_is_refused_under_another_name() {
    // The guided frame's ablation (`wall_frame = "goal"`, input `wall-rows-goal/1`): the
    // same weights act otherwise round a corner, and a file naming the other input is refused.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs");
    let dir = std::env::temp_dir().join(format!("groupnav-eval-goal-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let cfg = EnvConfig::from_toml_file(&crowdnav::suite::path(&root, "blind_corner")).unwrap();
    let mut net_cfg = NetConfig {
        max_walls: 12,
        mlp_walls: vec![150, 100],
        ..NetConfig::default()
    };
    let guided = AttentionNet::new(net_cfg.clone(), 11).unwrap();
    net_cfg.wall_frame = policy::WallFrame::Goal;
    let goal = AttentionNet::new(net_cfg, 11).unwrap();
    assert_eq!(
        goal.flat().unwrap(),
        guided.flat().unwrap(),
        "the same weights"
    );
    let save = |net: &AttentionNet, input: &str, file: &str| {
        let path = dir.join(file);
        policy::file::save_reading(net, "m", input, serde_json::Value::Null, &path).unwrap();
        format!("learned={}", path.display())
    };
    let run = |spec: &str| {
        let choice = eval::Choice::parse(spec, &cfg).unwrap();
        eval::run_trial(&cfg, "blind_corner", 3, 0, "m", &mut choice.make()).unwrap()
    };
    let a = run(&save(&guided, "wall-rows/1", "guided.safetensors"));
    let b = run(&save(&goal, "wall-rows-goal/1", "goal.safetensors"));
    // Actions are world-frame headings in both; what differs is what the network reads, so
    // its attention on the same pieces.
    let weights =
        |t: &eval::Trial| -> Vec<f32> { t.wall_attention[0].iter().map(|w| w.weight).collect() };
    assert!(!weights(&a).is_empty());
    assert_ne!(
        weights(&a),
        weights(&b),
        "round the corner the frames differ"
    );
    let err = eval::Choice::parse(&save(&goal, "wall-rows/1", "wrong.safetensors"), &cfg)
        .err()
        .expect("refused")
        .to_string();
    assert!(
        err.contains("wall-rows/1") && err.contains("wall-rows-goal/1"),
        "{err}"
    );
}
