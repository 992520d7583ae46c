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

/// The suite's files, for the parser's property test.
fn suite_texts() -> Vec<String> {
    let dir = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../../configs/scenarios");
    crowdnav::suite::names()
        .map(|n| std::fs::read_to_string(dir.join(format!("{n}.toml"))).unwrap())
        .collect()
}

/// One mutation of a scenario file: a number replaced, a line dropped or repeated, the text
/// cut short, or bytes inserted.
fn mutate(text: &str, kind: u8, at: usize, value: &str) -> String {
    let lines: Vec<&str> = text.lines().collect();
    let k = at % lines.len().max(1);
    match kind % 5 {
        0 => {
            // Replace the k-th number in the file.
            let mut out = String::new();
            let mut seen = 0;
            let mut chars = text.char_indices().peekable();
            while let Some((i, c)) = chars.next() {
                let starts = (c.is_ascii_digit() || c == '-')
                    && !text[..i].ends_with(|p: char| p.is_alphanumeric() || p == '_');
                if starts {
                    let mut end = i + c.len_utf8();
                    while let Some(&(j, d)) = chars.peek() {
                        if d.is_ascii_digit() || d == '.' || d == 'e' || d == '-' {
                            end = j + d.len_utf8();
                            chars.next();
                        } else {
                            break;
                        }
                    }
                    if seen == k {
                        out.push_str(value);
                    } else {
                        out.push_str(&text[i..end]);
                    }
                    seen += 1;
                } else {
                    out.push(c);
                }
            }
            out
        }
        1 => lines
            .iter()
            .enumerate()
            .filter(|(i, _)| *i != k)
            .map(|(_, l)| format!("{l}\n"))
            .collect(),
        2 => lines
            .iter()
            .enumerate()
            .flat_map(|(i, l)| if i == k { vec![*l, *l] } else { vec![*l] })
            .map(|l| format!("{l}\n"))
            .collect(),
        3 => text.chars().take(at % (text.len() + 1)).collect(),
        _ => {
            let cut = text
                .char_indices()
                .map(|(i, _)| i)
                .nth(at % text.chars().count().max(1))
                .unwrap_or(0);
            format!("{}{value}{}", &text[..cut], &text[cut..])
        }
    }
}

proptest! {
    #![proptest_config(ProptestConfig { cases: 96, ..ProptestConfig::default() })]

    /// Mutated and random scenario files: every one is read or rejected with an error (none
    /// panics or hangs), and one that is read builds an environment that steps finitely.
    #[test]
    fn the_scenario_parser_never_panics(
        file in 0usize..23,
        kind in any::<u8>(),
        at in any::<usize>(),
        value in prop_oneof![
            Just("nan".to_owned()), Just("inf".to_owned()), Just("-inf".to_owned()),
            Just("0".to_owned()), Just("-1".to_owned()), Just("1e9".to_owned()),
            Just("0.0001".to_owned()), Just("[".to_owned()), Just("\"x\"".to_owned()),
            "[ -~]{0,12}",
            (-50.0f64..50.0).prop_map(|v| format!("{v}")),
        ],
    ) {
        let texts = suite_texts();
        let text = mutate(&texts[file % texts.len()], kind, at, &value);
        if let Ok(cfg) = EnvConfig::from_toml_str(&text, std::path::Path::new("mutated.toml")) {
            let mut env = Env::new(cfg, 0).unwrap();
            for _ in 0..20 {
                let step = env.step(Action::Discrete(0)).unwrap();
                prop_assert!(env.human_positions().iter().all(|p| p.is_finite()));
                if step.outcome.is_some() {
                    break;
                }
            }
        }
    }
}

/// A long wall at a fine sampling resolution is refused when the file is read, naming the
/// walls and the resolution (it once asked the allocator for 160 GB inside `Env::new`).
#[test]
fn walls_too_finely_sampled_are_refused_when_read() {
    let text = "[socialforce.scene]\nresolution = 1e9\n\n[[scene.walls]]\npoints = [[0.0, 0.0], [30.0, 0.0]]\n";
    let e = EnvConfig::from_toml_str(text, std::path::Path::new("fine.toml")).unwrap_err();
    let msg = e.to_string();
    assert!(
        msg.contains("scene.walls") && msg.contains("1000000000"),
        "{msg}"
    );
}
