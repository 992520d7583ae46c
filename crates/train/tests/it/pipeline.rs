//! A job of the three trainers (`pipeline::run_job`) on two lanes, interrupted and run
//! again, gives the same model files, byte for byte, as its stages run one by one, the
//! second SocialNCE student collecting its own demonstrations; bad jobs are errors.

use std::path::{Path, PathBuf};

use groupnav_train::pipeline::{Stage, Wait, run_job};
use groupnav_train::{Quiet, RunSpec, train};

use crate::{bytes, root, scratch};

/// The paper's world with 5 s episodes (debug builds test quickly), as a file in `dir`.
fn short_world(dir: &Path) -> PathBuf {
    let mut world = crowdnav::EnvConfig::paper();
    world.scene.time_limit = 5.0;
    let path = dir.join("world.toml");
    std::fs::write(&path, toml::to_string(&world).unwrap()).unwrap();
    path
}

/// The five tiny configs of Table I's pipeline: SARL, two PPO runs, two SocialNCE students.
fn configs(dir: &Path) -> Vec<(&'static str, PathBuf)> {
    let world = short_world(dir);
    let world = format!("env_config = {:?}", world.display().to_string());
    let files = [
        (
            "sarl",
            format!(
                "algorithm = \"sarl\"\nname = \"sarl\"\n[world]\n{world}\n\
                 [il]\nepisodes = 4\nepochs = 1\n\
                 [rl]\nepisodes = 2\ntrain_batches = 2\nbatch_size = 16\ntarget_update = 2\n\
                 [log]\neval_trials = 1\n"
            ),
        ),
        (
            "aware",
            format!(
                "name = \"aware\"\niterations = 3\n[world]\n{world}\n\
                 [ppo]\nn_envs = 4\nn_steps = 8\nminibatch_size = 16\nepochs = 2\n\
                 [log]\neval_every = 2\neval_trials = 1\ncheckpoint_every = 1\n"
            ),
        ),
        (
            "unaware",
            format!(
                "name = \"unaware\"\niterations = 3\n[world]\n{world}\ngroup_reward = 0.0\n\
                 [ppo]\nn_envs = 4\nn_steps = 8\nminibatch_size = 16\nepochs = 2\n\
                 [log]\neval_every = 2\neval_trials = 1\ncheckpoint_every = 1\n"
            ),
        ),
        ("snce", snce_config(&world, "snce", 2.0)),
        ("snce_nocl", snce_config(&world, "snce_nocl", 0.0)),
    ];
    files
        .into_iter()
        .map(|(name, text)| {
            let path = dir.join(format!("{name}.toml"));
            std::fs::write(&path, text).unwrap();
            (name, path)
        })
        .collect()
}

fn snce_config(world: &str, name: &str, weight: f64) -> String {
    format!(
        "algorithm = \"socialnce\"\nname = \"{name}\"\n[world]\n{world}\n\
         [world.reward]\nprogress = 0.1\n\
         [data]\nexpert = \"no/such/expert.safetensors\"\nepisodes = 4\n\
         [bc]\nepochs = 2\nbatch_size = 32\n[contrast]\nweight = {weight:?}\n\
         [log]\neval_trials = 1\n"
    )
}

/// The job: SARL first, the students after it (the second from the first's demonstrations).
fn job(configs: &[(&str, PathBuf)], out: &Path, stop_after: Option<u64>) -> Vec<Stage> {
    let expert = out.join("sarl/model.safetensors");
    configs
        .iter()
        .map(|(name, config)| {
            let mut spec = RunSpec {
                out: Some(out.join(name)),
                stop_after,
                ..RunSpec::new(config, root())
            };
            let wait = match *name {
                "snce" => Wait::Finished(0),
                "snce_nocl" => Wait::Units(3, 1),
                _ => Wait::None,
            };
            if name.starts_with("snce") {
                spec.expert = Some(expert.clone());
            }
            if *name == "snce_nocl" {
                spec.demonstrations = Some(out.join("snce/checkpoint.safetensors"));
            }
            Stage {
                name: (*name).to_owned(),
                spec,
                wait,
            }
        })
        .collect()
}

#[test]
fn a_job_on_two_lanes_equals_its_stages_one_by_one_and_resumes() {
    let dir = scratch("pipeline");
    let configs = configs(&dir);

    // One by one, each student collecting its own demonstrations.
    let alone = dir.join("alone");
    for (name, config) in &configs {
        let spec = RunSpec {
            out: Some(alone.join(name)),
            expert: name
                .starts_with("snce")
                .then(|| alone.join("sarl/model.safetensors")),
            ..RunSpec::new(config, root())
        };
        assert!(train(&spec, &mut Quiet).unwrap().finished, "{name}");
    }

    // The job, stopped after one unit of each stage it could start, then run to the end.
    let together = dir.join("together");
    let first = run_job(&job(&configs, &together, Some(1)), 2, &Quiet).unwrap();
    assert!(
        first[..3]
            .iter()
            .all(|o| o.as_ref().is_some_and(|o| !o.finished && o.done >= 1))
    );
    assert!(
        first[3].is_none() && first[4].is_none(),
        "SARL did not finish"
    );
    let second = run_job(&job(&configs, &together, None), 2, &Quiet).unwrap();
    assert!(
        second
            .iter()
            .all(|o| o.as_ref().is_some_and(|o| o.finished))
    );

    for (name, _) in &configs {
        assert!(
            bytes(alone.join(name).join("model.safetensors"))
                == bytes(together.join(name).join("model.safetensors")),
            "{name}: the job's model differs from the stage run alone"
        );
    }
    let run: serde_json::Value =
        serde_json::from_slice(&bytes(together.join("snce_nocl/run.json"))).unwrap();
    assert!(
        run["demonstrations_from"]
            .as_str()
            .is_some_and(|p| p.ends_with("snce/checkpoint.safetensors")),
        "{run}"
    );
    // Run once more: every stage is finished, nothing changes.
    let third = run_job(&job(&configs, &together, None), 1, &Quiet).unwrap();
    assert!(third.iter().all(|o| o.as_ref().is_some_and(|o| o.finished)));
    for (name, _) in &configs {
        assert!(
            bytes(alone.join(name).join("model.safetensors"))
                == bytes(together.join(name).join("model.safetensors")),
            "{name}"
        );
    }
}

#[test]
fn bad_jobs_and_foreign_demonstrations_are_clear_errors() {
    let dir = scratch("pipeline-bad");
    let configs = configs(&dir);
    let out = dir.join("job");
    let mut stages = job(&configs, &out, None);
    stages[0].wait = Wait::Finished(3);
    let err = run_job(&stages, 2, &Quiet).unwrap_err().to_string();
    assert!(
        err.contains("stage `sarl`") && err.contains("not an earlier one"),
        "{err}"
    );
    let mut stages = job(&configs, &out, None);
    stages[2].spec.out = stages[1].spec.out.clone();
    let err = run_job(&stages, 2, &Quiet).unwrap_err().to_string();
    assert!(
        err.contains("stage `unaware`") && err.contains("shares its run folder"),
        "{err}"
    );

    // Demonstrations of another world are not this run's.
    let sarl = RunSpec {
        out: Some(out.join("sarl")),
        ..RunSpec::new(&configs[0].1, root())
    };
    train(&sarl, &mut Quiet).unwrap();
    let expert = Some(out.join("sarl/model.safetensors"));
    let first = RunSpec {
        out: Some(out.join("snce")),
        expert: expert.clone(),
        stop_after: Some(1),
        ..RunSpec::new(&configs[3].1, root())
    };
    train(&first, &mut Quiet).unwrap();
    let other = dir.join("other.toml");
    let text = std::fs::read_to_string(&configs[4].1)
        .unwrap()
        .replace("episodes = 4", "episodes = 5");
    std::fs::write(&other, text).unwrap();
    let student = RunSpec {
        out: Some(out.join("other")),
        expert,
        demonstrations: Some(out.join("snce/checkpoint.safetensors")),
        ..RunSpec::new(&other, root())
    };
    let err = train(&student, &mut Quiet).unwrap_err().to_string();
    assert!(
        err.contains("snce/checkpoint.safetensors") && err.contains("data.episodes"),
        "{err}"
    );
}
