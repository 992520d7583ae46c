//! The whole loop on one machine: the `groupnav-ros` binary in lockstep and
//! `groupnav-ros sim`'s environment over DDS reproduce the evaluation's trials of the
//! group-aware model exactly (outcome, steps, time, final position, bit for bit), and the
//! wall-aware model's with a scenario's walls as the node's static map (`--map`).

use std::process::{Child, Command, Stdio};

use crowdnav::EnvConfig;
use groupnav_ros::sim::{self, SimWiring};

struct Node(Child);

impl Drop for Node {
    fn drop(&mut self) {
        self.0.kill().ok();
        self.0.wait().ok();
    }
}

impl Node {
    /// The node in lockstep on `domain`, with the sim's odometry and people and `args`.
    fn lockstep(domain: u16, args: &[&str]) -> Self {
        let common = [
            "--lockstep",
            "--pose-type",
            "odometry",
            "--people-type",
            "people",
            "--measured-velocity",
            "--goal-tolerance",
            "0",
        ];
        Node(
            Command::new(env!("CARGO_BIN_EXE_groupnav-ros"))
                .args(args)
                .args(common)
                .env("ROS_DOMAIN_ID", domain.to_string())
                .stdout(Stdio::null())
                .stderr(Stdio::null())
                .spawn()
                .expect("the node starts"),
        )
    }
}

/// The sim's topics on `domain`, at the paper's speed scale.
fn wiring(domain: u16) -> SimWiring {
    SimWiring {
        domain_id: domain,
        odometry: "/robot_pose".to_owned(),
        people: "/people".to_owned(),
        goal: "/goal_pose".to_owned(),
        cmd_vel: "/cmd_vel".to_owned(),
        scale: 0.5,
        timeout: 30.0,
    }
}

#[test]
fn node_and_sim_in_lockstep_give_the_evaluations_trials() {
    let domain = 140 + (std::process::id() % 80) as u16;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let model = format!("{root}/models/group_aware.safetensors");
    let _node = Node::lockstep(domain, &["--model", &model, "--world", "paper"]);
    let setting = eval::Setting::parse("single/5").unwrap();
    let cfg = setting.config(&EnvConfig::paper());
    let wiring = wiring(domain);
    let trials = 4;
    let got = sim::run(&cfg, 0, trials, &wiring, |_| {}).expect("the loop runs");
    let choice = eval::Choice::parse(&format!("learned={model}"), &cfg).unwrap();
    for (k, end) in got.iter().enumerate() {
        let want = eval::run_trial(
            &cfg,
            "single/5",
            0,
            k as u64,
            "group-aware",
            &mut choice.make(),
        )
        .unwrap();
        let last = want.steps.last().unwrap();
        assert_eq!(end.outcome, want.outcome, "trial {k}");
        assert_eq!(end.steps as usize, want.steps.len(), "trial {k}");
        assert_eq!(end.time.to_bits(), last.time.to_bits(), "trial {k}");
        assert_eq!(end.robot, last.robot_position.to_array(), "trial {k}");
    }
    // Whole episodes, not a loop that ended at once.
    assert_eq!(got.len(), trials as usize);
    assert!(got.iter().all(|e| e.steps > 10), "{got:?}");
    assert!(
        got.iter().any(|e| e.outcome == crowdnav::Outcome::Success),
        "{got:?}"
    );
}

#[test]
fn a_wall_aware_model_with_a_map_in_lockstep_gives_the_evaluations_trials() {
    let domain = 60 + (std::process::id() % 70) as u16;
    let root = concat!(env!("CARGO_MANIFEST_DIR"), "/../..");
    let model = format!("{root}/models/groupnav_walls.safetensors");
    let scene = format!("{root}/configs/scenarios/group_at_doorway.toml");
    let _node = Node::lockstep(
        domain,
        &["--model", &model, "--world", &scene, "--map", &scene],
    );
    let cfg = EnvConfig::from_toml_file(std::path::Path::new(&scene)).unwrap();
    let wiring = wiring(domain);
    let trials = 3;
    let got = sim::run(&cfg, 0, trials, &wiring, |_| {}).expect("the loop runs");
    let choice = eval::Choice::parse(&format!("learned={model}"), &cfg).unwrap();
    assert_eq!(got.len(), trials as usize);
    for (k, end) in got.iter().enumerate() {
        let want = eval::run_trial(
            &cfg,
            "group_at_doorway",
            0,
            k as u64,
            "groupnav-walls",
            &mut choice.make(),
        )
        .unwrap();
        let last = want.steps.last().unwrap();
        assert_eq!(end.outcome, want.outcome, "trial {k}");
        assert_eq!(end.steps as usize, want.steps.len(), "trial {k}");
        assert_eq!(end.robot, last.robot_position.to_array(), "trial {k}");
    }
    assert!(got.iter().all(|e| e.steps > 10), "{got:?}");
}
