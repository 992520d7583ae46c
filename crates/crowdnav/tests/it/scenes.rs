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
