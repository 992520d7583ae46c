//! Demonstrations for behaviour cloning, as Social-NCE's `demonstrate.py` makes them: a
//! trained SARL expert drives, each executed velocity gets uniform noise, the expert's
//! clean velocity is the label; every frame keeps the world-frame states of the robot and
//! the pedestrians, the episode it belongs to and its discounted return.

use std::sync::Arc;

use crowdnav::{Action, Env, EnvConfig, Vec2};
use eval::ValueLookahead;
use eval::acting::lookahead::step_discount;
use eval::acting::sail::sail_state;
use policy::AttentionNet;
use rand::RngExt;
use rayon::prelude::*;

use crate::Result;

/// Frames of consecutive episodes.
#[derive(Debug, Clone, Default, PartialEq)]
pub struct Demos {
    /// Pedestrian slots per frame.
    pub max_humans: usize,
    /// `[px, py, vx, vy, gx, gy]` of the robot per frame.
    pub robot: Vec<f32>,
    /// `max_humans × [px, py, vx, vy]` per frame (zeros past the real ones).
    pub humans: Vec<f32>,
    /// Real pedestrians per frame.
    pub n_real: Vec<u32>,
    /// The expert's velocity per frame (2 values).
    pub action: Vec<f32>,
    /// Discounted return from the frame on.
    pub value: Vec<f32>,
    /// The episode of each frame (frames of one episode are consecutive).
    pub episode: Vec<u32>,
}

impl Demos {
    /// Frames held.
    pub fn len(&self) -> usize {
        self.value.len()
    }

    /// Whether it holds none.
    pub fn is_empty(&self) -> bool {
        self.value.is_empty()
    }

    /// The robot's position at frame `t`.
    pub fn robot_position(&self, t: usize) -> [f32; 2] {
        [self.robot[6 * t], self.robot[6 * t + 1]]
    }

    /// Pedestrian `j`'s position at frame `t`.
    pub fn human_position(&self, t: usize, j: usize) -> [f32; 2] {
        let at = (t * self.max_humans + j) * 4;
        [self.humans[at], self.humans[at + 1]]
    }

    /// The real pedestrians' states of frame `t`.
    pub fn human_states(&self, t: usize) -> Vec<[f32; 4]> {
        (0..self.n_real[t] as usize)
            .map(|j| {
                let at = (t * self.max_humans + j) * 4;
                [
                    self.humans[at],
                    self.humans[at + 1],
                    self.humans[at + 2],
                    self.humans[at + 3],
                ]
            })
            .collect()
    }

    /// The robot's state of frame `t`.
    pub fn robot_state(&self, t: usize) -> [f32; 6] {
        let mut r = [0f32; 6];
        r.copy_from_slice(&self.robot[6 * t..6 * t + 6]);
        r
    }

    fn append(&mut self, other: Demos) {
        self.robot.extend(other.robot);
        self.humans.extend(other.humans);
        self.n_real.extend(other.n_real);
        self.action.extend(other.action);
        self.value.extend(other.value);
        self.episode.extend(other.episode);
    }
}

/// Runs `episodes` demonstration episodes (episode e in setting e mod len, scenes from
/// `scene_seed`, noise from `seed`) with the expert acting by lookahead by
/// `rule` (its model file's); values are discounted by `value_gamma` per second.
#[allow(clippy::too_many_arguments)]
pub fn collect(
    settings: &[EnvConfig],
    scene_seed: u64,
    seed: u64,
    episodes: u64,
    expert: Arc<AttentionNet>,
    rule: &eval::LookaheadRule,
    noise: f64,
    value_gamma: f64,
    max_humans: usize,
) -> Result<Demos> {
    let flat = Arc::new(expert.flat()?);
    let templates = settings
        .iter()
        .map(|c| Env::new(c.clone(), scene_seed))
        .collect::<crowdnav::Result<Vec<_>>>()?;
    let parts: Vec<Demos> = (0..episodes)
        .into_par_iter()
        .map(|e| {
            let mut env = templates[e as usize % templates.len()].clone();
            env.reset(e)?;
            let mut actor = ValueLookahead::new(expert.clone(), flat.clone(), rule.clone());
            let mut rng = crowdnav::seed::stream_rng(seed, "snce-demo-noise", e);
            let mut d = Demos {
                max_humans,
                ..Demos::default()
            };
            let mut rewards = Vec::new();
            loop {
                let (robot, humans) = sail_state(&env);
                let v = actor.best_velocity(&env);
                let jitter = Vec2::new(
                    rng.random_range(-noise..=noise),
                    rng.random_range(-noise..=noise),
                );
                d.robot.extend_from_slice(&robot);
                let at = d.humans.len();
                d.humans.resize(at + 4 * max_humans, 0.0);
                for (j, h) in humans.iter().take(max_humans).enumerate() {
                    d.humans[at + 4 * j..at + 4 * j + 4].copy_from_slice(h);
                }
                d.n_real.push(humans.len().min(max_humans) as u32);
                d.action.extend_from_slice(&[v.x as f32, v.y as f32]);
                d.episode.push(e as u32);
                let step = env.step(Action::Velocity(v + jitter))?;
                rewards.push(step.reward);
                if step.outcome.is_some() {
                    break;
                }
            }
            let gamma_bar = step_discount(value_gamma, env.config());
            let mut acc = 0.0;
            let mut values = vec![0f32; rewards.len()];
            for (i, r) in rewards.iter().enumerate().rev() {
                acc = r + gamma_bar * acc;
                values[i] = acc as f32;
            }
            d.value = values;
            Ok(d)
        })
        .collect::<Result<_>>()?;
    let mut all = Demos {
        max_humans,
        ..Demos::default()
    };
    for p in parts {
        all.append(p);
    }
    Ok(all)
}
