//! Scenes with walls: every scenario of the suite loads, samples reproducibly and keeps its
//! pedestrians off the walls at every step in both profiles; a hand-built robot-into-wall
//! collision; the straight robot hits the corner of `blind_corner`; bad scenario files are
//! rejected with the entry named.

use std::path::{Path, PathBuf};

use crowdnav::{Action, Env, EnvConfig, Hit, Outcome, Vec2, policies, sample_scene, suite};

fn configs() -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs")
}

fn load(name: &str) -> EnvConfig {
    EnvConfig::from_toml_file(&suite::path(&configs(), name))
        .unwrap_or_else(|e| panic!("{name}: {e}"))
}

#[test]
fn the_suite_is_exactly_the_files() {
    let mut files: Vec<String> = std::fs::read_dir(configs().join("scenarios"))
        .unwrap()
        .map(|e| e.unwrap().file_name().to_string_lossy().into_owned())
        .filter_map(|f| f.strip_suffix(".toml").map(str::to_owned))
        .collect();
    files.sort();
    let mut names: Vec<String> = suite::names().map(str::to_owned).collect();
    names.sort();
    assert_eq!(files, names);
    for name in suite::names() {
        let cfg = load(name);
        assert_eq!(cfg.scenario.as_ref().unwrap().name, name);
    }
}

/// Runs `episodes` episodes of every scenario with `policy`, checking at every step that no
/// present pedestrian's move crossed a wall; returns the outcomes.
fn run_all(profile: socialforce::Profile, episodes: u64, policy: fn(&Env) -> Action) {
    for name in suite::names() {
        let mut cfg = load(name);
        cfg.socialforce.profile = profile;
        let mut env = Env::new(cfg.clone(), 11).unwrap();
        let segments = env.walls().segments().to_vec();
        for episode in 0..episodes {
            env.reset(episode).unwrap();
            assert_eq!(env.scene(), &sample_scene(&cfg, 11, episode).unwrap());
            loop {
                let before: Vec<Vec2> = env.human_positions().to_vec();
                let active: Vec<bool> = env.human_active().to_vec();
                let step = env.step(policy(&env)).unwrap();
                for (i, (a, b)) in before.iter().zip(env.human_positions()).enumerate() {
                    if !(active[i] && env.human_active()[i]) || env.human_entered()[i] {
                        continue;
                    }
                    for s in &segments {
                        assert!(
                            !crowd_geom::intersect_segment_segment(*a, *b, s.start, s.end),
                            "{name} episode {episode}: pedestrian {i} crossed {s:?} from {a:?} to {b:?}"
                        );
                    }
                }
                if let Some(outcome) = step.outcome {
                    assert_ne!(outcome, Outcome::NonFinite, "{name} episode {episode}");
                    break;
                }
            }
        }
    }
}

#[test]
fn no_pedestrian_crosses_a_wall_in_either_profile() {
    // The 1,000-episode version runs in CI: `cargo xtask scenarios --check`.
    run_all(socialforce::Profile::Corrected, 3, policies::orca);
    run_all(socialforce::Profile::PySocialForce, 3, policies::straight);
}

#[test]
fn the_robot_hits_a_wall_it_drives_into() {
    let text = r#"
[scenario]
name = "wall_ahead"
bounds = { min = [-3.0, -3.0], max = [3.0, 3.0] }
robot = { start = [0.0, -2.0], goal = [0.0, 2.5] }
[[scenario.pedestrians]]
count = 1
spawn = [2.5, -2.5]
goal = [2.5, -2.0]
[[scene.walls]]
points = [[-1.0, 0.0], [1.0, 0.0]]
"#;
    let cfg = EnvConfig::from_toml_str(text, Path::new("wall_ahead.toml")).unwrap();
    let mut env = Env::new(cfg, 0).unwrap();
    let mut steps = 0;
    let outcome = loop {
        steps += 1;
        let step = env.step(Action::Velocity(Vec2::new(0.0, 1.0))).unwrap();
        if let Some(o) = step.outcome {
            // The collision term is charged for the wall.
            assert_eq!(step.terms.collision, -env.config().reward.collision);
            break o;
        }
    };
    assert_eq!(outcome, Outcome::Collision);
    assert_eq!(env.hit(), Some(Hit::Wall(0)));
    // Centre 2 m below the wall, radius 0.3: contact after 1.7 m, i.e. during step 7.
    assert_eq!(steps, 7);
}

#[test]
fn the_straight_robot_cuts_the_blind_corner() {
    let mut env = Env::new(load("blind_corner"), 0).unwrap();
    for episode in 0..5 {
        env.reset(episode).unwrap();
        let outcome = loop {
            if let Some(o) = env.step(policies::straight(&env)).unwrap().outcome {
                break o;
            }
        };
        assert_eq!(outcome, Outcome::Collision, "episode {episode}");
        assert!(matches!(env.hit(), Some(Hit::Wall(_))), "{:?}", env.hit());
    }
}

#[test]
fn bad_scenarios_name_their_entry() {
    let base = r#"
[scenario]
name = "bad"
bounds = { min = [-3.0, -3.0], max = [3.0, 3.0] }
robot = { start = [0.0, -2.0], goal = [0.0, 2.0] }
"#;
    let check = |extra: &str, want: &[&str]| {
        let text = format!("{base}{extra}");
        let err = EnvConfig::from_toml_str(&text, Path::new("bad.toml"))
            .expect_err(extra)
            .to_string();
        assert!(err.contains("bad.toml"), "{err}");
        for w in want {
            assert!(err.contains(w), "{extra}\n→ {err}");
        }
    };
    let ped = "[[scenario.pedestrians]]\ncount = 1\nspawn = [2.0, 0.0]\ngoal = [-2.0, 0.0]\n";
    // A wall of one point, and a non-finite one.
    check(
        &format!("{ped}[[scene.walls]]\npoints = [[0.0, 0.0]]\n"),
        &["scene.walls[0]", "1 point"],
    );
    check(
        &format!("{ped}[[scene.walls]]\npoints = [[0.0, 0.0], [nan, 1.0]]\n"),
        &["scene.walls[0]", "non-finite"],
    );
    // The robot's start inside a wall.
    check(
        &format!("{ped}[[scene.walls]]\npoints = [[-1.0, -2.0], [1.0, -2.0]]\n"),
        &["scenario.robot.start", "inside a wall"],
    );
    // A goal behind a closed wall.
    check(
        &format!(
            "{ped}[[scene.walls]]\npoints = [[-1.0, 1.0], [1.0, 1.0], [1.0, 2.8], [-1.0, 2.8]]\nclosed = true\n"
        ),
        &["scenario.robot.goal", "no free path"],
    );
    // A density that cannot be placed.
    check(
        "[[scenario.pedestrians]]\ndensity = 3.0\nspawn = { min = [-2.0, 1.0], max = [2.0, 2.0] }\ngoal = [0.0, -2.5]\n",
        &["scenario.pedestrians[0]", "cannot place"],
    );
    // Two counts, none, a spawn out of the bounds.
    check(
        "[[scenario.pedestrians]]\ncount = 1\ndensity = 0.1\nspawn = [2.0, 0.0]\ngoal = [0.0, 0.0]\n",
        &["scenario.pedestrians[0].count", "exactly one"],
    );
    check(
        "[[scenario.pedestrians]]\nspawn = [2.0, 0.0]\ngoal = [0.0, 0.0]\n",
        &["exactly one"],
    );
    check(
        "[[scenario.pedestrians]]\ncount = 1\nspawn = [9.0, 0.0]\ngoal = [0.0, 0.0]\n",
        &["scenario.pedestrians[0].spawn", "bounds"],
    );
    check(
        "[[scenario.pedestrians]]\ncount = 1\nspawn = [2.0, 0.0]\n",
        &["needs a goal"],
    );
    check(
        "[[scenario.pedestrians]]\ncount = 1\nspeed = -1.0\nspawn = [2.0, 0.0]\ngoal = [0.0, 0.0]\n",
        &["speed", "-1"],
    );
    check(
        "[[scenario.pedestrians]]\ncount = 1\nspawn = [2.0, 0.0]\ngoal = [0.0, 0.0]\nwhere = 1\n",
        &["where"],
    );
}

#[test]
fn late_starts_routes_standing_and_reentry() {
    let text = r#"
[scenario]
name = "timetable"
bounds = { min = [-6.0, -6.0], max = [6.0, 6.0] }
robot = { start = [-5.0, -5.0], goal = [-5.0, -4.0] }
[[scenario.pedestrians]]
count = 1
spawn = [0.0, -3.0]
route = [[3.0, -3.0], [3.0, 3.0]]
reenter = true
[[scenario.pedestrians]]
count = 1
start_time = 2.0
spawn = [-3.0, 3.0]
goal = [3.0, 3.0]
[[scenario.pedestrians]]
groups = 1
group_sizes = [3]
standing = true
spawn = [-3.0, 0.0]
"#;
    let cfg = EnvConfig::from_toml_str(text, Path::new("timetable.toml")).unwrap();
    assert_eq!(cfg.humans.n_humans, 5);
    let mut env = Env::new(cfg, 0).unwrap();
    let standing: Vec<Vec2> = env.human_positions()[2..5].to_vec();
    assert_eq!(env.human_active(), [true, false, true, true, true]);
    let (mut turned, mut reentered, mut late_seen) = (false, false, false);
    let mut mask = vec![0.0; env.config().humans.max_humans];
    let mut rows = vec![0.0; env.joint_state_len()];
    for _ in 0..80 {
        // Stand still next to the goal: the episode runs to its time limit.
        env.step(Action::Velocity(Vec2::ZERO)).unwrap();
        let p = env.human_positions();
        turned |= p[0].x > 2.0 && p[0].y > 0.0;
        reentered |= turned && (p[0] - Vec2::new(0.0, -3.0)).length() < 0.5;
        if env.time() < 2.0 - 1e-9 {
            assert!(!env.human_active()[1]);
        } else {
            late_seen |= env.human_active()[1] && p[1].length() < 10.0;
        }
        // The standing group never moves.
        assert_eq!(&p[2..5], &standing[..]);
        env.write_joint_state(&mut rows, &mut mask);
        let present = env.human_active().iter().filter(|a| **a).count();
        assert_eq!(mask.iter().filter(|m| **m == 1.0).count(), present);
        if env.outcome().is_some() {
            break;
        }
    }
    assert!(
        turned && reentered && late_seen,
        "{turned} {reentered} {late_seen}"
    );
}

/// A pedestrian alone, walking through a door in a wall, the robot parked in a corner.
fn door(width: f64, profile: &str) -> EnvConfig {
    let h = width / 2.0;
    let text = format!(
        r#"
[scenario]
name = "door"
bounds = {{ min = [-6.0, -6.0], max = [6.0, 6.0] }}
robot = {{ start = [-5.5, -5.5], goal = [-5.5, -4.5] }}
[[scenario.pedestrians]]
count = 1
spawn = {{ min = [-1.0, 2.5], max = [1.0, 3.0] }}
route = [[0.0, 1.0], [0.0, -1.0]]
goal = {{ min = [-1.5, -4.8], max = [1.5, -4.6] }}
[[scene.walls]]
points = [[-6.0, 0.0], [-{h}, 0.0]]
[[scene.walls]]
points = [[{h}, 0.0], [6.0, 0.0]]
[socialforce]
profile = "{profile}"
[scene]
time_limit = 20.0
"#
    );
    EnvConfig::from_toml_str(&text, Path::new("door.toml")).unwrap()
}

#[test]
fn doors_let_pedestrians_through() {
    // The narrowest doors the suite relies on: 1.2 m in the corrected profile, 1.4 m in the
    // package's (a sum over wall points; 1.2 m blocks it). docs/scenarios.md.
    for (width, profile, through) in [
        (1.2, "corrected", true),
        (1.4, "pysocialforce", true),
        (1.2, "pysocialforce", false),
    ] {
        let mut env = Env::new(door(width, profile), 0).unwrap();
        for episode in 0..10 {
            env.reset(episode).unwrap();
            while env
                .step(Action::Velocity(Vec2::ZERO))
                .unwrap()
                .outcome
                .is_none()
            {}
            let passed = env.human_positions()[0].y < -1.0;
            assert_eq!(passed, through, "{profile} {width} m episode {episode}");
        }
    }
}

#[test]
fn an_episode_is_the_same_every_time() {
    // Routes, re-entry, late starts, standing groups and walls: the same (seed, episode)
    // gives the same states bit for bit, whatever ran before on the environment.
    for name in ["groups_in_plaza", "entering_room", "standing_group_hallway"] {
        let cfg = load(name);
        let run = |env: &mut Env, episode: u64| {
            env.reset(episode).unwrap();
            let mut states = Vec::new();
            loop {
                let step = env.step(policies::orca(env)).unwrap();
                states.push((env.robot().position, env.human_positions().to_vec()));
                if step.outcome.is_some() {
                    return (states, step.outcome);
                }
            }
        };
        let mut a = Env::new(cfg.clone(), 5).unwrap();
        let mut b = Env::new(cfg, 5).unwrap();
        let first = run(&mut a, 3);
        run(&mut b, 7);
        assert_eq!(first, run(&mut b, 3), "{name}");
    }
}
