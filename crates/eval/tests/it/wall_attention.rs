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
