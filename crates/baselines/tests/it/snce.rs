//! SocialNCE's trainer on a tiny budget (a BC smoke test): demonstrations from a SARL-style
//! expert, epochs with and without the contrastive loss, exact resume, the shipped configs.

use groupnav_files::TomlConfig as _;
use std::path::Path;
use trainer::Saves as _;

use baselines::{SnceConfig, SnceProgress, SnceTrainer};
use crowdnav::EnvConfig;

fn tiny(weight: f64) -> SnceConfig {
    let mut cfg = SnceConfig::default();
    cfg.data.episodes = 8;
    // Short episodes rarely reach the goal: a progress term gives their frames positive values.
    cfg.world.reward.progress = 0.1;
    cfg.bc.epochs = 3;
    cfg.bc.batch_size = 32;
    cfg.contrast.weight = weight;
    cfg.log.eval_trials = 1;
    cfg
}

/// The paper's world with short episodes (6 s), so that debug builds test quickly.
fn short_world() -> EnvConfig {
    let mut base = EnvConfig::paper();
    base.scene.time_limit = 6.0;
    base
}

fn expert() -> Option<(policy::AttentionNet, eval::LookaheadRule)> {
    Some((
        policy::AttentionNet::new(policy::NetConfig::default(), 5).unwrap(),
        baselines::SarlConfig::default().lookahead_rule(),
    ))
}

#[test]
fn behaviour_cloning_runs_with_and_without_the_contrastive_loss_and_resumes_exactly() {
    let base = short_world();
    for weight in [2.0, 0.0] {
        let mut a = SnceTrainer::new(tiny(weight), &base, expert()).unwrap();
        let SnceProgress::Demonstrations {
            frames,
            train,
            validation,
            contrastive,
        } = a.advance().unwrap()
        else {
            panic!("demonstrations first")
        };
        assert!(
            frames > 0 && train > 0 && validation > 0,
            "{frames} {train} {validation}"
        );
        assert!(contrastive <= train);
        // A checkpoint right after the demonstrations (no epoch yet) resumes too.
        let early = a.checkpoint_bytes().unwrap();
        assert!(
            SnceTrainer::resume_from_bytes(tiny(weight), &base, None, &early, Path::new("mem"))
                .is_ok()
        );
        let SnceProgress::Epoch(first) = a.advance().unwrap() else {
            panic!()
        };
        assert!(first.bc_loss.is_finite() && first.bc_loss > 0.0);
        if weight > 0.0 {
            assert!(
                first.nce_loss.is_finite() && first.nce_loss > 0.0,
                "{first:?}"
            );
            assert!(
                (first.loss - (first.bc_loss + weight * first.nce_loss)).abs()
                    < 1e-4 * first.loss.max(1.0)
            );
        } else {
            assert!(first.nce_loss.is_nan());
        }
        let bytes = a.checkpoint_bytes().unwrap();
        // The expert is not needed once the demonstrations are in the checkpoint.
        let mut b =
            SnceTrainer::resume_from_bytes(tiny(weight), &base, None, &bytes, Path::new("mem"))
                .unwrap();
        while !a.finished() {
            // Debug text: NaN fields (no validation this epoch) compare equal.
            assert_eq!(
                format!("{:?}", a.advance().unwrap()),
                format!("{:?}", b.advance().unwrap())
            );
        }
        assert!(b.finished());
        assert_eq!(a.network().flat().unwrap(), b.network().flat().unwrap());
        assert_eq!(a.checkpoint_bytes().unwrap(), b.checkpoint_bytes().unwrap());
        assert_eq!(a.evaluate().unwrap().len(), 4);
    }
}

#[test]
fn the_shipped_configs_are_the_default_and_its_control() {
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    let snce = SnceConfig::from_toml_file(&root.join("configs/train/socialnce.toml")).unwrap();
    assert_eq!(snce, SnceConfig::default());
    let mut nocl =
        SnceConfig::from_toml_file(&root.join("configs/train/socialnce_nocl.toml")).unwrap();
    assert_eq!(
        (nocl.name.as_str(), nocl.contrast.weight),
        ("socialnce-nocl", 0.0)
    );
    nocl.name = snce.name.clone();
    nocl.contrast.weight = snce.contrast.weight;
    assert_eq!(nocl, snce, "the control differs only in name and weight");
}

#[test]
fn bad_configs_name_the_field_and_demonstrations_need_an_expert() {
    let err = SnceConfig::from_toml_str(
        "algorithm = \"socialnce\"\n[contrast]\ntemperature = 0.0\n",
        Path::new("s.toml"),
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("s.toml") && err.contains("contrast.temperature"),
        "{err}"
    );
    let err = SnceConfig::from_toml_str("algorithm = \"sarl\"\n", Path::new("s.toml"))
        .unwrap_err()
        .to_string();
    assert!(err.contains("algorithm"), "{err}");
    let mut t = SnceTrainer::new(tiny(2.0), &short_world(), None).unwrap();
    let err = t.advance().err().unwrap().to_string();
    assert!(err.contains("expert"), "{err}");
}

#[test]
fn the_shipped_socialnce_models_are_what_their_configs_train() {
    // models/socialnce.safetensors and models/socialnce_nocl.safetensors: SAIL students
    // named as the issue asks, recording the very configs `cargo xtask train` runs, fully
    // trained, with pedestrian rows for the paper's world.
    let root = Path::new(env!("CARGO_MANIFEST_DIR")).join("../..");
    for (file, config, name) in [
        ("socialnce", "socialnce", "socialnce"),
        ("socialnce_nocl", "socialnce_nocl", "socialnce-nocl"),
    ] {
        let (net, info) =
            policy::sail::file::load(&root.join(format!("models/{file}.safetensors"))).unwrap();
        assert_eq!(info.name, name);
        let want =
            SnceConfig::from_toml_file(&root.join(format!("configs/train/{config}.toml"))).unwrap();
        let got: SnceConfig = serde_json::from_value(info.extra["train_config"].clone()).unwrap();
        assert_eq!(got, want, "{file}");
        assert_eq!(info.extra["epoch"], want.bc.epochs, "{file}");
        assert_eq!(net.config(), &want.net);
        for s in &want.world.settings {
            assert!(eval::Setting::parse(s).unwrap().n_humans <= want.net.max_humans);
        }
    }
}
