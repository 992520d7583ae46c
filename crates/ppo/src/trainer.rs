//! The PPO loop: rollouts of `n_envs` windows of `n_steps` on the crowdnav environments,
//! GAE, and `epochs` passes of clipped-surrogate minibatch updates through the network's
//! candle op; checkpoints that resume bit-identically.

use std::path::Path;
use std::time::Instant;

use crowdnav::{Autoreset, Env, EnvConfig, VecEnv};
use policy::AttentionNet;

use crate::adam::Adam;
use crate::config::TrainConfig;
use crate::rollout::{Episodes, Timings, Track};
use crate::update::{UpdateParts, UpdateStats};
use crate::{Error, Result};

/// What one iteration did.
#[derive(Debug, Clone, Default, PartialEq, serde::Serialize)]
pub struct IterationLog {
    /// Iterations done, this one included.
    pub iteration: u64,
    /// Environment steps so far.
    pub env_steps: u64,
    /// Learning rate used.
    pub learning_rate: f64,
    /// Clip ε used.
    pub clip: f64,
    /// Episodes that ended in this iteration.
    pub episodes: u64,
    /// Their mean undiscounted return (NaN if none).
    pub mean_return: f64,
    /// Share of those episodes that reached the goal.
    pub success_rate: f64,
    /// Share of those episodes that ended in a collision.
    pub collision_rate: f64,
    /// Share of those episodes that ran out of time.
    pub timeout_rate: f64,
    /// The update's statistics, each the mean over the minibatches.
    pub update: UpdateStats,
    /// Seconds in the environments.
    pub sim_s: f64,
    /// Seconds in the network while rolling out.
    pub rollout_s: f64,
    /// Seconds in the update.
    pub update_s: f64,
    /// The update's seconds by part.
    pub update_parts: UpdateParts,
}

impl IterationLog {
    fn new(
        t: &Trainer,
        learning_rate: f64,
        clip: f64,
        e: &Episodes,
        u: &UpdateStats,
        time: &Timings,
    ) -> Self {
        let share = |k: u64| k as f64 / e.count.max(1) as f64;
        Self {
            iteration: t.iteration,
            env_steps: t.env_steps,
            learning_rate,
            clip,
            episodes: e.count,
            mean_return: if e.count > 0 {
                e.return_sum / e.count as f64
            } else {
                f64::NAN
            },
            success_rate: share(e.successes),
            collision_rate: share(e.collisions),
            timeout_rate: share(e.timeouts),
            update: *u,
            sim_s: time.sim,
            rollout_s: time.rollout,
            update_s: time.update,
            update_parts: time.update_parts,
        }
    }
}

/// The trainer's state.
pub struct Trainer {
    pub(crate) cfg: TrainConfig,
    pub(crate) env_cfgs: Vec<EnvConfig>,
    pub(crate) scene_seed: u64,
    /// The training environments (environment k runs setting k mod the settings' count).
    pub(crate) venv: VecEnv,
    /// Per environment, what rebuilds it (its episode's actions) and its return so far.
    pub(crate) tracks: Vec<Track>,
    /// The network, and the one place its parameters live.
    pub(crate) net: AttentionNet,
    pub(crate) adam: Adam,
    pub(crate) iteration: u64,
    pub(crate) env_steps: u64,
}

impl std::fmt::Debug for Trainer {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.debug_struct("Trainer")
            .field("name", &self.cfg.name)
            .field("iteration", &self.iteration)
            .finish()
    }
}

/// The environment configs of a run: `base` with the run's reward terms, one per setting,
/// then each of `world.scenarios` with the same reward terms.
pub fn setting_configs(cfg: &TrainConfig, base: &EnvConfig) -> Result<Vec<EnvConfig>> {
    let with_reward = |c: &EnvConfig| {
        let mut c = c.clone();
        c.reward.group = cfg.world.group_reward;
        if let Some(d) = cfg.world.group_distance {
            c.reward.d_group = d;
        }
        if let Some(x) = cfg.world.collision_reward {
            c.reward.collision = x;
        }
        c
    };
    let mut out = trainer::setting_configs(&cfg.world.settings, &cfg.net, &with_reward(base))?;
    let world = &cfg.world;
    if world.scenario_configs.len() != world.scenarios.len() {
        return Err(Error::Config {
            path: "world.scenarios".into(),
            message: format!(
                "{} scenarios named, {} read (the trainer's caller reads their files)",
                world.scenarios.len(),
                world.scenario_configs.len()
            ),
        });
    }
    for (name, c) in world.scenarios.iter().zip(&world.scenario_configs) {
        let c = with_reward(c);
        trainer::scenario_fits(name, &cfg.net, &c)?;
        out.push(c);
    }
    Ok(out)
}

impl Trainer {
    /// A fresh run of `cfg` in the world `base` (the env config the run names).
    pub fn new(cfg: TrainConfig, base: &EnvConfig) -> Result<Self> {
        let settings = setting_configs(&cfg, base)?;
        let n = cfg.ppo.n_envs;
        let env_cfgs: Vec<EnvConfig> = (0..n)
            .map(|k| settings[cfg.world.entry_of_env(k)].clone())
            .collect();
        // Training scenes come from their own stream: never the evaluation's scenes.
        let scene_seed = crowdnav::seed::sub_seed(cfg.seed, "train-scenes", 0);
        let envs = env_cfgs
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let mut env = Env::new(c.clone(), scene_seed)?;
                env.reset(k as u64)?;
                Ok(env)
            })
            .collect::<Result<Vec<_>>>()?;
        let venv = VecEnv::from_envs(envs, n as u64, Autoreset::SameStep);
        let tracks = vec![Track::default(); n];
        let net = AttentionNet::new(
            cfg.net.clone(),
            crowdnav::seed::sub_seed(cfg.seed, "weights", 0),
        )?;
        let adam = Adam::new(
            net.layout().size,
            cfg.ppo.adam_beta1,
            cfg.ppo.adam_beta2,
            cfg.ppo.adam_eps,
        );
        Ok(Self {
            cfg,
            env_cfgs,
            scene_seed,
            venv,
            tracks,
            net,
            adam,
            iteration: 0,
            env_steps: 0,
        })
    }

    /// The run's config.
    pub fn config(&self) -> &TrainConfig {
        &self.cfg
    }

    /// Iterations done.
    pub fn iteration(&self) -> u64 {
        self.iteration
    }

    /// Whether every iteration of the config is done.
    pub fn finished(&self) -> bool {
        self.iteration >= self.cfg.iterations
    }

    /// The network (its parameters are the current ones).
    pub fn network(&self) -> &AttentionNet {
        &self.net
    }

    /// The current parameters (a copy).
    ///
    /// # Panics
    /// Never: the parameters are a CPU `f32` vector, which always reads out.
    pub fn flat(&self) -> Vec<f32> {
        self.net
            .flat()
            .expect("the parameters are a CPU f32 vector")
    }

    /// The fraction of training left at the start of the next iteration (1 → 1/iterations).
    fn remaining(&self) -> f64 {
        1.0 - self.iteration as f64 / self.cfg.iterations as f64
    }

    /// Runs one PPO iteration: a rollout, GAE, the update.
    pub fn iterate(&mut self) -> Result<IterationLog> {
        let p = self.cfg.ppo.clone();
        let mut time = Timings::default();
        let flat = self.net.flat()?;

        // Rollout.
        let rollout = self.collect_rollout(&flat, &mut time)?;
        self.env_steps += rollout.len() as u64;

        // GAE.
        let start = Instant::now();
        let (advantages, returns) = rollout.gae(p.gamma as f32, p.gae_lambda as f32);
        time.rollout += start.elapsed().as_secs_f64();

        // Update, with the learning rate and clip annealed linearly to 0 if asked.
        let start = Instant::now();
        let frac = self.remaining();
        let lr = p.learning_rate * if p.anneal_lr { frac } else { 1.0 };
        let clip = p.clip * if p.anneal_clip { frac } else { 1.0 };
        let stats = self.update(
            &rollout,
            &advantages,
            &returns,
            lr,
            clip,
            &mut time.update_parts,
        )?;
        time.update = start.elapsed().as_secs_f64();

        self.iteration += 1;
        Ok(IterationLog::new(
            self,
            lr,
            clip,
            &rollout.episodes,
            &stats,
            &time,
        ))
    }

    /// Evaluates the current network greedily over `log.eval_trials` trials of each of the
    /// run's settings (seed `log.eval_seed`): per setting (name, successes, collisions,
    /// group intersections).
    pub fn evaluate(&self) -> Result<Vec<eval::ValidationRow>> {
        let net = std::sync::Arc::new(self.net.clone());
        let flat = std::sync::Arc::new(self.net.flat()?);
        Ok(eval::validate(
            &self.env_cfgs,
            self.cfg.log.eval_seed,
            self.cfg.log.eval_trials,
            &self.cfg.name,
            || eval::Learned::with_flat(net.clone(), flat.clone()),
        )?)
    }

    /// Writes the current parameters as a model file named by the config.
    pub fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()> {
        let observation = self.layout().name();
        policy::file::save_reading(&self.net, &self.cfg.name, &observation, extra, path)?;
        Ok(())
    }
}
