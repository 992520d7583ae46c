//! Collecting a rollout: `n_steps` steps of every environment with the current policy,
//! stored step-major (index `t · n_envs + k` is step t of environment k), as CleanRL's
//! `ppo.py` stores its `obs`, `actions`, `logprobs`, `rewards`, `dones` and `values`.

use std::time::Instant;

use crowdnav::{Action, InputLayout, Outcome, Transition};

use crate::Result;
use crate::trainer::Trainer;
use crate::update::UpdateParts;

/// What the trainer keeps per environment beside it, to rebuild it exactly: the actions
/// taken so far in its episode, and the episode's return so far.
#[derive(Debug, Clone, Default)]
pub(crate) struct Track {
    pub(crate) actions: Vec<u8>,
    /// The return of the episode so far.
    pub(crate) ret: f64,
    /// What the last step gave the rollout.
    last: EnvStep,
}

impl Track {
    pub(crate) fn new(actions: Vec<u8>, ret: f64) -> Self {
        Self {
            actions,
            ret,
            last: EnvStep::default(),
        }
    }

    /// Records a step (the vector's hook, before an ended episode's environment is reset).
    fn record(&mut self, t: Transition<'_>, layout: &InputLayout) {
        let step = t
            .step
            .expect("the rollout's vector resets in the same step");
        self.ret += step.reward;
        let act = match t.action {
            Action::Discrete(a) => a as u8,
            Action::Velocity(_) => unreachable!("the rollout acts by index"),
        };
        let mut ended = None;
        match step.outcome {
            Some(outcome) => {
                let final_input = (outcome == Outcome::Timeout).then(|| {
                    let mut o = vec![0f32; layout.len()];
                    layout.write(t.env, &mut Default::default(), &mut o);
                    o
                });
                ended = Some(Ended {
                    outcome,
                    episode_return: self.ret,
                    final_input,
                });
                self.ret = 0.0;
                self.actions.clear();
            }
            None => self.actions.push(act),
        }
        self.last = EnvStep {
            reward: step.reward as f32,
            ended,
        };
    }
}

/// What one environment step gave the rollout.
#[derive(Debug, Clone, Default)]
struct EnvStep {
    reward: f32,
    /// Set when the episode ended at this step.
    ended: Option<Ended>,
}

/// An episode that ended.
#[derive(Debug, Clone)]
struct Ended {
    outcome: Outcome,
    episode_return: f64,
    /// The input of the final state when the episode timed out (to bootstrap from).
    final_input: Option<Vec<f32>>,
}

/// The episodes that ended during a rollout.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Episodes {
    pub(crate) count: u64,
    pub(crate) return_sum: f64,
    pub(crate) successes: u64,
    pub(crate) collisions: u64,
    pub(crate) timeouts: u64,
}

/// Where the time of an iteration went, in seconds.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub(crate) struct Timings {
    /// Stepping the environments.
    pub(crate) sim: f64,
    /// The network while rolling out (acting, bootstrapping, the values after the window).
    pub(crate) rollout: f64,
    /// The update.
    pub(crate) update: f64,
    /// The update's parts: gathering minibatches, the network's forward pass, the losses,
    /// the backward pass, clipping and Adam.
    pub(crate) update_parts: UpdateParts,
}

/// `n_steps × n_envs` transitions, step-major.
#[derive(Debug, Clone)]
pub(crate) struct Rollout {
    pub(crate) n_envs: usize,
    /// Input width of one sample (`rows × (row_features + 1)`).
    pub(crate) width: usize,
    pub(crate) obs: Vec<f32>,
    pub(crate) actions: Vec<u32>,
    pub(crate) logps: Vec<f32>,
    pub(crate) values: Vec<f32>,
    /// Rewards, with `γ · V(final state)` added where an episode timed out (a time limit
    /// is not a terminal state).
    pub(crate) rewards: Vec<f32>,
    /// The episode ended at this step (nothing is bootstrapped across it).
    pub(crate) dones: Vec<bool>,
    /// Values of the states after the window, one per environment.
    pub(crate) last_values: Vec<f32>,
    pub(crate) episodes: Episodes,
}

impl Rollout {
    /// Number of transitions.
    pub(crate) fn len(&self) -> usize {
        self.actions.len()
    }

    /// Generalised advantage estimates and returns ([`crate::gae::gae`]).
    pub(crate) fn gae(&self, gamma: f32, lambda: f32) -> (Vec<f32>, Vec<f32>) {
        let (mut advantages, mut returns) = (Vec::new(), Vec::new());
        crate::gae::gae(
            &self.rewards,
            &self.values,
            &self.dones,
            &self.last_values,
            self.n_envs,
            gamma,
            lambda,
            &mut advantages,
            &mut returns,
        );
        (advantages, returns)
    }
}

impl Trainer {
    /// The input layout of the trained network.
    pub(crate) fn layout(&self) -> InputLayout {
        eval::acting::learned::layout(&self.cfg.net)
    }

    /// Runs `n_steps` steps of every environment, sampling actions from the policy with
    /// parameters `flat`.
    pub(crate) fn collect_rollout(&mut self, flat: &[f32], time: &mut Timings) -> Result<Rollout> {
        let (n, steps) = (self.cfg.ppo.n_envs, self.cfg.ppo.n_steps);
        let layout = self.layout();
        let (w, a) = (layout.len(), self.cfg.net.n_actions);
        let gamma = self.cfg.ppo.gamma as f32;
        let mut r = Rollout {
            n_envs: n,
            width: w,
            obs: vec![0f32; steps * n * w],
            actions: vec![0u32; steps * n],
            logps: vec![0f32; steps * n],
            values: vec![0f32; steps * n],
            rewards: vec![0f32; steps * n],
            dones: vec![false; steps * n],
            last_values: Vec::new(),
            episodes: Episodes::default(),
        };
        let mut rng = crowdnav::seed::stream_rng(self.cfg.seed, "actions", self.iteration);
        for t in 0..steps {
            let now = t * n..(t + 1) * n;

            // Act.
            let start = Instant::now();
            let obs_t = &mut r.obs[t * n * w..(t + 1) * n * w];
            self.venv.write_inputs(&layout, obs_t);
            let out = self.net.forward_with(flat, obs_t, n);
            for k in 0..n {
                let (act, lp) = policy::act::sample(&out.logits[k * a..(k + 1) * a], &mut rng);
                r.actions[t * n + k] = act as u32;
                r.logps[t * n + k] = lp;
                r.values[t * n + k] = out.values[k];
            }
            time.rollout += start.elapsed().as_secs_f64();

            // Step every environment.
            let start = Instant::now();
            let actions: Vec<Action> = r.actions[now]
                .iter()
                .map(|&act| Action::Discrete(act as usize))
                .collect();
            self.venv
                .step_with(&actions, &mut self.tracks, |t, track| {
                    track.record(t, &layout)
                })?;
            time.sim += start.elapsed().as_secs_f64();

            // Record, and bootstrap the episodes that ran out of time.
            let start = Instant::now();
            let mut truncated = Vec::new();
            for (k, track) in self.tracks.iter_mut().enumerate() {
                let step = std::mem::take(&mut track.last);
                r.rewards[t * n + k] = step.reward;
                r.dones[t * n + k] = step.ended.is_some();
                let Some(ended) = step.ended else { continue };
                let e = &mut r.episodes;
                e.count += 1;
                e.return_sum += ended.episode_return;
                match ended.outcome {
                    Outcome::Success => e.successes += 1,
                    Outcome::Collision => e.collisions += 1,
                    _ => e.timeouts += 1,
                }
                if let Some(input) = ended.final_input {
                    truncated.push((k, input));
                }
            }
            if !truncated.is_empty() {
                let input: Vec<f32> = truncated.iter().flat_map(|(_, o)| o.clone()).collect();
                let out = self.net.forward_with(flat, &input, truncated.len());
                for ((k, _), v) in truncated.iter().zip(&out.values) {
                    r.rewards[t * n + k] += gamma * v;
                }
            }
            time.rollout += start.elapsed().as_secs_f64();
        }

        // The values after the window.
        let start = Instant::now();
        let mut last = vec![0f32; n * w];
        self.venv.write_inputs(&layout, &mut last);
        r.last_values = self.net.forward_with(flat, &last, n).values;
        time.rollout += start.elapsed().as_secs_f64();
        Ok(r)
    }
}
