//! A small evaluation end to end: same scenes for every policy, same results on any thread
//! count, and tables with a row per policy and setting.

use crowdnav::EnvConfig;
use eval::{BuiltIn, Metric, Setting, SettingReport, csv, latex, markdown, run_setting};

fn run(threads: usize) -> Vec<SettingReport> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads)
        .build()
        .unwrap();
    pool.install(|| {
        let cfg = EnvConfig::default();
        Setting::PAPER
            .iter()
            .map(|&setting| {
                let runs: Vec<(String, Vec<eval::Trial>)> =
                    [BuiltIn::Straight, BuiltIn::Orca, BuiltIn::SocialForce]
                        .iter()
                        .map(|&p| {
                            (
                                p.name().to_owned(),
                                run_setting(&cfg, setting, 0, 6, p.name(), || p, &|| {}).unwrap(),
                            )
                        })
                        .collect();
                SettingReport::new(setting, &runs, "orca")
            })
            .collect()
    })
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    let (a, b) = (run(1), run(3));
    let json = |r: &Vec<SettingReport>| serde_json::to_string(r).unwrap();
    assert_eq!(json(&a), json(&b));
}

#[test]
fn every_policy_sees_the_same_scenes_and_the_tables_have_every_row() {
    let reports = run(2);
    for rep in &reports {
        let groups: Vec<&Vec<f64>> = rep
            .policies
            .iter()
            .map(|p| &p.metrics[Metric::Groups.key()].values)
            .collect();
        assert!(
            groups.windows(2).all(|w| w[0] == w[1]),
            "same scenes, same group counts"
        );
        assert_eq!(rep.reference, "orca");
        assert!(
            rep.policies
                .iter()
                .find(|p| p.policy == "orca")
                .unwrap()
                .metrics
                .values()
                .all(|m| m.p_value.is_none())
        );
        let outcomes: f64 = [Metric::Success, Metric::Collision, Metric::Timeout]
            .iter()
            .map(|m| rep.policies[0].metrics[m.key()].total)
            .sum();
        assert_eq!(
            outcomes, 6.0,
            "every trial ends by success, collision or timeout"
        );
    }
    let md = markdown(&reports);
    assert_eq!(
        md.lines().filter(|l| l.starts_with("| straight |")).count(),
        4
    );
    assert!(md.contains("Group intersections"));
    let tex = latex(&reports);
    assert!(tex.starts_with("\\begin{tabular}") && tex.trim_end().ends_with("\\end{tabular}"));
    let table = csv(&reports);
    assert_eq!(table.lines().count(), 1 + 4 * 3);
    assert!(
        table
            .lines()
            .all(|l| l.split(',').count() == table.lines().next().unwrap().split(',').count())
    );
}

#[test]
fn trials_carry_their_initial_state_for_replay() {
    for cfg in [EnvConfig::default(), EnvConfig::paper()] {
        let setting = Setting::PAPER[3];
        let trials = run_setting(
            &cfg,
            setting,
            4,
            3,
            "straight",
            || BuiltIn::Straight,
            &|| {},
        )
        .unwrap();
        for t in &trials {
            let scene = crowdnav::sample_scene(&setting.config(&cfg), 4, t.trial).unwrap();
            assert_eq!(t.human_starts, scene.starts);
            assert_eq!(t.human_start_velocities.len(), scene.starts.len());
            let json = serde_json::to_value(t).unwrap();
            assert_eq!(json["human_starts"].as_array().unwrap().len(), 10);
            assert!(json["human_start_velocities"].is_array());
        }
        // Persistent pedestrians start at their preferred speed, the authors' at rest.
        let moving = trials[0]
            .human_start_velocities
            .iter()
            .any(|v| v.length() > 0.5);
        assert_eq!(
            moving,
            cfg.humans.dynamics == crowdnav::Dynamics::Persistent
        );
    }
}
