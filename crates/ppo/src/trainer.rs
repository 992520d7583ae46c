//! The PPO loop: rollouts of `n_envs` windows of `n_steps` on the crowdnav environments,
//! GAE, and `epochs` passes of clipped-surrogate minibatch updates through the network's
//! candle op; checkpoints that resume bit-identically.

use std::path::Path;
use std::time::Instant;

use candle_core::{Device, Tensor};
use crowdnav::{Action, Env, EnvConfig, Outcome};
use policy::Network;
use rand::seq::SliceRandom;
use rayon::prelude::*;

use crate::adam::Adam;
use crate::config::{TrainConfig, parse_setting};
use crate::gae::gae;
use crate::{Error, Result};

/// One environment and what is needed to rebuild it exactly: its episode and the actions
/// taken so far in it.
#[derive(Debug, Clone)]
pub(crate) struct Slot {
    pub(crate) env: Env,
    pub(crate) actions: Vec<u8>,
    ret: f64,
}

/// One environment step of a rollout: reward, outcome, the final input when the episode
/// timed out (for bootstrapping), and the finished episode's return.
type StepResult = (f32, Option<Outcome>, Option<Vec<f32>>, f64);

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
    /// Mean clipped-surrogate loss over the minibatches.
    pub policy_loss: f64,
    /// Mean value loss.
    pub value_loss: f64,
    /// Mean entropy of the policy.
    pub entropy: f64,
    /// Mean approximate KL divergence between the rollout policy and the updated one.
    pub approx_kl: f64,
    /// Share of samples whose ratio was clipped.
    pub clip_fraction: f64,
    /// Mean global gradient norm before clipping.
    pub grad_norm: f64,
    /// Seconds in the environments.
    pub sim_s: f64,
    /// Seconds in the network while rolling out.
    pub rollout_s: f64,
    /// Seconds in the update.
    pub update_s: f64,
}

/// The trainer's state.
pub struct Trainer {
    pub(crate) cfg: TrainConfig,
    pub(crate) env_cfgs: Vec<EnvConfig>,
    pub(crate) scene_seed: u64,
    pub(crate) slots: Vec<Slot>,
    pub(crate) net: Network,
    pub(crate) flat: Vec<f32>,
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

impl Slot {
    pub(crate) fn rebuilt(env: Env, actions: Vec<u8>, ret: f64) -> Self {
        Self { env, actions, ret }
    }
}

/// The environment configs of a run: `base` with the run's C_group, one per setting.
pub fn setting_configs(cfg: &TrainConfig, base: &EnvConfig) -> Result<Vec<EnvConfig>> {
    let mut base = base.clone();
    base.reward.group = cfg.world.group_reward;
    if let Some(d) = cfg.world.group_distance {
        base.reward.d_group = d;
    }
    base.humans.max_humans = cfg.net.max_humans;
    cfg.world
        .settings
        .iter()
        .map(|s| {
            let setting = parse_setting(s).map_err(|why| Error::Config {
                path: "world.settings".into(),
                message: why,
            })?;
            let c = setting.config(&base);
            if c.humans.max_humans != cfg.net.max_humans {
                return Err(Error::Config {
                    path: "net.max_humans".into(),
                    message: format!(
                        "= {} rows, but setting {s} has {} pedestrians",
                        cfg.net.max_humans, setting.n_humans
                    ),
                });
            }
            c.validate()?;
            eval::learned::check_fits(&cfg.net, &c).map_err(|why| Error::Config {
                path: "net".into(),
                message: why,
            })?;
            Ok(c)
        })
        .collect()
}

impl Trainer {
    /// A fresh run of `cfg` in the world `base` (the env config the run names).
    pub fn new(cfg: TrainConfig, base: &EnvConfig) -> Result<Self> {
        let settings = setting_configs(&cfg, base)?;
        let n = cfg.ppo.n_envs;
        let env_cfgs: Vec<EnvConfig> = (0..n)
            .map(|k| settings[k % settings.len()].clone())
            .collect();
        // Training scenes come from their own stream: never the evaluation's scenes.
        let scene_seed = crowdnav::seed::sub_seed(cfg.seed, "train-scenes", 0);
        let slots = env_cfgs
            .iter()
            .enumerate()
            .map(|(k, c)| {
                let mut env = Env::new(c.clone(), scene_seed)?;
                env.reset(k as u64)?;
                Ok(Slot {
                    env,
                    actions: Vec::new(),
                    ret: 0.0,
                })
            })
            .collect::<Result<Vec<_>>>()?;
        let net = Network::new(
            cfg.net.clone(),
            crowdnav::seed::sub_seed(cfg.seed, "weights", 0),
        )?;
        let flat = net.flat()?;
        let adam = Adam::new(
            flat.len(),
            cfg.ppo.adam_beta1,
            cfg.ppo.adam_beta2,
            cfg.ppo.adam_eps,
        );
        Ok(Self {
            cfg,
            env_cfgs,
            scene_seed,
            slots,
            net,
            flat,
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
    pub fn network(&self) -> &Network {
        &self.net
    }

    /// The current parameters.
    pub fn flat(&self) -> &[f32] {
        &self.flat
    }

    /// The fraction of training left at the start of the next iteration (1 → 1/iterations).
    fn remaining(&self) -> f64 {
        1.0 - self.iteration as f64 / self.cfg.iterations as f64
    }

    fn write_inputs(&self, out: &mut [f32]) {
        let w = self.cfg.net.max_humans * self.cfg.net.input_width();
        out.par_chunks_mut(w)
            .zip(self.slots.par_iter())
            .for_each_init(Vec::new, |scratch, (o, slot)| {
                eval::learned::write_input(&slot.env, &self.cfg.net, scratch, o);
            });
    }

    /// Runs one PPO iteration.
    pub fn iterate(&mut self) -> Result<IterationLog> {
        let p = self.cfg.ppo.clone();
        let (n, steps) = (p.n_envs, p.n_steps);
        let net_cfg = self.cfg.net.clone();
        let w = net_cfg.max_humans * net_cfg.input_width();
        let a = net_cfg.n_actions;
        let gamma = p.gamma as f32;
        let mut log = IterationLog::default();
        let (mut sim_s, mut net_s) = (0.0, 0.0);
        let mut obs = vec![0f32; steps * n * w];
        let mut actions = vec![0u32; steps * n];
        let mut logps = vec![0f32; steps * n];
        let mut values = vec![0f32; steps * n];
        let mut rewards = vec![0f32; steps * n];
        let mut dones = vec![false; steps * n];
        let mut rng = crowdnav::seed::stream_rng(self.cfg.seed, "actions", self.iteration);
        let (mut returns_sum, mut outcomes) = (0.0, [0u64; 3]);
        for t in 0..steps {
            let start = Instant::now();
            let obs_t = &mut obs[t * n * w..(t + 1) * n * w];
            self.write_inputs(obs_t);
            let out = self.net.forward_with(&self.flat, obs_t, n);
            for k in 0..n {
                let (act, lp) = policy::act::sample(&out.logits[k * a..(k + 1) * a], &mut rng);
                actions[t * n + k] = act as u32;
                logps[t * n + k] = lp;
                values[t * n + k] = out.values[k];
            }
            net_s += start.elapsed().as_secs_f64();
            let start = Instant::now();
            let n_envs = n as u64;
            let cfg_net = &net_cfg;
            let acts = &actions[t * n..(t + 1) * n];
            let results: Vec<StepResult> = self
                .slots
                .par_iter_mut()
                .zip(acts.par_iter())
                .map(|(slot, &act)| -> Result<_> {
                    let step = slot.env.step(Action::Discrete(act as usize))?;
                    slot.ret += step.reward;
                    let mut final_input = None;
                    let mut ret = 0.0;
                    if let Some(outcome) = step.outcome {
                        if outcome == Outcome::Timeout {
                            let mut o = vec![0f32; w];
                            eval::learned::write_input(&slot.env, cfg_net, &mut Vec::new(), &mut o);
                            final_input = Some(o);
                        }
                        ret = slot.ret;
                        slot.ret = 0.0;
                        slot.actions.clear();
                        let next = slot.env.episode() + n_envs;
                        slot.env.reset(next)?;
                    } else {
                        slot.actions.push(act as u8);
                    }
                    Ok((step.reward as f32, step.outcome, final_input, ret))
                })
                .collect::<Result<Vec<_>>>()?;
            sim_s += start.elapsed().as_secs_f64();
            let start = Instant::now();
            let mut truncated = Vec::new();
            for (k, (r, outcome, final_input, ret)) in results.into_iter().enumerate() {
                rewards[t * n + k] = r;
                dones[t * n + k] = outcome.is_some();
                if let Some(o) = outcome {
                    log.episodes += 1;
                    returns_sum += ret;
                    match o {
                        Outcome::Success => outcomes[0] += 1,
                        Outcome::Collision => outcomes[1] += 1,
                        _ => outcomes[2] += 1,
                    }
                }
                if let Some(fi) = final_input {
                    truncated.push((k, fi));
                }
            }
            // A time limit is not a terminal state: bootstrap from the final state's value.
            if !truncated.is_empty() {
                let input: Vec<f32> = truncated
                    .iter()
                    .flat_map(|(_, o)| o.iter().copied())
                    .collect();
                let out = self.net.forward_with(&self.flat, &input, truncated.len());
                for ((k, _), v) in truncated.iter().zip(&out.values) {
                    rewards[t * n + k] += gamma * v;
                }
            }
            net_s += start.elapsed().as_secs_f64();
        }
        let start = Instant::now();
        let mut last = vec![0f32; n * w];
        self.write_inputs(&mut last);
        let last_values = self.net.forward_with(&self.flat, &last, n).values;
        let (mut adv, mut rets) = (Vec::new(), Vec::new());
        gae(
            &rewards,
            &values,
            &dones,
            &last_values,
            n,
            gamma,
            p.gae_lambda as f32,
            &mut adv,
            &mut rets,
        );
        net_s += start.elapsed().as_secs_f64();
        self.env_steps += (n * steps) as u64;

        // The update.
        let start = Instant::now();
        let frac = self.remaining();
        let lr = if p.anneal_lr {
            p.learning_rate * frac
        } else {
            p.learning_rate
        };
        let clip = if p.anneal_clip { p.clip * frac } else { p.clip };
        let batch = n * steps;
        let mut order: Vec<usize> = (0..batch).collect();
        let mut shuffle = crowdnav::seed::stream_rng(self.cfg.seed, "minibatches", self.iteration);
        let mut stats = [0f64; 6];
        let mut updates = 0usize;
        for _ in 0..p.epochs {
            order.shuffle(&mut shuffle);
            for mb in order.chunks(p.minibatch_size) {
                let s =
                    self.minibatch(mb, &obs, &actions, &logps, &values, &adv, &rets, lr, clip)?;
                stats.iter_mut().zip(s).for_each(|(a, b)| *a += b);
                updates += 1;
            }
        }
        let k = updates.max(1) as f64;
        self.iteration += 1;
        log.iteration = self.iteration;
        log.env_steps = self.env_steps;
        log.learning_rate = lr;
        log.clip = clip;
        let eps = log.episodes.max(1) as f64;
        log.mean_return = if log.episodes > 0 {
            returns_sum / eps
        } else {
            f64::NAN
        };
        log.success_rate = outcomes[0] as f64 / eps;
        log.collision_rate = outcomes[1] as f64 / eps;
        log.timeout_rate = outcomes[2] as f64 / eps;
        log.policy_loss = stats[0] / k;
        log.value_loss = stats[1] / k;
        log.entropy = stats[2] / k;
        log.approx_kl = stats[3] / k;
        log.clip_fraction = stats[4] / k;
        log.grad_norm = stats[5] / k;
        log.sim_s = sim_s;
        log.rollout_s = net_s;
        log.update_s = start.elapsed().as_secs_f64();
        Ok(log)
    }

    /// One minibatch update; returns (policy loss, value loss, entropy, approx KL, clip
    /// fraction, gradient norm).
    #[allow(clippy::too_many_arguments)]
    fn minibatch(
        &mut self,
        mb: &[usize],
        obs: &[f32],
        actions: &[u32],
        logps: &[f32],
        values: &[f32],
        adv: &[f32],
        rets: &[f32],
        lr: f64,
        clip: f64,
    ) -> Result<[f64; 6]> {
        let p = &self.cfg.ppo;
        let net_cfg = &self.cfg.net;
        let w = net_cfg.max_humans * net_cfg.input_width();
        let (a, m) = (net_cfg.n_actions, mb.len());
        let dev = Device::Cpu;
        let mut input = Vec::with_capacity(m * w);
        for &i in mb {
            input.extend_from_slice(&obs[i * w..(i + 1) * w]);
        }
        let mut mb_adv: Vec<f32> = mb.iter().map(|&i| adv[i]).collect();
        if p.norm_adv && m > 1 {
            let mean = mb_adv.iter().map(|x| *x as f64).sum::<f64>() / m as f64;
            let var = mb_adv
                .iter()
                .map(|x| (*x as f64 - mean).powi(2))
                .sum::<f64>()
                / (m - 1) as f64;
            let sd = var.sqrt() + 1e-8;
            mb_adv
                .iter_mut()
                .for_each(|x| *x = ((*x as f64 - mean) / sd) as f32);
        }
        let x = Tensor::from_vec(input, (m, net_cfg.max_humans, net_cfg.input_width()), &dev)?;
        let out = self.net.forward(&x)?;
        let logits = out.narrow(1, 0, a)?;
        let value = out.narrow(1, a, 1)?.squeeze(1)?;
        let max = logits.max_keepdim(1)?.detach();
        let shifted = logits.broadcast_sub(&max)?;
        let lse = shifted.exp()?.sum_keepdim(1)?.log()?;
        let logp_all = shifted.broadcast_sub(&lse)?;
        let act = Tensor::from_vec(
            mb.iter().map(|&i| actions[i]).collect::<Vec<u32>>(),
            (m, 1),
            &dev,
        )?;
        let new_logp = logp_all.gather(&act, 1)?.squeeze(1)?;
        let entropy = (logp_all.exp()? * &logp_all)?.sum(1)?.neg()?.mean_all()?;
        let old_logp =
            Tensor::from_vec(mb.iter().map(|&i| logps[i]).collect::<Vec<f32>>(), m, &dev)?;
        let log_ratio = (&new_logp - &old_logp)?;
        let ratio = log_ratio.exp()?;
        let adv_t = Tensor::from_vec(mb_adv, m, &dev)?;
        let pg1 = (ratio.neg()? * &adv_t)?;
        let pg2 = (ratio.clamp(1.0 - clip, 1.0 + clip)?.neg()? * &adv_t)?;
        let pg_loss = pg1.maximum(&pg2)?.mean_all()?;
        let ret_t = Tensor::from_vec(mb.iter().map(|&i| rets[i]).collect::<Vec<f32>>(), m, &dev)?;
        let v_loss = if p.clip_value_loss {
            let old_v =
                Tensor::from_vec(mb.iter().map(|&i| values[i]).collect::<Vec<f32>>(), m, &dev)?;
            let clipped = (&old_v + (&value - &old_v)?.clamp(-clip, clip)?)?;
            let a1 = (&value - &ret_t)?.sqr()?;
            let a2 = (clipped - &ret_t)?.sqr()?;
            (a1.maximum(&a2)?.mean_all()? * 0.5)?
        } else {
            ((&value - &ret_t)?.sqr()?.mean_all()? * 0.5)?
        };
        let loss = ((&pg_loss - (&entropy * p.ent_coef)?)? + (&v_loss * p.vf_coef)?)?;
        let loss_value = loss.to_scalar::<f32>()?;
        if !loss_value.is_finite() {
            return Err(Error::NonFinite {
                iteration: self.iteration + 1,
                what: "loss",
            });
        }
        let grads = loss.backward()?;
        let mut g: Vec<f32> = grads
            .get(self.net.params())
            .ok_or(Error::NonFinite {
                iteration: self.iteration + 1,
                what: "gradient (none reached the parameters)",
            })?
            .to_vec1()?;
        let norm = g
            .iter()
            .map(|x| (*x as f64) * (*x as f64))
            .sum::<f64>()
            .sqrt();
        if !norm.is_finite() {
            return Err(Error::NonFinite {
                iteration: self.iteration + 1,
                what: "gradient",
            });
        }
        if norm > p.max_grad_norm {
            let k = (p.max_grad_norm / (norm + 1e-6)) as f32;
            g.iter_mut().for_each(|x| *x *= k);
        }
        self.adam.step(&mut self.flat, &g, lr);
        if self.flat.iter().any(|x| !x.is_finite()) {
            return Err(Error::NonFinite {
                iteration: self.iteration + 1,
                what: "parameter vector",
            });
        }
        self.net.set_flat(&self.flat)?;
        let lr_v: Vec<f32> = log_ratio.to_vec1()?;
        let r_v: Vec<f32> = ratio.to_vec1()?;
        let approx_kl = lr_v
            .iter()
            .zip(&r_v)
            .map(|(l, r)| ((r - 1.0) - l) as f64)
            .sum::<f64>()
            / m as f64;
        let clipped = r_v
            .iter()
            .filter(|r| ((**r as f64) - 1.0).abs() > clip)
            .count() as f64
            / m as f64;
        Ok([
            pg_loss.to_scalar::<f32>()? as f64,
            v_loss.to_scalar::<f32>()? as f64,
            entropy.to_scalar::<f32>()? as f64,
            approx_kl,
            clipped,
            norm,
        ])
    }

    /// Evaluates the current network greedily over `log.eval_trials` trials of each of the
    /// run's settings (seed `log.eval_seed`): per setting (name, successes, collisions,
    /// group intersections).
    pub fn evaluate(&self) -> Result<Vec<(String, f64, f64, f64)>> {
        let net = std::sync::Arc::new(self.net.clone());
        let flat = std::sync::Arc::new(self.flat.clone());
        let mut rows = Vec::new();
        let mut seen = Vec::new();
        for c in &self.env_cfgs {
            let setting = eval::Setting {
                grouping: c.humans.grouping,
                n_humans: c.humans.n_humans,
            };
            if seen.contains(&setting) {
                continue;
            }
            seen.push(setting);
            let trials = eval::run_setting(
                c,
                setting,
                self.cfg.log.eval_seed,
                self.cfg.log.eval_trials,
                &self.cfg.name,
                || eval::Learned::with_flat(net.clone(), flat.clone()),
                &|| {},
            )?;
            let total = |m: eval::Metric| {
                trials
                    .iter()
                    .map(|t| eval::metrics::metric(t, m))
                    .sum::<f64>()
            };
            rows.push((
                setting.name(),
                total(eval::Metric::Success),
                total(eval::Metric::Collision),
                total(eval::Metric::GroupIntersections),
            ));
        }
        Ok(rows)
    }

    /// Writes the current parameters as a model file named by the config.
    pub fn save_model(&self, path: &Path, extra: serde_json::Value) -> Result<()> {
        policy::file::save(&self.net, &self.cfg.name, extra, path)?;
        Ok(())
    }
}
