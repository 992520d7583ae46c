//! The benchmark cases of groupnav and a small timing loop, shared by the criterion benches
//! (`cargo bench -p groupnav-benches`) and `cargo xtask bench`.
//!
//! Layer 3 (its true layer: it uses `socialforce` and `crowdnav`); nothing depends on it
//! but `xtask`.
#![warn(missing_docs)]

mod station;
pub use station::station_config;

use std::time::{Duration, Instant};

use serde::Serialize;
use socialforce::scenarios::circle_crossing;
use socialforce::{Profile, Sim, SocialForceConfig};

/// Steps run before timing starts, so that agents interact (2 s of simulated time).
pub const WARMUP_STEPS: usize = 5;

/// One simulator benchmark case: circle crossing with groups of two.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct SocialForceCase {
    /// Number of agents.
    pub n_agents: usize,
    /// With four 10 m walls around the origin.
    pub walls: bool,
    /// Which profile runs.
    pub profile: Profile,
    /// `social_force.cutoff_distance` in m (corrected profile), `None` for none.
    pub cutoff: Option<f64>,
}

/// The cut-off distance of the benchmark's cut-off cases, in m.
pub const BENCH_CUTOFF: f64 = 8.0;

impl SocialForceCase {
    /// A short name, e.g. `corrected/n200/walls`.
    pub fn name(&self) -> String {
        let profile = match (self.profile, self.cutoff) {
            (Profile::PySocialForce, _) => "pysocialforce".to_owned(),
            (Profile::Corrected, None) => "corrected".to_owned(),
            (Profile::Corrected, Some(c)) => format!("corrected-cut{c}m"),
        };
        let walls = if self.walls { "walls" } else { "open" };
        format!("{profile}/n{}/{walls}", self.n_agents)
    }

    /// The simulator of this case after the warm-up steps.
    pub fn build(&self) -> Sim {
        let scene = circle_crossing(self.n_agents, self.walls);
        let mut cfg = SocialForceConfig {
            profile: self.profile,
            ..SocialForceConfig::default()
        };
        if let Some(c) = self.cutoff {
            cfg.social_force.cutoff_distance = c;
        }
        let mut sim = Sim::new(cfg, &scene.agents, &scene.groups, &scene.obstacles)
            .expect("the benchmark scenes are valid");
        sim.step_n(WARMUP_STEPS);
        sim
    }
}

/// Agent counts of the simulator benchmark.
pub const AGENT_COUNTS: [usize; 7] = [5, 10, 20, 50, 100, 200, 1000];

/// All cases, with and without walls: the corrected profile without and with a
/// [`BENCH_CUTOFF`] cut-off, and the `pysocialforce` profile (all pairs by design, up to 200
/// agents).
pub fn socialforce_cases() -> Vec<SocialForceCase> {
    let mut cases = Vec::new();
    let variants = [
        (Profile::Corrected, None),
        (Profile::Corrected, Some(BENCH_CUTOFF)),
        (Profile::PySocialForce, None),
    ];
    for (profile, cutoff) in variants {
        for n_agents in AGENT_COUNTS {
            if profile == Profile::PySocialForce && n_agents > 200 {
                continue;
            }
            for walls in [false, true] {
                cases.push(SocialForceCase {
                    n_agents,
                    walls,
                    profile,
                    cutoff,
                });
            }
        }
    }
    cases
}

/// Times `Sim::step` on copies of `sim`: each sample clones it (untimed) and times
/// `steps_per_sample` consecutive steps; returns the time per step of each sample.
pub fn time_steps(sim: &Sim, steps_per_sample: usize, samples: usize) -> Vec<Duration> {
    (0..samples)
        .map(|_| {
            let mut s = sim.clone();
            let start = Instant::now();
            for _ in 0..steps_per_sample {
                s.step();
            }
            let elapsed = start.elapsed();
            std::hint::black_box(s.positions());
            elapsed / steps_per_sample as u32
        })
        .collect()
}

/// Median of durations (the mean of the two middle ones for an even count).
pub fn median(xs: &[Duration]) -> Duration {
    let mut v = xs.to_vec();
    v.sort_unstable();
    match v.len() {
        0 => Duration::ZERO,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2,
    }
}

/// Median of numbers (the mean of the two middle ones for an even count; NaN for none).
pub fn median_f64(xs: &[f64]) -> f64 {
    let mut v = xs.to_vec();
    v.sort_by(f64::total_cmp);
    match v.len() {
        0 => f64::NAN,
        n if n % 2 == 1 => v[n / 2],
        n => (v[n / 2 - 1] + v[n / 2]) / 2.0,
    }
}

/// A scene with walls that a benchmark case runs instead of the paper's crossing.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize)]
#[serde(rename_all = "snake_case")]
pub enum WalledScene {
    /// [`station_config`]: 80 pedestrians, 816 wall segments.
    Station,
    /// The same pedestrians with the walls taken away: what the walls cost.
    StationWithoutWalls,
    /// A scenario of the suite (`configs/scenarios/NAME.toml`): a typical scene with walls.
    Scenario(&'static str),
}

/// One environment benchmark case.
#[derive(Debug, Clone, Copy, PartialEq, Serialize)]
pub struct CrowdNavCase {
    /// A scene with walls instead of the crossing (its own pedestrians).
    pub walls: Option<WalledScene>,
    /// Pedestrians.
    pub n_humans: usize,
    /// `single` (one group) or `stochastic` grouping.
    pub grouping: crowdnav::Grouping,
    /// Environments stepped together (1: a plain `Env`).
    pub n_envs: usize,
    /// With the per-step record on (as during evaluation).
    pub record: bool,
    /// The paper's world (`EnvConfig::paper()`) instead of the default.
    pub paper: bool,
}

impl CrowdNavCase {
    /// A short name, e.g. `n10/stochastic/x16`.
    pub fn name(&self) -> String {
        match self.walls {
            Some(WalledScene::Station) => {
                return format!("station/n{}/x{}", self.n_humans, self.n_envs);
            }
            Some(WalledScene::StationWithoutWalls) => {
                return format!("station-no-walls/n{}/x{}", self.n_humans, self.n_envs);
            }
            Some(WalledScene::Scenario(name)) => return format!("{name}/x{}", self.n_envs),
            None => {}
        }
        let grouping = match self.grouping {
            crowdnav::Grouping::Single => "single",
            crowdnav::Grouping::Stochastic => "stochastic",
            crowdnav::Grouping::None => "none",
        };
        let record = if self.record { "/record" } else { "" };
        let world = if self.paper { "paper/" } else { "" };
        format!(
            "{world}n{}/{grouping}/x{}{record}",
            self.n_humans, self.n_envs
        )
    }

    /// The configuration of this case (the shipped defaults otherwise).
    pub fn config(&self) -> crowdnav::EnvConfig {
        match self.walls {
            Some(WalledScene::Station) => return station_config(),
            Some(WalledScene::StationWithoutWalls) => {
                let mut cfg = station_config();
                cfg.scene.walls.clear();
                return cfg;
            }
            Some(WalledScene::Scenario(name)) => {
                let configs = std::path::Path::new(env!("CARGO_MANIFEST_DIR")).join("../configs");
                return crowdnav::EnvConfig::from_toml_file(&crowdnav::suite::path(&configs, name))
                    .expect("the suite's files are valid (tested)");
            }
            None => {}
        }
        let mut cfg = if self.paper {
            crowdnav::EnvConfig::paper()
        } else {
            crowdnav::EnvConfig::default()
        };
        cfg.humans.n_humans = self.n_humans;
        cfg.humans.grouping = self.grouping;
        cfg
    }
}

/// The environment cases: 5 and 10 pedestrians, both groupings, alone and 16 at once, and
/// one environment with the per-step record on; in the default world, and the single
/// environments again in the paper's world.
pub fn crowdnav_cases() -> Vec<CrowdNavCase> {
    let mut cases = Vec::new();
    for n_envs in [1, 16] {
        for n_humans in [5, 10] {
            for grouping in [crowdnav::Grouping::Single, crowdnav::Grouping::Stochastic] {
                cases.push(CrowdNavCase {
                    walls: None,
                    n_humans,
                    grouping,
                    n_envs,
                    record: false,
                    paper: false,
                });
            }
        }
    }
    for n_humans in [5, 10] {
        cases.push(CrowdNavCase {
            walls: None,
            n_humans,
            grouping: crowdnav::Grouping::Stochastic,
            n_envs: 1,
            record: true,
            paper: false,
        });
    }
    for n_humans in [5, 10] {
        for grouping in [crowdnav::Grouping::Single, crowdnav::Grouping::Stochastic] {
            cases.push(CrowdNavCase {
                walls: None,
                n_humans,
                grouping,
                n_envs: 1,
                record: false,
                paper: true,
            });
        }
    }
    for scene in [
        WalledScene::Scenario("groups_in_plaza"),
        WalledScene::Scenario("group_at_doorway"),
        WalledScene::Station,
        WalledScene::StationWithoutWalls,
    ] {
        let mut case = CrowdNavCase {
            walls: Some(scene),
            n_humans: 0,
            grouping: crowdnav::Grouping::Stochastic,
            n_envs: 1,
            record: false,
            paper: false,
        };
        case.n_humans = case.config().humans.n_humans;
        cases.push(case);
    }
    cases
}

/// The action the benchmark's robot takes: the discrete action of full speed towards the
/// goal. The robot starts at (0, −4) with its goal at (0, 4), so that action never changes;
/// it is looked up once, so that the benchmark times the environment, not a policy.
pub fn bench_action(env: &crowdnav::Env) -> crowdnav::Action {
    let r = env.robot();
    let v = (r.goal - r.position).normalize_or_zero() * r.v_pref;
    crowdnav::Action::Discrete(env.action_space().nearest(v))
}

/// Times `steps` environment steps (step and observation under [`bench_action`]; reset when
/// an episode ends) and returns the time per step.
pub fn time_env_steps(env: &mut crowdnav::Env, steps: usize) -> Duration {
    let mut obs = vec![0f32; env.joint_state_len()];
    let mut mask = vec![0f32; env.config().humans.max_humans];
    let mut episode = env.episode();
    let action = bench_action(env);
    let start = Instant::now();
    for _ in 0..steps {
        let step = env.step(action).expect("valid action");
        if step.outcome.is_some() {
            episode += 1;
            env.reset(episode).expect("valid scenes");
        }
        env.write_joint_state(&mut obs, &mut mask);
    }
    let elapsed = start.elapsed();
    std::hint::black_box(&obs);
    elapsed / steps as u32
}

/// Times `rounds` steps of a vector of environments; returns the time per environment step.
pub fn time_vec_env_steps(venv: &mut crowdnav::VecEnv, rounds: usize) -> Duration {
    let blank = crowdnav::Step {
        reward: 0.0,
        terms: crowdnav::RewardTerms::default(),
        outcome: None,
    };
    let mut out = vec![blank; venv.len()];
    let actions: Vec<crowdnav::Action> = venv.envs().iter().map(bench_action).collect();
    let start = Instant::now();
    for _ in 0..rounds {
        venv.step(&actions, &mut out).expect("valid actions");
    }
    start.elapsed() / (rounds * venv.len()) as u32
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn median_of_odd_and_even() {
        let d = Duration::from_micros;
        assert_eq!(median(&[d(3), d(1), d(2)]), d(2));
        assert_eq!(
            median(&[d(4), d(1), d(2), d(3)]),
            Duration::from_nanos(2500)
        );
        assert_eq!(median_f64(&[3.0, 1.0, 2.0]), 2.0);
        assert_eq!(median_f64(&[4.0, 1.0, 2.0, 3.0]), 2.5);
        assert!(median_f64(&[]).is_nan());
    }

    #[test]
    fn env_cases_run() {
        for case in crowdnav_cases() {
            let mut env = crowdnav::Env::new(case.config(), 0).unwrap();
            assert!(time_env_steps(&mut env, 150) > Duration::ZERO);
        }
    }

    #[test]
    fn cases_build_and_step() {
        for case in socialforce_cases().into_iter().filter(|c| c.n_agents <= 20) {
            let sim = case.build();
            assert_eq!(sim.n_agents(), case.n_agents);
            assert_eq!(time_steps(&sim, 2, 2).len(), 2);
        }
    }
}
