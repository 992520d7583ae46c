//! The paper's world against PySocialForce 1.1.2 driven the authors' way: scenes recorded by
//! `xtask/python/record_socialgroupnav.py` (a fresh one-step `pysocialforce.Simulator` per
//! environment step from the preferred velocities, the visible robot last) are replayed by
//! `Env` with `EnvConfig::paper()` and the recorded robot actions.

use crowdnav::{Action, Env, EnvConfig, Scene, Vec2};
use serde::Deserialize;

#[derive(Deserialize)]
struct Golden {
    time_step: f64,
    scenes: Vec<Recorded>,
}

#[derive(Deserialize)]
struct Recorded {
    name: String,
    human_starts: Vec<[f64; 2]>,
    human_goals: Vec<[f64; 2]>,
    groups: Vec<Vec<usize>>,
    robot_start: [f64; 2],
    robot_goal: [f64; 2],
    steps: usize,
    robot_actions: Vec<[f64; 2]>,
    robot_positions: Vec<[f64; 2]>,
    human_positions: Vec<Vec<[f64; 2]>>,
    human_velocities: Vec<Vec<[f64; 2]>>,
    forces_social: Vec<Vec<[f64; 2]>>,
    forces_total: Vec<Vec<[f64; 2]>>,
}

fn v(a: [f64; 2]) -> Vec2 {
    Vec2::new(a[0], a[1])
}

impl Recorded {
    fn scene(&self) -> Scene {
        Scene {
            starts: self.human_starts.iter().copied().map(v).collect(),
            goals: self.human_goals.iter().copied().map(v).collect(),
            groups: self.groups.clone(),
            robot_start: v(self.robot_start),
            robot_goal: v(self.robot_goal),
            plan: Vec::new(),
        }
    }
}

fn golden() -> Golden {
    let text = include_str!("../golden/socialgroupnav.json");
    serde_json::from_str(text).expect("golden file parses")
}

/// Largest difference between a state and a recording, in units of the recording's
/// magnitude (at least 1).
fn worst(got: &[Vec2], want: &[[f64; 2]]) -> f64 {
    assert_eq!(got.len(), want.len());
    got.iter()
        .zip(want)
        .map(|(g, w)| (*g - v(*w)).abs().max_element() / v(*w).abs().max_element().max(1.0))
        .fold(0.0, f64::max)
}

/// Replays one recording until the episode ends (collisions and success are tested with
/// 1 mm discs so that the recording's fixed number of steps is mostly used); returns the
/// number of steps compared and the worst relative error of positions, velocities and forces.
fn replay(g: &Golden, r: &Recorded) -> (usize, f64) {
    let n = r.human_starts.len();
    let mut cfg = EnvConfig::paper();
    assert_eq!(cfg.scene.time_step, g.time_step);
    cfg.humans.n_humans = n;
    cfg.humans.max_humans = n;
    cfg.humans.radius = 1e-3;
    cfg.robot.radius = 1e-3;
    cfg.reward.d_coll = 1e-3;
    cfg.scene.min_separation = 0.0; // the sampled first scene is not used
    let mut env = Env::new(cfg, 0).unwrap();
    env.reset_to_scene(0, r.scene()).unwrap();
    let mut err = worst(env.human_positions(), &r.human_positions[0])
        .max(worst(env.human_velocities(), &r.human_velocities[0]));
    let mut compared = 0;
    for k in 0..r.steps {
        let step = env.step(Action::Velocity(v(r.robot_actions[k]))).unwrap();
        let forces = env.sim().forces();
        err = err
            .max(worst(env.human_positions(), &r.human_positions[k + 1]))
            .max(worst(env.human_velocities(), &r.human_velocities[k + 1]))
            .max(worst(&forces.social, &r.forces_social[k]))
            .max(worst(&forces.total, &r.forces_total[k]))
            .max(worst(
                &[env.robot().position],
                &r.robot_positions[k + 1..k + 2],
            ));
        compared += 1;
        if step.outcome.is_some() {
            break;
        }
    }
    (compared, err)
}

#[test]
fn paper_world_equals_pysocialforce_driven_the_authors_way() {
    let g = golden();
    assert!(g.scenes.len() >= 6);
    let mut total = 0;
    for r in &g.scenes {
        let (steps, err) = replay(&g, r);
        eprintln!(
            "{:>26}: {steps:>2} steps, worst relative error {err:.1e}",
            r.name
        );
        assert!(err <= 1e-13, "{}: {err:e}", r.name);
        assert!(steps >= 20, "{}: only {steps} steps compared", r.name);
        total += steps;
    }
    assert!(total >= 200, "{total}");
}

#[test]
fn the_robot_pushes_pedestrians_in_the_paper_world() {
    // The robot's preferred velocity is part of every one-step simulation: hiding it changes
    // the pedestrians' motion (a check that the golden comparison is not blind to the robot).
    let g = golden();
    let r = g.scenes.iter().find(|r| r.name == "single_5").unwrap();
    let n = r.human_starts.len();
    let mut cfg = EnvConfig::paper();
    cfg.humans.n_humans = n;
    cfg.robot.visible = false;
    let mut env = Env::new(cfg, 0).unwrap();
    env.reset_to_scene(0, r.scene()).unwrap();
    for k in 0..15 {
        env.step(Action::Velocity(v(r.robot_actions[k]))).unwrap();
    }
    assert!(worst(env.human_positions(), &r.human_positions[15]) > 1e-6);
}
