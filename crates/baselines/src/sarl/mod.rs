//! SARL's trainer, CrowdNav's procedure: imitation of the ORCA robot (demonstrations whose
//! states are regressed on their discounted returns), then deep V-learning (ε-greedy
//! one-step lookahead episodes, TD targets from a target network frozen when pushed, a
//! replay memory shared with the imitation data, minibatch SGD).
//!
//! Every random draw comes from a stream named by its purpose and counter
//! (`crowdnav::seed::stream_rng`), so the state between two units of work is only the
//! parameters, the optimiser, the memory and the counters: checkpoints resume exactly.

pub(crate) mod checkpoint;
pub(crate) mod config;
pub mod memory;
pub mod sgd;
mod value_fit;

use std::sync::Arc;
use std::time::Instant;

use crowdnav::{Action, Env, EnvConfig, Outcome};
use eval::ValueLookahead;
use eval::acting::lookahead::step_discount;
use policy::AttentionNet;
use rand::RngExt;
use rayon::prelude::*;

use crate::sarl::config::SarlConfig;
use crate::sarl::memory::Memory;
use crate::sarl::sgd::Sgd;
use crate::sarl::value_fit::value_step;
use crate::{Error, Result};

/// What one unit of training did.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub enum Progress {
    /// The imitation demonstrations were collected.
    Demonstrations {
        /// Episodes run.
        episodes: u64,
        /// Of which successes, collisions and timeouts (timeouts are not kept).
        successes: u64,
        /// Collisions.
        collisions: u64,
        /// Timeouts.
        timeouts: u64,
        /// Samples in the memory.
        samples: usize,
    },
    /// One imitation epoch.
    Epoch {
        /// Epochs done, this one included.
        epoch: u64,
        /// Mean minibatch loss.
        loss: f64,
    },
    /// One reinforcement episode and its updates.
    Episode(EpisodeLog),
}

/// One reinforcement episode.
#[derive(Debug, Clone, PartialEq, serde::Serialize)]
pub struct EpisodeLog {
    /// Episodes done, this one included.
    pub episode: u64,
    /// Exploration rate used.
    pub epsilon: f64,
    /// How it ended.
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: u64,
    /// Undiscounted return.
    pub ret: f64,
    /// Whether it entered the memory (successes and collisions do).
    pub stored: bool,
    /// Mean loss of the updates after it.
    pub loss: f64,
    /// Items in the memory.
    pub memory: usize,
    /// Seconds acting (lookahead and network) and updating.
    pub act_s: f64,
    /// Seconds updating.
    pub update_s: f64,
}

/// The trainer's state.
pub struct SarlTrainer {
    pub(crate) cfg: SarlConfig,
    pub(crate) settings: Vec<EnvConfig>,
    il_envs: Vec<Env>,
    rl_envs: Vec<Env>,
    pub(crate) net: AttentionNet,
    pub(crate) flat: Vec<f32>,
    pub(crate) target: Vec<f32>,
    pub(crate) sgd: Sgd,
    pub(crate) memory: Memory,
    pub(crate) il_collected: bool,
    pub(crate) il_epochs: u64,
    pub(crate) rl_episodes: u64,
    inputs: Vec<f32>,
    targets: Vec<f32>,
}

/// One finished episode: the network input before each step, and each step's reward.
struct Trace {
    inputs: Vec<f32>,
    rewards: Vec<f64>,
    outcome: Outcome,
}

impl SarlTrainer {
    /// One SGD step of the value network on the memory's items `batch` at rate `lr`; the
    /// batch's loss (`at` names the unit in a non-finite error).
    fn fit_batch(&mut self, batch: &[usize], lr: f64, at: &dyn Fn() -> String) -> Result<f64> {
        self.memory
            .gather(batch, &mut self.inputs, &mut self.targets);
        value_step(
            &self.net,
            &mut self.flat,
            &mut self.sgd,
            &self.inputs,
            &self.targets,
            lr,
            at,
        )
    }

    /// A fresh run in world `base` (the env config the config's `world.env_config` names).
    pub fn new(cfg: SarlConfig, base: &EnvConfig) -> Result<Self> {
        cfg.validate(std::path::Path::new("(config)"))?;
        let settings = cfg.setting_configs(base)?;
        let il_seed = crowdnav::seed::sub_seed(cfg.seed, "sarl-il-scenes", 0);
        let rl_seed = crowdnav::seed::sub_seed(cfg.seed, "sarl-rl-scenes", 0);
        let envs = |seed| {
            settings
                .iter()
                .map(|c| Env::new(c.clone(), seed))
                .collect::<crowdnav::Result<Vec<_>>>()
        };
        let (il_envs, rl_envs) = (envs(il_seed)?, envs(rl_seed)?);
        let net = AttentionNet::new(
            cfg.net.clone(),
            crowdnav::seed::sub_seed(cfg.seed, "sarl-init", 0),
        )?;
        let flat = net.flat()?;
        let width = cfg.net.max_humans * cfg.net.input_width();
        Ok(Self {
            sgd: Sgd::new(flat.len(), cfg.il.momentum),
            target: flat.clone(),
            memory: Memory::new(cfg.rl.capacity, width),
            il_collected: false,
            il_epochs: 0,
            rl_episodes: 0,
            inputs: Vec::new(),
            targets: Vec::new(),
            cfg,
            settings,
            il_envs,
            rl_envs,
            net,
            flat,
        })
    }

    /// The config.
    pub fn config(&self) -> &SarlConfig {
        &self.cfg
    }

    /// The network with the current parameters.
    pub fn network(&self) -> &AttentionNet {
        &self.net
    }

    /// Reinforcement episodes done.
    pub fn episodes(&self) -> u64 {
        self.rl_episodes
    }

    /// Imitation epochs done.
    pub fn epochs(&self) -> u64 {
        self.il_epochs
    }

    /// Units of work done so far and in all (collection, epochs, episodes): for progress.
    pub fn units(&self) -> (u64, u64) {
        (
            self.il_collected as u64 + self.il_epochs + self.rl_episodes,
            1 + self.cfg.il.epochs + self.cfg.rl.episodes,
        )
    }

    /// Whether every phase is done.
    pub fn finished(&self) -> bool {
        self.il_collected
            && self.il_epochs >= self.cfg.il.epochs
            && self.rl_episodes >= self.cfg.rl.episodes
    }

    /// Whether the imitation phase is done.
    pub fn imitation_done(&self) -> bool {
        self.il_collected && self.il_epochs >= self.cfg.il.epochs
    }

    /// The rule its model acts by ([`SarlConfig::lookahead_rule`]), with the training
    /// world's action space recorded: the model acts over the candidates it learned over in
    /// any world.
    pub fn rule(&self) -> eval::LookaheadRule {
        let mut rule = self.cfg.lookahead_rule();
        rule.actions = Some(self.settings[0].actions.clone());
        rule
    }

    fn gamma_bar(&self) -> f64 {
        step_discount(self.cfg.rl.gamma, &self.settings[0])
    }

    /// ε of reinforcement episode `e`: linear from `epsilon_start` to `epsilon_end` over
    /// `epsilon_decay` episodes, then constant.
    pub fn epsilon(&self, e: u64) -> f64 {
        let rl = &self.cfg.rl;
        if e < rl.epsilon_decay {
            rl.epsilon_start
                + (rl.epsilon_end - rl.epsilon_start) * e as f64 / rl.epsilon_decay as f64
        } else {
            rl.epsilon_end
        }
    }

    /// Does the next unit of work: the demonstrations, one imitation epoch or one
    /// reinforcement episode with its updates.
    pub fn advance(&mut self) -> Result<Progress> {
        if !self.il_collected {
            return self.collect_demonstrations();
        }
        if self.il_epochs < self.cfg.il.epochs {
            return self.imitation_epoch();
        }
        if self.rl_episodes < self.cfg.rl.episodes {
            return self.reinforce_episode().map(Progress::Episode);
        }
        Err(Error::Config {
            path: "(run)".into(),
            message: "training is already finished".into(),
        })
    }

    fn collect_demonstrations(&mut self) -> Result<Progress> {
        let n = self.cfg.il.episodes;
        let envs = &self.il_envs;
        let net = &self.cfg.net;
        let traces: Vec<Trace> = (0..n)
            .into_par_iter()
            .map(|e| {
                let mut env = envs[e as usize % envs.len()].clone();
                env.reset(e)?;
                run_episode(&mut env, net, crowdnav::policies::orca)
            })
            .collect::<Result<_>>()?;
        let gamma_bar = self.gamma_bar();
        let (mut s, mut c, mut t) = (0, 0, 0);
        let width = self.memory.width;
        for trace in &traces {
            match trace.outcome {
                Outcome::Success => s += 1,
                Outcome::Collision => c += 1,
                _ => {
                    t += 1;
                    continue;
                }
            }
            // value_i = Σ_{t ≥ i} γ̄^(t − i) r_t.
            let mut values = vec![0.0; trace.rewards.len()];
            let mut acc = 0.0;
            for (i, r) in trace.rewards.iter().enumerate().rev() {
                acc = r + gamma_bar * acc;
                values[i] = acc;
            }
            for (i, v) in values.iter().enumerate() {
                self.memory
                    .push(&trace.inputs[i * width..(i + 1) * width], *v as f32);
            }
        }
        self.il_collected = true;
        Ok(Progress::Demonstrations {
            episodes: n,
            successes: s,
            collisions: c,
            timeouts: t,
            samples: self.memory.len(),
        })
    }

    fn imitation_epoch(&mut self) -> Result<Progress> {
        let epoch = self.il_epochs;
        let mut order: Vec<usize> = (0..self.memory.len()).collect();
        let mut rng = crowdnav::seed::stream_rng(self.cfg.seed, "sarl-il-epoch", epoch);
        rand::seq::SliceRandom::shuffle(order.as_mut_slice(), &mut rng);
        let (mut sum, mut k) = (0.0, 0);
        for batch in order.chunks(self.cfg.il.batch_size) {
            let lr = self.cfg.il.learning_rate;
            sum += self.fit_batch(batch, lr, &|| format!("imitation epoch {}", epoch + 1))?;
            k += 1;
        }
        self.il_epochs += 1;
        if self.il_epochs == self.cfg.il.epochs {
            // CrowdNav: the target network starts as the imitation model, and the
            // reinforcement phase gets a fresh optimiser.
            self.target.clone_from(&self.flat);
            self.sgd = Sgd::new(self.flat.len(), self.cfg.rl.momentum);
        }
        Ok(Progress::Epoch {
            epoch: self.il_epochs,
            loss: if k > 0 { sum / k as f64 } else { f64::NAN },
        })
    }

    fn reinforce_episode(&mut self) -> Result<EpisodeLog> {
        let e = self.rl_episodes;
        let eps = self.epsilon(e);
        let started = Instant::now();
        let mut env = self.rl_envs[e as usize % self.rl_envs.len()].clone();
        env.reset(e)?;
        let mut actor = ValueLookahead::new(
            Arc::new(self.net.clone()),
            Arc::new(self.flat.clone()),
            self.rule(),
        );
        let mut rng = crowdnav::seed::stream_rng(self.cfg.seed, "sarl-explore", e);
        let n_actions = env.action_space().len();
        let trace = run_episode(&mut env, &self.cfg.net, |env| {
            if rng.random::<f64>() < eps {
                Action::Discrete(rng.random_range(0..n_actions))
            } else {
                Action::Discrete(actor.best_action(env))
            }
        })?;
        let act_s = started.elapsed().as_secs_f64();
        let stored = matches!(trace.outcome, Outcome::Success | Outcome::Collision);
        if stored {
            self.push_td_targets(&trace);
        }
        let updating = Instant::now();
        let mut rng = crowdnav::seed::stream_rng(self.cfg.seed, "sarl-batches", e);
        let (mut sum, mut k) = (0.0, 0);
        let batch = self.cfg.rl.batch_size;
        if self.memory.len() >= batch {
            for _ in 0..self.cfg.rl.train_batches {
                let idx = rand::seq::index::sample(&mut rng, self.memory.len(), batch).into_vec();
                let lr = self.cfg.rl.learning_rate;
                sum += self.fit_batch(&idx, lr, &|| format!("episode {}", e + 1))?;
                k += 1;
            }
        }
        self.rl_episodes += 1;
        if self.rl_episodes.is_multiple_of(self.cfg.rl.target_update) {
            self.target.clone_from(&self.flat);
        }
        Ok(EpisodeLog {
            episode: self.rl_episodes,
            epsilon: eps,
            outcome: trace.outcome,
            steps: trace.rewards.len() as u64,
            ret: trace.rewards.iter().sum(),
            stored,
            loss: if k > 0 { sum / k as f64 } else { f64::NAN },
            memory: self.memory.len(),
            act_s,
            update_s: updating.elapsed().as_secs_f64(),
        })
    }

    /// CrowdNav's targets, fixed when pushed: `r` for the last step, otherwise
    /// `r + γ̄·V_target(s')`.
    fn push_td_targets(&mut self, trace: &Trace) {
        let width = self.memory.width;
        let t = trace.rewards.len();
        let gamma_bar = self.gamma_bar();
        let next = if t > 1 {
            self.net
                .forward_with(&self.target, &trace.inputs[width..t * width], t - 1)
                .values
        } else {
            Vec::new()
        };
        for (i, r) in trace.rewards.iter().enumerate() {
            let mut y = *r;
            if let Some(v) = next.get(i) {
                y += gamma_bar * *v as f64;
            }
            self.memory
                .push(&trace.inputs[i * width..(i + 1) * width], y as f32);
        }
    }

    /// Greedy evaluation on `log.eval_seed`: per setting (successes, collisions, group
    /// intersections).
    pub fn evaluate(&self) -> Result<Vec<eval::ValidationRow>> {
        let net = Arc::new(self.net.clone());
        let flat = Arc::new(self.flat.clone());
        let rule = self.rule();
        Ok(eval::validate(
            &self.settings,
            self.cfg.log.eval_seed,
            self.cfg.log.eval_trials,
            &self.cfg.name,
            || ValueLookahead::new(net.clone(), flat.clone(), rule.clone()),
        )?)
    }

    /// The metadata a SARL model file carries: how it acts (the lookahead rule: γ, the
    /// propagation, the bootstrapping and its training reward) and what trained it.
    pub fn model_extra(&self) -> serde_json::Value {
        serde_json::json!({
            "acting": self.rule().to_metadata(),
            "train_config": self.cfg,
            "imitation_epochs": self.il_epochs,
            "episode": self.rl_episodes,
        })
    }

    /// Writes the current network as a model file named by the config; `extra` is merged
    /// into [`SarlTrainer::model_extra`].
    pub fn save_model(&self, path: &std::path::Path, extra: serde_json::Value) -> Result<()> {
        let mut meta = self.model_extra();
        if let (Some(m), serde_json::Value::Object(e)) = (meta.as_object_mut(), extra) {
            m.extend(e);
        }
        policy::file::save(&self.net, &self.cfg.name, meta, path)?;
        Ok(())
    }
}

/// Runs one episode to its end under `act`, recording the network input before each step.
fn run_episode(
    env: &mut Env,
    net: &policy::NetConfig,
    mut act: impl FnMut(&Env) -> Action,
) -> Result<Trace> {
    let width = net.max_humans * net.input_width();
    let mut trace = Trace {
        inputs: Vec::new(),
        rewards: Vec::new(),
        outcome: Outcome::Timeout,
    };
    let mut scratch = crowdnav::InputScratch::default();
    loop {
        let at = trace.inputs.len();
        trace.inputs.resize(at + width, 0.0);
        crowdnav::InputLayout::rotated_rows(net.max_humans).write(
            env,
            &mut scratch,
            &mut trace.inputs[at..],
        );
        let step = env.step(act(env))?;
        trace.rewards.push(step.reward);
        if let Some(outcome) = step.outcome {
            trace.outcome = outcome;
            return Ok(trace);
        }
    }
}
