//! Integration tests of `ppo`: the shipped configs, bad configs, a short training run,
//! bit-identical resume, bad checkpoints.

use groupnav_files::TomlConfig as _;
use std::path::Path;
use trainer::{Resumes as _, Saves as _};

use crowdnav::EnvConfig;
use ppo::{TrainConfig, Trainer};

fn root() -> &'static Path {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../.."))
}

/// A small run: 4 environments (one per setting), windows of 8, minibatches of 16.
fn small(iterations: u64) -> TrainConfig {
    let mut cfg = TrainConfig {
        iterations,
        ..TrainConfig::default()
    };
    cfg.ppo.n_envs = 4;
    cfg.ppo.n_steps = 8;
    cfg.ppo.minibatch_size = 16;
    cfg.ppo.epochs = 2;
    cfg.log.eval_trials = 2;
    cfg
}

#[test]
fn shipped_configs_parse_and_the_default_is_group_aware() {
    let aware =
        TrainConfig::from_toml_file(&root().join("configs/train/group_aware.toml")).unwrap();
    assert_eq!(aware, TrainConfig::default());
    let unaware =
        TrainConfig::from_toml_file(&root().join("configs/train/group_unaware.toml")).unwrap();
    assert_eq!(unaware.world.group_reward, 0.0);
    assert_eq!(unaware.name, "group-unaware");
    let mut same = unaware.clone();
    same.world.group_reward = 0.25;
    same.name = "group-aware".into();
    assert_eq!(
        same, aware,
        "the control differs only in C_group and its name"
    );
}

#[test]
fn the_groupnav_recipe_departs_from_the_paper_in_its_two_ablation_rows_only() {
    // docs/results.md's ablation table has one row per departure: value clipping and 3x
    // the iterations. The paper's configs keep the paper's PPO (no value clipping).
    let recipe = TrainConfig::from_toml_file(&root().join("configs/train/groupnav.toml")).unwrap();
    assert_eq!(recipe.name, "groupnav");
    assert!(recipe.ppo.clip_value_loss);
    assert_eq!(recipe.iterations, 3 * TrainConfig::default().iterations);
    assert!(!TrainConfig::default().ppo.clip_value_loss);
    let mut paper = recipe.clone();
    paper.name = "group-aware".into();
    paper.iterations = 7000;
    paper.ppo.clip_value_loss = false;
    assert_eq!(paper, TrainConfig::default());
}

#[test]
fn every_shipped_training_config_parses() {
    let mut n = 0;
    for entry in std::fs::read_dir(root().join("configs/train")).unwrap() {
        let path = entry.unwrap().path();
        if path.extension().is_some_and(|e| e == "toml") {
            // The baselines' configs name their algorithm; PPO's do not.
            let text = std::fs::read_to_string(&path).unwrap();
            let table: toml::Table = toml::from_str(&text).unwrap();
            if table
                .get("algorithm")
                .is_some_and(|a| a.as_str() != Some("ppo"))
            {
                continue;
            }
            let mut cfg = TrainConfig::from_toml_file(&path).unwrap();
            cfg.read_scenarios(&root().join("configs"), &path).unwrap();
            ppo::setting_configs(&cfg, &EnvConfig::paper()).unwrap();
            n += 1;
        }
    }
    assert!(n >= 4, "{n}");
}

#[test]
fn bad_configs_name_the_file_and_field() {
    let check = |text: &str, want: &str| {
        let err = TrainConfig::from_toml_str(text, Path::new("configs/train/x.toml"))
            .unwrap_err()
            .to_string();
        assert!(
            err.contains("configs/train/x.toml") && err.contains(want),
            "{err}"
        );
    };
    check("[ppo]\nminibatch_size = 2048\n", "ppo.minibatch_size");
    check("[ppo]\nlearning_rate = -1e-4\n", "ppo.learning_rate");
    check("[ppo]\nlerning_rate = 1e-4\n", "lerning_rate");
    check("[world]\nsettings = [\"crowded/5\"]\n", "world.settings");
    check("[world]\ngroup_distance = -0.3\n", "world.group_distance");
    check(
        "[world]\ncollision_reward = nan\n",
        "world.collision_reward",
    );
    check("iterations = 0\n", "iterations");
    check("[net]\nmlp1 = []\n", "mlp1");
}

#[test]
fn two_iterations_train_and_evaluate() {
    let base = EnvConfig::paper();
    let mut t = Trainer::new(small(2), &base).unwrap();
    let before = t.flat().to_vec();
    let a = t.iterate().unwrap();
    let b = t.iterate().unwrap();
    assert!(t.finished());
    assert_eq!((a.iteration, b.iteration, b.env_steps), (1, 2, 64));
    assert_ne!(t.flat(), &before[..], "the update changed the weights");
    for log in [&a, &b] {
        assert!(
            log.update.policy_loss.is_finite()
                && log.update.value_loss.is_finite()
                && log.update.grad_norm > 0.0
        );
        // 81 actions, nearly uniform at the start: entropy close to ln 81.
        assert!(
            log.update.entropy > 4.0 && log.update.entropy <= 81f64.ln() + 1e-4,
            "{}",
            log.update.entropy
        );
    }
    assert!(b.learning_rate < a.learning_rate, "annealed");
    let rows = t.evaluate().unwrap();
    assert_eq!(rows.len(), 4);
    for (_, success, collision, _) in &rows {
        assert!(success + collision <= 2.0);
    }
}

#[test]
fn resume_continues_bit_identically() {
    let base = EnvConfig::paper();
    let cfg = small(4);
    let mut straight = Trainer::new(cfg.clone(), &base).unwrap();
    for _ in 0..4 {
        straight.iterate().unwrap();
    }
    let mut first = Trainer::new(cfg.clone(), &base).unwrap();
    first.iterate().unwrap();
    first.iterate().unwrap();
    let bytes = first.checkpoint_bytes().unwrap();
    drop(first);
    let mut resumed =
        Trainer::resume_from_bytes(cfg.clone(), &base, &bytes, Path::new("ckpt")).unwrap();
    assert_eq!(resumed.iteration(), 2);
    let mut logs = Vec::new();
    for _ in 0..2 {
        logs.push(resumed.iterate().unwrap());
    }
    assert!(
        resumed.flat() == straight.flat(),
        "resumed weights differ from an uninterrupted run"
    );
    assert_eq!(
        resumed.checkpoint_bytes().unwrap(),
        straight.checkpoint_bytes().unwrap()
    );
    // A different config is refused, naming the field.
    let mut other = cfg.clone();
    other.ppo.ent_coef = 0.02;
    let err = Trainer::resume_from_bytes(
        other,
        &base,
        &bytes,
        Path::new("runs/x/checkpoint.safetensors"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("runs/x/checkpoint.safetensors") && err.contains("ppo.ent_coef"),
        "{err}"
    );
}

#[test]
fn corrupt_checkpoints_are_clear_errors() {
    let base = EnvConfig::paper();
    let cfg = small(1);
    let t = Trainer::new(cfg.clone(), &base).unwrap();
    let bytes = t.checkpoint_bytes().unwrap();
    for (cut, what) in [(bytes.len() / 2, "truncated"), (3, "tiny")] {
        let err = Trainer::resume_from_bytes(
            cfg.clone(),
            &base,
            &bytes[..cut],
            Path::new("ck.safetensors"),
        )
        .unwrap_err()
        .to_string();
        assert!(err.contains("ck.safetensors"), "{what}: {err}");
    }
}

#[test]
fn a_diverging_run_stops_with_a_clear_error() {
    // An absurd learning rate blows the weights up; the trainer must stop, not go on with NaN.
    let base = EnvConfig::paper();
    let mut cfg = small(5);
    cfg.ppo.learning_rate = 1e30;
    cfg.ppo.anneal_lr = false;
    let mut t = Trainer::new(cfg, &base).unwrap();
    let err = (0..5)
        .find_map(|_| t.iterate().err())
        .expect("the run diverges within 5 iterations")
        .to_string();
    assert!(
        err.contains("not finite") && err.contains("iteration"),
        "{err}"
    );
}

#[test]
fn shipped_models_are_what_their_configs_train() {
    // Each file in models/ names its model, fits the paper's world, and records the very
    // training config that `cargo xtask train --config ...` runs (so it can be retrained).
    let cases = [
        ("group_aware", "group_aware", 1, "group-aware", 7000),
        ("group_unaware", "group_unaware", 1, "group-unaware", 7000),
        ("group_aware_seed2", "group_aware", 2, "group-aware", 7000),
        ("group_aware_seed3", "group_aware", 3, "group-aware", 7000),
        ("group_aware_10", "group_aware_10", 1, "group-aware", 7000),
        (
            "group_aware_10_disc",
            "group_aware_10_disc",
            1,
            "group-aware",
            7000,
        ),
        (
            "group_aware_single10",
            "group_aware_single10",
            1,
            "group-aware",
            7000,
        ),
        ("groupnav", "groupnav", 1, "groupnav", 21000),
        ("groupnav_seed2", "groupnav", 2, "groupnav", 21000),
        ("groupnav_seed3", "groupnav", 3, "groupnav", 21000),
        (
            "groupnav_walls",
            "groupnav_walls",
            1,
            "groupnav-walls",
            21000,
        ),
        (
            "groupnav_walls_seed2",
            "groupnav_walls",
            2,
            "groupnav-walls",
            21000,
        ),
        (
            "groupnav_walls_seed3",
            "groupnav_walls",
            3,
            "groupnav-walls",
            21000,
        ),
        (
            "groupnav_walls_unaware",
            "groupnav_walls_unaware",
            1,
            "groupnav-walls-unaware",
            21000,
        ),
    ];
    for (file, config, seed, name, iterations) in cases {
        let path = root().join(format!("models/{file}.safetensors"));
        let (net, info) = policy::file::load(&path).unwrap();
        assert_eq!(info.name, name, "{file}");
        let mut want =
            TrainConfig::from_toml_file(&root().join(format!("configs/train/{config}.toml")))
                .unwrap();
        want.seed = seed;
        let mut got: TrainConfig =
            serde_json::from_value(info.extra["train_config"].clone()).unwrap();
        assert_eq!(got, want, "{file}");
        // A run over the suite reads its scenarios from the checkout, as `train` does.
        got.read_scenarios(&root().join("configs"), &path).unwrap();
        assert_eq!(info.extra["iteration"], iterations, "{file}");
        assert!(ppo::setting_configs(&got, &EnvConfig::paper()).is_ok());
        assert_eq!(net.config(), &want.net);
    }
}

#[test]
fn the_run_sets_c_group_and_d_group_in_every_setting() {
    let cfg = TrainConfig::from_toml_file(&root().join("configs/train/group_aware_10_disc.toml"))
        .unwrap();
    let base = EnvConfig::paper();
    assert_eq!(base.reward.d_group, 0.6, "Eq. (1)'s group space");
    let settings = ppo::setting_configs(&cfg, &base).unwrap();
    assert_eq!(settings.len(), 2);
    for s in &settings {
        assert_eq!((s.reward.group, s.reward.d_group), (0.25, 0.3));
    }
    let shipped = ppo::setting_configs(&TrainConfig::default(), &base).unwrap();
    assert!(shipped.iter().all(|s| s.reward.d_group == 0.6));
}

#[test]
fn the_run_sets_the_collision_penalty_in_every_setting() {
    let base = EnvConfig::paper();
    assert_eq!(base.reward.collision, 0.25, "Eq. (1)'s collision penalty");
    let cfg = TrainConfig::from_toml_str(
        "[world]\ncollision_reward = 1.0\n",
        Path::new("configs/train/x.toml"),
    )
    .unwrap();
    let settings = ppo::setting_configs(&cfg, &base).unwrap();
    assert_eq!(settings.len(), 4);
    for s in &settings {
        assert_eq!((s.reward.collision, s.reward.group), (1.0, 0.25));
    }
    let shipped = ppo::setting_configs(&TrainConfig::default(), &base).unwrap();
    assert!(shipped.iter().all(|s| s.reward.collision == 0.25));
}

#[test]
fn scenarios_train_only_a_wall_aware_network_and_must_be_in_the_suite() {
    let configs = root().join("configs");
    let origin = Path::new("configs/train/x.toml");
    let mut cfg =
        TrainConfig::from_toml_str("[world]\nscenarios = [\"narrow_doorway\"]\n", origin).unwrap();
    // Named but not read: the caller must read them.
    let err = ppo::setting_configs(&cfg, &EnvConfig::paper()).unwrap_err();
    assert!(err.to_string().contains("world.scenarios"), "{err}");
    cfg.read_scenarios(&configs, origin).unwrap();
    let err = ppo::setting_configs(&cfg, &EnvConfig::paper())
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("world.scenarios")
            && err.contains("narrow_doorway")
            && err.contains("max_walls"),
        "{err}"
    );
    cfg.net.max_walls = 12;
    cfg.net.mlp_walls = vec![150, 100];
    let settings = ppo::setting_configs(&cfg, &EnvConfig::paper()).unwrap();
    assert_eq!(settings.len(), 5);
    assert!(settings[4].has_walls());
    assert_eq!(settings[4].reward.group, cfg.world.group_reward);
    cfg.world.scenarios = vec!["narrow_door".into()];
    let err = cfg
        .read_scenarios(&configs, origin)
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("narrow_door") && err.contains("not in the suite"),
        "{err}"
    );
}

#[test]
fn settings_envs_fixes_the_share_of_the_settings() {
    let origin = Path::new("configs/train/x.toml");
    let text = "[world]\nsettings = [\"single/5\", \"stochastic/10\"]\nscenarios = [\"narrow_doorway\", \"down_path\", \"intersection\"]\n";
    let mut cfg = TrainConfig::from_toml_str(text, origin).unwrap();
    cfg.ppo.n_envs = 9;
    cfg.ppo.minibatch_size = 16;
    // Without it: the five entries in turn.
    let cycle: Vec<usize> = (0..9).map(|k| cfg.world.entry_of_env(k)).collect();
    assert_eq!(cycle, [0, 1, 2, 3, 4, 0, 1, 2, 3]);
    // Four environments on the two settings, five on the three scenarios.
    cfg.world.settings_envs = Some(4);
    let mix: Vec<usize> = (0..9).map(|k| cfg.world.entry_of_env(k)).collect();
    assert_eq!(mix, [0, 1, 0, 1, 2, 3, 4, 2, 3]);
    cfg.validate(origin).unwrap();
    for bad in [0, 9, 12] {
        cfg.world.settings_envs = Some(bad);
        let err = cfg.validate(origin).unwrap_err().to_string();
        assert!(
            err.contains("world.settings_envs") && err.contains(&bad.to_string()),
            "{err}"
        );
    }
    cfg.world.settings_envs = Some(4);
    cfg.world.scenarios.clear();
    let err = cfg.validate(origin).unwrap_err().to_string();
    assert!(err.contains("needs world.scenarios"), "{err}");
}

#[test]
fn without_the_suite_a_wall_aware_run_is_the_paper_networks_run() {
    // The ablation "the suite out of the mix" of issue #32 needs no run of its own: in the
    // paper's settings every wall row is masked, so the wall layers get no gradient and stay
    // as drawn, and every shared layer follows the paper network's run bit for bit.
    let base = EnvConfig::paper();
    let paper = small(3);
    let mut walls = paper.clone();
    walls.net.max_walls = 12;
    walls.net.mlp_walls = vec![150, 100];
    // Each layer's values after the run, and the wall layers' as the trainer drew them.
    let run = |cfg: TrainConfig| {
        let mut t = Trainer::new(cfg, &base).unwrap();
        let drawn = t.flat();
        while !t.finished() {
            t.iterate().unwrap();
        }
        let flat = t.flat();
        let layer = |flat: &[f32]| {
            t.network()
                .layout()
                .params
                .iter()
                .map(|p| (p.name.clone(), flat[p.offset..p.offset + p.len()].to_vec()))
                .collect::<Vec<_>>()
        };
        (layer(&drawn), layer(&flat))
    };
    let ((_, p), (drawn, w)) = (run(paper), run(walls));
    let mut shared = 0;
    for ((name, values), (_, first)) in w.iter().zip(&drawn) {
        match p.iter().find(|(n, _)| n == name) {
            Some((_, want)) => {
                assert_eq!(values, want, "{name}");
                shared += 1;
            }
            None => {
                assert!(name.starts_with("walls."), "{name}");
                assert_eq!(values, first, "{name} moved");
            }
        }
    }
    assert_eq!(
        shared,
        p.len(),
        "every layer of the paper network is shared"
    );
}
