//! Model files: round trip, metadata, and clear errors for files that do not fit.

use std::path::Path;

use policy::{AttentionNet, NetConfig, file};

fn tmp(name: &str) -> std::path::PathBuf {
    let dir = std::env::temp_dir().join(format!("groupnav-policy-test-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    dir.join(name)
}

#[test]
fn round_trip_keeps_weights_name_and_config() {
    let net = AttentionNet::new(NetConfig::default(), 4).unwrap();
    let path = tmp("a.safetensors");
    file::save(&net, "group-aware", serde_json::json!({"seed": 4}), &path).unwrap();
    let (back, info) = file::load(&path).unwrap();
    assert_eq!(info.name, "group-aware");
    assert_eq!(info.extra["seed"], 4);
    assert_eq!(&info.net, net.config());
    assert_eq!(back.flat().unwrap(), net.flat().unwrap());
    // The same model writes the same bytes.
    let a = file::to_bytes(&net, "x", serde_json::Value::Null).unwrap();
    let b = file::to_bytes(&back, "x", serde_json::Value::Null).unwrap();
    assert_eq!(a, b);
}

#[test]
fn bad_files_are_errors_that_name_the_file() {
    let net = AttentionNet::new(NetConfig::default(), 4).unwrap();
    let bytes = file::to_bytes(&net, "m", serde_json::Value::Null).unwrap();
    let path = Path::new("models/broken.safetensors");
    // Truncated.
    let err = file::from_bytes(&bytes[..bytes.len() / 2], path)
        .unwrap_err()
        .to_string();
    assert!(err.contains("models/broken.safetensors"), "{err}");
    // Not a model at all.
    let err = file::from_bytes(b"hello", path).unwrap_err().to_string();
    assert!(
        err.contains("broken.safetensors") && err.contains("safetensors"),
        "{err}"
    );
    // A model of another observation size.
    let other = NetConfig {
        max_humans: 5,
        ..NetConfig::default()
    };
    let p = tmp("b.safetensors");
    file::save(&net, "m", serde_json::Value::Null, &p).unwrap();
    let err = file::load_expecting(&p, &other).unwrap_err().to_string();
    assert!(
        err.contains("b.safetensors") && err.contains("10 rows") && err.contains("expected 5 rows"),
        "{err}"
    );
    // Missing file.
    let err = file::load(Path::new("nope/none.safetensors"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("nope/none.safetensors"), "{err}");
}

#[test]
fn a_wall_aware_model_round_trips_with_its_input_and_paper_files_say_nothing_of_walls() {
    let cfg = NetConfig {
        max_walls: 12,
        mlp_walls: vec![150, 100],
        ..NetConfig::default()
    };
    let net = AttentionNet::new(cfg.clone(), 4).unwrap();
    let path = tmp("walls.safetensors");
    file::save_reading(
        &net,
        "groupnav-walls",
        "wall-rows/1",
        serde_json::Value::Null,
        &path,
    )
    .unwrap();
    let (back, info) = file::load(&path).unwrap();
    assert_eq!(info.net, cfg);
    assert_eq!(info.observation, "wall-rows/1");
    assert_eq!(back.flat().unwrap(), net.flat().unwrap());
    assert!(
        back.layout()
            .params
            .iter()
            .any(|p| p.name == "walls.1.weight")
    );
    // The paper's network writes neither wall field (its files keep their bytes).
    let paper = AttentionNet::new(NetConfig::default(), 4).unwrap();
    let bytes = file::to_bytes(&paper, "m", serde_json::Value::Null).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    assert!(!text.contains("max_walls") && !text.contains("mlp_walls"));
    // Nor does the guided frame, the wall-aware default (the shipped files keep theirs); the
    // goal frame is written and read back.
    let bytes = file::to_bytes(&net, "m", serde_json::Value::Null).unwrap();
    assert!(!String::from_utf8_lossy(&bytes).contains("wall_frame"));
    let goal = NetConfig {
        wall_frame: policy::WallFrame::Goal,
        ..cfg.clone()
    };
    let net_goal = AttentionNet::new(goal.clone(), 4).unwrap();
    let bytes = file::to_bytes(&net_goal, "m", serde_json::Value::Null).unwrap();
    let text = String::from_utf8_lossy(&bytes);
    assert!(text.contains("wall_frame") && text.contains("goal"));
    file::save_reading(
        &net_goal,
        "g",
        "wall-rows-goal/1",
        serde_json::Value::Null,
        &path,
    )
    .unwrap();
    assert_eq!(file::load(&path).unwrap().1.net, goal);
    let err = AttentionNet::new(
        NetConfig {
            wall_frame: policy::WallFrame::Goal,
            ..NetConfig::default()
        },
        1,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("wall_frame") && err.contains("max_walls = 0"),
        "{err}"
    );
    // A wall MLP that does not end at MLP1's width is refused by name.
    let bad = NetConfig {
        mlp_walls: vec![150, 90],
        ..cfg
    };
    let err = AttentionNet::new(bad, 1).unwrap_err().to_string();
    assert!(err.contains("mlp_walls") && err.contains("100"), "{err}");
}
