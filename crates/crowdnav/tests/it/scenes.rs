//! Group statistics of the sampler, and end-to-end behaviour on sampled scenes.

use crowdnav::seed::stream_rng;
use crowdnav::{Action, Env, EnvConfig, Grouping, Outcome, sample_group_sizes, sample_scene};

/// Mean number of groups (singletons included) over 250 episodes, as the paper counts them.
fn mean_groups(n_humans: usize) -> f64 {
    let mut cfg = EnvConfig::default();
    cfg.humans.n_humans = n_humans;
    cfg.humans.grouping = Grouping::Stochastic;
    let total: usize = (0..250)
        .map(|e| sample_scene(&cfg, 0, e).unwrap().groups.len())
        .sum();
    total as f64 / 250.0
}

#[test]
fn stochastic_group_counts_near_the_paper() {
    // The paper reports 2.548 groups for 5 pedestrians and 4.884 for 10 (250 episodes each).
    let (five, ten) = (mean_groups(5), mean_groups(10));
    eprintln!("mean groups over 250 episodes: 5 pedestrians {five:.3}, 10 pedestrians {ten:.3}");
    assert!((five - 2.548).abs() < 0.25, "{five}");
    assert!((ten - 4.884).abs() < 0.4, "{ten}");
}

#[test]
fn poisson_sizes_have_the_right_mean() {
    // Without truncation, Poisson(1.2) + 1 has mean 2.2: use many pedestrians.
    let mut rng = stream_rng(0, "test", 0);
    let sizes = sample_group_sizes(100_000, Grouping::Stochastic, 1.2, &mut rng);
    let mean = 100_000.0 / sizes.len() as f64;
    assert!((mean - 2.2).abs() < 0.02, "{mean}");
}

#[test]
fn standing_still_times_out_and_walking_into_a_pedestrian_collides() {
    let mut env = Env::new(EnvConfig::default(), 1).unwrap();
    let mut last = None;
    for _ in 0..200 {
        if let Some(o) = env.step(Action::Discrete(0)).unwrap().outcome {
            last = Some(o);
            break;
        }
    }
    // A robot standing at its start: pedestrians avoid it or pass; it never reaches the goal.
    assert!(
        matches!(last, Some(Outcome::Timeout | Outcome::Collision)),
        "{last:?}"
    );
    if last == Some(Outcome::Timeout) {
        assert!((env.time() - 25.0).abs() < 1e-9);
        assert_eq!(env.steps(), 100);
    }
}

#[test]
fn bad_actions() {
    let mut env = Env::new(EnvConfig::default(), 1).unwrap();
    assert!(
        env.step(Action::Discrete(81))
            .unwrap_err()
            .to_string()
            .contains("81")
    );
    let step = env
        .step(Action::Velocity(crowdnav::Vec2::new(f64::NAN, 0.0)))
        .unwrap();
    assert_eq!(step.outcome, Some(Outcome::InvalidAction));
    // A finished episode stays finished.
    assert_eq!(
        env.step(Action::Discrete(0)).unwrap().outcome,
        Some(Outcome::InvalidAction)
    );
}

use crowdnav::{Scene, Vec2};

/// One pedestrian and the robot on a hand-built scene, with pedestrians frozen in place
/// (preferred speed 0) so that only the robot moves.
fn frozen_env(starts: Vec<Vec2>, groups: Vec<Vec<usize>>) -> Env {
    let mut cfg = EnvConfig::default();
    cfg.humans.n_humans = starts.len();
    cfg.humans.v_pref = 0.0;
    cfg.robot.visible = false;
    let mut env = Env::new(cfg, 0).unwrap();
    let scene = Scene {
        goals: starts.clone(),
        starts,
        groups,
        robot_start: Vec2::new(0.0, -4.0),
        robot_goal: Vec2::new(0.0, 4.0),
        plan: Vec::new(),
    };
    env.reset_to_scene(0, scene).unwrap();
    env
}

#[test]
fn collision_inside_a_step_is_caught() {
    // A pedestrian 0.9 m ahead: one step at 1 m/s moves the robot 0.25 m, to 0.65 m away,
    // still clear of the 0.6 m sum of radii.
    let mut env = frozen_env(vec![Vec2::new(0.0, -3.1)], vec![vec![0]]);
    let up = env.action_space().nearest(Vec2::new(0.0, 1.0));
    let step = env.step(Action::Discrete(up)).unwrap();
    assert_eq!(step.outcome, None);
    // Next step the robot would end at 0.4 m: a collision, and the reward's collision term.
    let step = env.step(Action::Discrete(up)).unwrap();
    assert_eq!(step.outcome, Some(Outcome::Collision));
    assert_eq!(step.terms.collision, -0.25);
    // Passing *through* a pedestrian within one step (both ends clear) also collides: put a
    // pedestrian 0.1 m beside the path midway, with a fast continuous action.
    let mut cfg = env.config().clone();
    cfg.robot.v_pref = 8.0;
    let mut fast = Env::new(cfg, 0).unwrap();
    let scene = Scene {
        starts: vec![Vec2::new(0.1, -3.0)],
        goals: vec![Vec2::new(0.1, -3.0)],
        groups: vec![vec![0]],
        robot_start: Vec2::new(0.0, -4.0),
        robot_goal: Vec2::new(0.0, 4.0),
        plan: Vec::new(),
    };
    fast.reset_to_scene(0, scene).unwrap();
    let step = fast.step(Action::Velocity(Vec2::new(0.0, 8.0))).unwrap();
    assert_eq!(
        step.outcome,
        Some(Outcome::Collision),
        "end point is 1 m past the pedestrian"
    );
}

#[test]
fn group_term_when_passing_between_a_pair() {
    // Two members 1.6 m apart straddle the robot's path: their hull is the segment between
    // them, which the robot's centre lies on, so d^g = 0 < d_coll.
    let mut env = frozen_env(
        vec![Vec2::new(-0.8, -3.0), Vec2::new(0.8, -3.0)],
        vec![vec![0, 1]],
    );
    env.set_recording(true);
    let up = env.action_space().nearest(Vec2::new(0.0, 1.0));
    let mut group_steps = 0;
    let mut entries = 0;
    for _ in 0..8 {
        let step = env.step(Action::Discrete(up)).unwrap();
        if step.terms.group < 0.0 {
            group_steps += 1;
            assert_eq!(step.terms.group, -0.25);
        }
        entries += env
            .record()
            .unwrap()
            .group_entries
            .iter()
            .filter(|e| **e)
            .count();
        // The members stay 0.8 m from the path: discomfort at 0.8 m counts 0 per metre.
        assert!(step.terms.discomfort <= 0.0);
    }
    // Within d_coll (0.6 m) of the segment: y in (-3.6, -2.4) for the robot's centre, which
    // moves 0.25 m per step from -4.0: ends at -3.75, -3.5, …, -2.0: steps 2..=6 are inside.
    assert_eq!(group_steps, 5, "steps with the group term");
    assert!(
        entries >= 1,
        "the group space (within 0.3 m of the segment) was entered"
    );
    // The same walk with C_group = 0 has no group term.
    let mut cfg = env.config().clone();
    cfg.reward.group = 0.0;
    let mut control = Env::new(cfg, 0).unwrap();
    control.reset_to_scene(0, env.scene().clone()).unwrap();
    for _ in 0..8 {
        assert_eq!(control.step(Action::Discrete(up)).unwrap().terms.group, 0.0);
    }
}

#[test]
fn progress_and_goal_terms_on_an_empty_path() {
    let mut env = frozen_env(vec![Vec2::new(3.0, 0.0)], vec![vec![0]]);
    let up = env.action_space().nearest(Vec2::new(0.0, 1.0));
    let mut total_progress = 0.0;
    let mut steps = 0;
    loop {
        let step = env.step(Action::Discrete(up)).unwrap();
        total_progress += step.terms.progress;
        steps += 1;
        if let Some(o) = step.outcome {
            assert_eq!(o, Outcome::Success);
            assert_eq!(step.terms.goal, 1.0);
            break;
        }
        assert_eq!(step.terms.goal, 0.0);
    }
    // From 8 m to below 0.6 m at 0.25 m per step: 30 steps, 7.5 m of progress, 0.1 per metre.
    assert_eq!(steps, 30);
    assert!((total_progress - 0.75).abs() < 1e-9, "{total_progress}");
}

#[test]
fn start_velocity_test_ignores_what_a_pedestrian_does_during_the_step() {
    // A pedestrian at rest 0.65 m ahead of the robot walks into it during the first step of
    // the paper's world: the swept test sees the collision, the authors' test (velocity at
    // the start of the step: zero) does not.
    use crowdnav::{CollisionTest, Scene, Vec2};
    let mut outcomes = Vec::new();
    for test in [CollisionTest::Swept, CollisionTest::StartVelocity] {
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 1;
        cfg.reward.collision_test = test;
        let mut env = Env::new(cfg, 0).unwrap();
        env.reset_to_scene(
            0,
            Scene {
                starts: vec![Vec2::new(0.65, -4.0)],
                goals: vec![Vec2::new(-400.0, -4.0)],
                groups: vec![vec![0]],
                robot_start: Vec2::new(0.0, -4.0),
                robot_goal: Vec2::new(0.0, 4.0),
                plan: Vec::new(),
            },
        )
        .unwrap();
        outcomes.push(env.step(Action::Discrete(0)).unwrap().outcome);
    }
    assert_eq!(outcomes, [Some(Outcome::Collision), None]);
}
