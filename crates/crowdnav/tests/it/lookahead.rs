//! The lookahead judges every candidate action exactly as stepping a copy of the
//! environment would.

use crowdnav::{Action, Env, EnvConfig, Grouping, Lookahead, Outcome, Propagation, Vec2};

fn check_world(mut cfg: EnvConfig, grouping: Grouping, n: usize, episodes: u64) {
    cfg.humans.grouping = grouping;
    cfg.humans.n_humans = n;
    let mut env = Env::new(cfg, 3).unwrap();
    let rows = env.joint_state_len();
    let m = env.config().humans.max_humans;
    let mut look = Lookahead::default();
    let (mut want, mut want_mask) = (vec![0f32; rows], vec![0f32; m]);
    let (mut got, mut got_mask) = (vec![0f32; rows], vec![0f32; m]);
    let mut checked = 0;
    for episode in 0..episodes {
        env.reset(episode).unwrap();
        for t in 0.. {
            env.lookahead(&mut look).unwrap();
            for a in 0..env.action_space().len() {
                let mut copy = env.clone();
                let step = copy.step(Action::Discrete(a)).unwrap();
                let v = env.action_space().velocity(a).unwrap();
                let (reward, terms, outcome) = look.judge(&env, v);
                assert_eq!(
                    (reward, terms, outcome),
                    (step.reward, step.terms, step.outcome)
                );
                copy.write_joint_state(&mut want, &mut want_mask);
                look.write_joint_state(&env, v, &mut got, &mut got_mask);
                assert_eq!(
                    (&got, &got_mask),
                    (&want, &want_mask),
                    "episode {episode} step {t} action {a}"
                );
                checked += 1;
            }
            // Walk an uneven path so that collisions and discomfort occur too.
            let a = 1 + ((t * 7 + episode as usize * 3) % 80);
            if env.step(Action::Discrete(a)).unwrap().outcome.is_some() {
                break;
            }
        }
    }
    assert!(checked > 1000);
}

#[test]
fn lookahead_equals_stepping_a_copy_in_the_papers_world() {
    check_world(EnvConfig::paper(), Grouping::Single, 10, 2);
    check_world(EnvConfig::paper(), Grouping::Stochastic, 5, 2);
}

#[test]
fn lookahead_equals_stepping_a_copy_in_the_default_world() {
    let mut cfg = EnvConfig::default();
    cfg.reward.collision_test = crowdnav::CollisionTest::StartVelocity;
    check_world(cfg, Grouping::Stochastic, 10, 2);
}

/// One pedestrian walking at (0.5, 0) m/s from (−1, 0.2), the robot at the origin with its
/// goal 0.7 m up: a hand-built scene for the constant-velocity lookahead.
fn one_walker() -> Env {
    let mut cfg = EnvConfig::paper();
    cfg.humans.n_humans = 1;
    cfg.humans.grouping = Grouping::None;
    cfg.humans.dynamics = crowdnav::Dynamics::Persistent;
    let mut env = Env::new(cfg, 0).unwrap();
    let scene = crowdnav::Scene {
        starts: vec![Vec2::new(-1.0, 0.2)],
        goals: vec![Vec2::new(9.0, 0.2)],
        groups: vec![vec![0]],
        robot_start: Vec2::new(0.0, 0.0),
        robot_goal: Vec2::new(0.0, 0.7),
        plan: Vec::new(),
    };
    env.reset_to_scene(0, scene).unwrap();
    env
}

#[test]
fn constant_velocity_moves_every_pedestrian_by_its_velocity() {
    let mut cfg = EnvConfig::paper();
    cfg.humans.n_humans = 10;
    let mut env = Env::new(cfg, 5).unwrap();
    env.reset(0).unwrap();
    for _ in 0..6 {
        env.step(Action::Discrete(25)).unwrap();
    }
    let mut look = Lookahead::default();
    env.lookahead_by(Propagation::ConstantVelocity, &mut look)
        .unwrap();
    let dt = env.config().scene.time_step;
    for ((p, v), (after, v_after)) in env
        .human_positions()
        .iter()
        .zip(env.human_velocities())
        .zip(look.humans_after().iter().zip(look.velocities_after()))
    {
        assert_eq!(*after, *p + *v * dt);
        assert_eq!(v_after, v);
    }
}

#[test]
fn crowdnavs_compute_reward_on_hand_built_steps() {
    // The pedestrian walks along +x at its preferred speed s (1 m/s here): after one step
    // of 0.25 s it is at h = (−1 + s/4, 0.2), 0.73 m from the standing robot.
    let env = one_walker();
    let v = env.human_velocities()[0];
    assert_eq!(v, Vec2::new(env.config().humans.v_pref, 0.0));
    let mut look = Lookahead::default();
    env.lookahead_constant_velocity(&mut look);
    let h = look.humans_after()[0];
    assert_eq!(h, Vec2::new(-1.0, 0.2) + v * 0.25);
    // Progress and group weights are set, and must not enter CrowdNav's rule.
    let reward = crowdnav::RewardConfig {
        progress: 0.1,
        group: 0.25,
        discomfort: 0.125,
        ..crowdnav::RewardConfig::default()
    };
    let score = |v: Vec2| look.judge_crowdnav(&env, v, &reward);
    // Standing: 0.6 ≤ d < 0.8, discomfort 0.125·(0.8 − d).
    let d = h.length();
    assert!((0.6..0.8).contains(&d), "{d}");
    let (r, outcome) = score(Vec2::ZERO);
    assert_eq!(outcome, None);
    assert!((r + 0.125 * (0.8 - d)).abs() < 1e-12, "{r} at d = {d}");
    // Right at full speed: 0.97 m from the pedestrian, 0.74 m from the goal: nothing.
    assert_eq!(score(Vec2::new(1.0, 0.0)), (0.0, None));
    // Left at full speed: 0.49 m from it, a collision.
    assert_eq!(
        score(Vec2::new(-1.0, 0.0)),
        (-0.25, Some(Outcome::Collision))
    );
    // Up at full speed: 0.45 m from the goal (< d_coll) and 0.7 m from the pedestrian:
    // the goal wins over discomfort, as in CrowdNav.
    assert_eq!(score(Vec2::new(0.0, 1.0)), (1.0, Some(Outcome::Success)));
    // The same step judged with the training reward (`Env::step`'s terms) at the
    // propagated pedestrian: progress 0.1 × 0.25 m, the goal, and discomfort summed.
    let (r, terms, outcome) = look.judge_with(&env, Vec2::new(0.0, 1.0), &reward);
    let d_up = (h - Vec2::new(0.0, 0.25)).length();
    assert_eq!(outcome, Some(Outcome::Success));
    assert!((terms.progress - 0.025).abs() < 1e-12 && terms.goal == 1.0);
    assert!(
        (terms.discomfort + 0.125 * (0.8 - d_up)).abs() < 1e-12,
        "{terms:?}"
    );
    assert!((r - terms.total()).abs() < 1e-15);
}
