//! The lookahead judges every candidate action exactly as stepping a copy of the
//! environment would.

use crowdnav::{Action, Env, EnvConfig, Grouping, Lookahead};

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
