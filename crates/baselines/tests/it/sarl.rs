//! SARL's trainer on a tiny budget: every phase runs, resuming is exact, bad configs and
//! checkpoints are refused with the field or file named.

use groupnav_files::TomlConfig as _;
use std::path::Path;
use trainer::{Resumes as _, Saves as _};

use baselines::{Progress, SarlConfig, SarlTrainer};
use crowdnav::EnvConfig;

fn tiny() -> SarlConfig {
    let mut cfg = SarlConfig::default();
    cfg.il.episodes = 8;
    cfg.il.epochs = 2;
    cfg.rl.episodes = 4;
    cfg.rl.train_batches = 3;
    cfg.rl.batch_size = 16;
    cfg.rl.target_update = 2;
    cfg.log.eval_trials = 1;
    // All four settings, so that every kind of scene is exercised.
    cfg.world.settings = ["single/5", "single/10", "stochastic/5", "stochastic/10"]
        .map(String::from)
        .to_vec();
    cfg
}

/// The paper's world with short episodes (6 s), so that debug builds test quickly.
fn short_world() -> EnvConfig {
    let mut base = EnvConfig::paper();
    base.scene.time_limit = 6.0;
    base
}

#[test]
fn every_phase_runs_and_resume_is_exact() {
    let base = short_world();
    let mut a = SarlTrainer::new(tiny(), &base).unwrap();
    let first = a.advance().unwrap();
    let Progress::Demonstrations {
        episodes,
        successes,
        collisions,
        timeouts,
        samples,
    } = first
    else {
        panic!("{first:?}")
    };
    assert_eq!(episodes, 8);
    assert_eq!(successes + collisions + timeouts, 8);
    assert!(samples > 0);
    assert!(matches!(
        a.advance().unwrap(),
        Progress::Epoch { epoch: 1, .. }
    ));
    let ckpt = a.checkpoint_bytes().unwrap();
    let mut b = SarlTrainer::resume_from_bytes(tiny(), &base, &ckpt, Path::new("mem")).unwrap();
    while !a.finished() {
        let (pa, pb) = (a.advance().unwrap(), b.advance().unwrap());
        // Same episode outcomes and losses (timings aside).
        match (pa, pb) {
            (Progress::Episode(x), Progress::Episode(y)) => {
                assert_eq!(
                    (x.episode, x.outcome, x.steps, x.loss),
                    (y.episode, y.outcome, y.steps, y.loss)
                );
            }
            (x, y) => assert_eq!(x, y),
        }
    }
    assert!(b.finished());
    assert_eq!(a.checkpoint_bytes().unwrap(), b.checkpoint_bytes().unwrap());
    assert_eq!(a.episodes(), 4);
    let rows = a.evaluate().unwrap();
    assert_eq!(rows.len(), 4);
}

#[test]
fn bad_configs_name_the_field() {
    let text = "algorithm = \"sarl\"\n[rl]\nbatch_size = 200000\n";
    let err = SarlConfig::from_toml_str(text, Path::new("x.toml"))
        .unwrap_err()
        .to_string();
    assert!(
        err.contains("x.toml") && err.contains("rl.batch_size"),
        "{err}"
    );
    let err = SarlConfig::from_toml_str("[il]\nlearning_rate = -1.0\n", Path::new("y.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("il.learning_rate"), "{err}");
    let err = SarlConfig::from_toml_str("[rl]\nepsilon = 0.3\n", Path::new("z.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("z.toml") && err.contains("epsilon"), "{err}");
}

#[test]
fn the_shipped_config_is_the_default() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let cfg = SarlConfig::from_toml_file(&root.join("configs/train/sarl.toml")).unwrap();
    assert_eq!(cfg, SarlConfig::default());
}

#[test]
fn bad_checkpoints_are_refused() {
    let base = short_world();
    let a = SarlTrainer::new(tiny(), &base).unwrap();
    let bytes = a.checkpoint_bytes().unwrap();
    let err =
        SarlTrainer::resume_from_bytes(tiny(), &base, &bytes[..bytes.len() / 2], Path::new("c.st"))
            .err()
            .unwrap()
            .to_string();
    assert!(err.contains("c.st"), "{err}");
    let mut other = tiny();
    other.rl.gamma = 0.8;
    let err = SarlTrainer::resume_from_bytes(other, &base, &bytes, Path::new("c.st"))
        .err()
        .unwrap()
        .to_string();
    assert!(err.contains("another config"), "{err}");
}

#[test]
fn the_shipped_sarl_model_is_what_its_config_trains() {
    // models/sarl.safetensors acts by lookahead, fits the paper's world, and records the
    // very config `cargo xtask train --config configs/train/sarl.toml` runs, fully trained.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let (net, info) = policy::file::load(&root.join("models/sarl.safetensors")).unwrap();
    assert_eq!(info.name, "sarl");
    assert_eq!(info.extra["acting"]["kind"], "value-lookahead");
    assert_eq!(info.extra["acting"]["gamma"], 0.9);
    let want = SarlConfig::from_toml_file(&root.join("configs/train/sarl.toml")).unwrap();
    // It acts by the rule its config trains with: the fork's propagation and action space,
    // CrowdNav's bootstrapping, its own training reward.
    assert_eq!(
        eval::LookaheadRule::from_metadata(&info.extra).unwrap(),
        want.lookahead_rule()
    );
    let got: SarlConfig = serde_json::from_value(info.extra["train_config"].clone()).unwrap();
    assert_eq!(got, want);
    assert_eq!(info.extra["episode"], 10000);
    assert_eq!(info.extra["imitation_epochs"], 50);
    assert_eq!(net.config(), &want.net);
    assert!(want.setting_configs(&EnvConfig::paper()).is_ok());
}

#[test]
fn sarl_trains_and_acts_over_its_own_action_space() {
    // `[world.actions]` replaces the world's action space in training, and the model file
    // records it (unset, the training world's is recorded), so the model acts over the
    // candidates it learned over wherever it is evaluated.
    let base = short_world();
    let mut unset = tiny();
    unset.world.actions = None;
    let trainer = SarlTrainer::new(unset, &base).unwrap();
    assert_eq!(trainer.rule().actions, Some(base.actions.clone()));
    let cfg = tiny();
    let exponential = baselines::crowdnav_actions();
    assert_eq!(exponential.spacing, crowdnav::SpeedSpacing::Exponential);
    assert_ne!(exponential, base.actions);
    assert_eq!(cfg.world.actions, Some(exponential.clone()));
    let text = toml::to_string(&cfg).unwrap();
    assert_eq!(
        SarlConfig::from_toml_str(&text, Path::new("x.toml")).unwrap(),
        cfg
    );
    let mut trainer = SarlTrainer::new(cfg.clone(), &base).unwrap();
    for s in cfg.setting_configs(&base).unwrap() {
        assert_eq!(s.actions, exponential);
    }
    let rule = trainer.rule();
    assert_eq!(rule.actions, Some(exponential));
    let meta = trainer.model_extra();
    assert_eq!(eval::LookaheadRule::from_metadata(&meta).unwrap(), rule);
    while !trainer.imitation_done() {
        trainer.advance().unwrap();
    }
    assert!(matches!(trainer.advance().unwrap(), Progress::Episode(_)));
    let bad = "[world.actions]\nspacing = \"cubic\"\n";
    let err = SarlConfig::from_toml_str(bad, Path::new("w.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("w.toml") && err.contains("spacing"), "{err}");
}
