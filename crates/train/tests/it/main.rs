//! Integration tests of `groupnav-train`: a short PPO run leaves the whole run folder, a
//! run stopped (by `stop_after` or by its observer) and resumed ends bit-identical to an
//! uninterrupted one, the log's header is its row struct's, and bad requests are clear
//! errors before anything is written.

use std::path::{Path, PathBuf};

mod pipeline;

use groupnav_train::{Error, Observer, Quiet, RunSpec, train};

fn root() -> PathBuf {
    Path::new(concat!(env!("CARGO_MANIFEST_DIR"), "/../..")).to_path_buf()
}

/// A fresh temporary folder for one test.
fn scratch(name: &str) -> PathBuf {
    let dir = std::env::temp_dir().join(format!("groupnav-train-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    dir
}

/// A small PPO config in `dir`: 4 environments, windows of 8, an evaluation of 1 trial per
/// setting every 2 iterations, a checkpoint every iteration.
fn small_config(dir: &Path) -> PathBuf {
    let path = dir.join("small.toml");
    std::fs::write(
        &path,
        "name = \"small\"\niterations = 3\n[ppo]\nn_envs = 4\nn_steps = 8\nminibatch_size = 16\nepochs = 2\n\
         [log]\neval_every = 2\neval_trials = 1\ncheckpoint_every = 1\n",
    )
    .unwrap();
    path
}

fn spec(config: &Path, out: &Path) -> RunSpec {
    RunSpec {
        out: Some(out.to_path_buf()),
        ..RunSpec::new(config, root())
    }
}

fn bytes(path: PathBuf) -> Vec<u8> {
    std::fs::read(&path).unwrap_or_else(|e| panic!("{}: {e}", path.display()))
}

#[test]
fn a_run_leaves_its_folder_and_a_resumed_run_ends_the_same() {
    let dir = scratch("resume");
    let config = small_config(&dir);
    let straight = dir.join("straight");
    let outcome = train(&spec(&config, &straight), &mut Quiet).unwrap();
    assert!(outcome.finished);
    assert_eq!((outcome.done, outcome.total), (3, 3));
    for f in [
        "config.toml",
        "run.json",
        "log.csv",
        "checkpoint.safetensors",
        "model.safetensors",
        "curve.png",
    ] {
        assert!(straight.join(f).metadata().unwrap().len() > 0, "{f}");
    }
    let log = std::fs::read_to_string(straight.join("log.csv")).unwrap();
    let lines: Vec<&str> = log.lines().collect();
    assert_eq!(lines.len(), 4, "{log}");
    assert!(
        lines[0].starts_with("iteration,env_steps,wall_s,"),
        "{}",
        lines[0]
    );
    assert!(lines[0].ends_with("eval_group_intersections_per_trial"));
    // The evaluation columns are filled on iterations 2 and 3 (the last), empty on 1.
    assert!(lines[1].ends_with(",,,"), "{}", lines[1]);
    assert!(!lines[2].ends_with(",,,") && !lines[3].ends_with(",,,"));

    let stopped = dir.join("stopped");
    let first = RunSpec {
        stop_after: Some(2),
        ..spec(&config, &stopped)
    };
    let outcome = train(&first, &mut Quiet).unwrap();
    assert!(!outcome.finished);
    assert_eq!(outcome.done, 2);
    let resumed = RunSpec {
        resume: true,
        ..spec(&config, &stopped)
    };
    train(&resumed, &mut Quiet).unwrap();
    assert_eq!(
        bytes(stopped.join("checkpoint.safetensors")),
        bytes(straight.join("checkpoint.safetensors"))
    );
    let a = std::fs::read_to_string(stopped.join("log.csv")).unwrap();
    assert_eq!(a.lines().count(), 4, "{a}");
    let _ = std::fs::remove_dir_all(&dir);
}

/// Asks the driver to stop after `after` units.
struct StopAfter {
    after: u64,
    seen: Vec<u64>,
}

impl Observer for StopAfter {
    fn unit(&mut self, done: u64, _total: u64, message: &str) {
        assert!(!message.is_empty());
        self.seen.push(done);
    }
    fn should_stop(&mut self) -> bool {
        self.seen.len() as u64 >= self.after
    }
}

#[test]
fn an_observer_stops_a_run_that_stays_resumable() {
    let dir = scratch("observer");
    let config = small_config(&dir);
    let out = dir.join("run");
    let mut stop = StopAfter {
        after: 1,
        seen: Vec::new(),
    };
    let outcome = train(&spec(&config, &out), &mut stop).unwrap();
    assert_eq!((outcome.done, stop.seen.clone()), (1, vec![1]));
    assert!(!outcome.finished);
    let resumed = RunSpec {
        resume: true,
        ..spec(&config, &out)
    };
    let outcome = train(&resumed, &mut Quiet).unwrap();
    assert!(outcome.finished);
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn bad_requests_are_clear_errors() {
    let dir = scratch("bad");
    let config = small_config(&dir);
    let out = dir.join("run");
    // Resuming where there is no run.
    let err = train(
        &RunSpec {
            resume: true,
            ..spec(&config, &out)
        },
        &mut Quiet,
    )
    .unwrap_err();
    assert!(matches!(err, Error::RunDir { .. }), "{err}");
    assert!(err.to_string().contains("no checkpoint"), "{err}");
    // An unknown algorithm names the file, and no folder is made.
    let bad = dir.join("bad.toml");
    std::fs::write(&bad, "algorithm = \"dqn\"\n").unwrap();
    let other = dir.join("other");
    let err = train(&spec(&bad, &other), &mut Quiet)
        .unwrap_err()
        .to_string();
    assert!(err.contains("bad.toml") && err.contains("dqn"), "{err}");
    assert!(!other.exists());
    // A bad field names the file and the field.
    std::fs::write(&bad, "[ppo]\nn_envs = 0\n").unwrap();
    let err = train(&spec(&bad, &other), &mut Quiet)
        .unwrap_err()
        .to_string();
    assert!(err.contains("bad.toml") && err.contains("n_envs"), "{err}");
    assert!(!other.exists());
    // A finished run is not overwritten.
    train(&spec(&config, &out), &mut Quiet).unwrap();
    let err = train(&spec(&config, &out), &mut Quiet)
        .unwrap_err()
        .to_string();
    assert!(err.contains("already holds a run"), "{err}");
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn a_fork_under_its_own_config_equals_the_resume_and_refuses_another_network() {
    let dir = scratch("fork");
    let config = small_config(&dir);
    let parent = dir.join("parent");
    let stopped = RunSpec {
        stop_after: Some(2),
        ..spec(&config, &parent)
    };
    train(&stopped, &mut Quiet).unwrap();
    let ckpt = parent.join("checkpoint.safetensors");
    // Forked under the parent's own config, the run is the parent resumed.
    let same = dir.join("same");
    let outcome = train(
        &RunSpec {
            fork: Some(ckpt.clone()),
            ..spec(&config, &same)
        },
        &mut Quiet,
    )
    .unwrap();
    assert_eq!((outcome.done, outcome.total), (3, 3));
    train(
        &RunSpec {
            resume: true,
            ..spec(&config, &parent)
        },
        &mut Quiet,
    )
    .unwrap();
    assert_eq!(
        bytes(same.join("model.safetensors")),
        bytes(parent.join("model.safetensors"))
    );
    // Another learning rate: a different last iteration from the same state.
    let changed = dir.join("changed.toml");
    let text = std::fs::read_to_string(&config).unwrap();
    std::fs::write(
        &changed,
        text.replace("[ppo]\n", "[ppo]\nlearning_rate = 0.01\n"),
    )
    .unwrap();
    let other = dir.join("other");
    train(
        &RunSpec {
            fork: Some(ckpt.clone()),
            ..spec(&changed, &other)
        },
        &mut Quiet,
    )
    .unwrap();
    assert_ne!(
        bytes(other.join("model.safetensors")),
        bytes(same.join("model.safetensors"))
    );
    // Another network is refused, naming the checkpoint.
    let wider = dir.join("wider.toml");
    std::fs::write(&wider, format!("{text}[net]\nmlp1 = [64, 32]\n")).unwrap();
    let err = train(
        &RunSpec {
            fork: Some(ckpt.clone()),
            ..spec(&wider, &dir.join("wider"))
        },
        &mut Quiet,
    )
    .unwrap_err()
    .to_string();
    assert!(
        err.contains("checkpoint.safetensors") && err.contains("[net]"),
        "{err}"
    );
    let _ = std::fs::remove_dir_all(&dir);
}

#[test]
fn paths_inside_a_config_are_found_from_any_root() {
    // The shipped configs name `configs/paper.toml` and `models/sarl.safetensors`: found
    // from the config file's folders upward, whatever the root (the working directory).
    let elsewhere = scratch("elsewhere");
    for name in ["group_aware", "sarl", "socialnce"] {
        let config = root().join(format!("configs/train/{name}.toml"));
        let spec = RunSpec::new(&config, &elsewhere);
        groupnav_train::check(&spec).unwrap_or_else(|e| panic!("{name}: {e}"));
        assert_eq!(
            spec.resolve_in_config(Path::new("configs/paper.toml"))
                .canonicalize()
                .unwrap(),
            root().join("configs/paper.toml").canonicalize().unwrap()
        );
    }
    // A path found nowhere is read from the root, which the error names.
    let bad = elsewhere.join("bad.toml");
    std::fs::write(&bad, "[world]\nenv_config = \"nowhere/world.toml\"\n").unwrap();
    let err = groupnav_train::check(&RunSpec::new(&bad, &elsewhere))
        .unwrap_err()
        .to_string();
    assert!(err.contains("bad.toml") && err.contains("nowhere"), "{err}");
    let _ = std::fs::remove_dir_all(&elsewhere);
}
