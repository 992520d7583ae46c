//! Property tests: random configurations and action sequences keep every value finite,
//! reset with the same seed gives the same scene, and observations have the declared size.

use crowdnav::{Action, Env, EnvConfig, Grouping, ScenarioKind};
use proptest::prelude::*;

fn config() -> impl Strategy<Value = EnvConfig> {
    (
        1usize..=10,
        0usize..3,
        any::<bool>(),
        any::<bool>(),
        any::<bool>(),
    )
        .prop_map(|(n, grouping, square, visible, pysocialforce)| {
            let mut cfg = EnvConfig::default();
            cfg.humans.n_humans = n;
            cfg.humans.grouping =
                [Grouping::Single, Grouping::Stochastic, Grouping::None][grouping];
            cfg.scene.kind = if square {
                ScenarioKind::SquareCrossing
            } else {
                ScenarioKind::CircleCrossing
            };
            cfg.robot.visible = visible;
            if pysocialforce {
                cfg.socialforce.profile = socialforce::Profile::PySocialForce;
            }
            cfg
        })
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(32))]

    #[test]
    fn random_actions_keep_everything_finite(cfg in config(), seed in 0u64..1000, actions in prop::collection::vec(0usize..81, 1..120)) {
        let mut env = Env::new(cfg, seed).unwrap();
        env.set_recording(true);
        let mut obs = vec![0f32; env.joint_state_len()];
        let mut mask = vec![0f32; env.config().humans.max_humans];
        for a in actions {
            let step = env.step(Action::Discrete(a)).unwrap();
            prop_assert!(step.reward.is_finite());
            env.write_joint_state(&mut obs, &mut mask);
            prop_assert!(obs.iter().all(|x| x.is_finite()));
            prop_assert_eq!(mask.iter().filter(|m| **m == 1.0).count(), env.config().humans.n_humans);
            let rec = env.record().unwrap();
            prop_assert!(rec.social_from_humans.iter().chain(&rec.social_from_robot).all(|f| f.is_finite()));
            if step.outcome.is_some() {
                break;
            }
        }
    }

    #[test]
    fn reset_is_reproducible(cfg in config(), seed in 0u64..1000, episode in 0u64..1000) {
        let mut a = Env::new(cfg.clone(), seed).unwrap();
        let mut b = Env::new(cfg, seed).unwrap();
        a.reset(episode).unwrap();
        b.step(Action::Discrete(3)).unwrap();
        b.reset(episode).unwrap();
        prop_assert_eq!(a.scene(), b.scene());
        let (mut oa, mut ob) = (vec![0f32; a.joint_state_len()], vec![0f32; b.joint_state_len()]);
        let (mut ma, mut mb) = (vec![0f32; 10], vec![0f32; 10]);
        a.write_joint_state(&mut oa, &mut ma);
        b.write_joint_state(&mut ob, &mut mb);
        prop_assert_eq!(oa, ob);
    }
}
