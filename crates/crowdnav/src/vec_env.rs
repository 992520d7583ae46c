//! The one vector of environments: N environments stepped together on rayon's pool, each
//! reset to its next episode when one ends, with the autoreset rule a caller picks
//! ([`Autoreset`]). PPO's rollout, the Python vector environment and the benchmarks all
//! step through it.
//!
//! Environment k's next episode is its current one plus the vector's stride: with
//! [`VecEnv::new`] environment k runs episodes k, k + N, k + 2N, …, so the sequence of scenes
//! depends only on (seed, N). Each environment's stream is independent of the thread that
//! steps it: the results are identical for any thread count.

use rayon::prelude::*;

use crate::{Action, Env, EnvConfig, InputLayout, Result, RewardTerms, Step};

/// When an environment whose episode ended starts its next one.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Autoreset {
    /// In the step that ends the episode, after the step's hook has seen the final state
    /// (CrowdNav's and CleanRL's loops, PPO's rollout).
    SameStep,
    /// In the next step, whose action is ignored and whose reward is 0 (Gymnasium 1.x's
    /// `NEXT_STEP`, the Python vector environment).
    NextStep,
}

/// What one environment did in one vector step, as the step's hook sees it.
#[derive(Debug, Clone, Copy)]
pub struct Transition<'a> {
    /// The environment after the step (for [`Autoreset::SameStep`], before any reset: an
    /// ended episode's final state).
    pub env: &'a Env,
    /// The action it was given.
    pub action: Action,
    /// The step, or `None` where this call started the next episode instead
    /// ([`Autoreset::NextStep`]).
    pub step: Option<&'a Step>,
}

/// A vector of environments.
#[derive(Debug, Clone)]
pub struct VecEnv {
    envs: Vec<Env>,
    stride: u64,
    autoreset: Autoreset,
    /// Per environment: its episode ended and waits for the next step to reset
    /// ([`Autoreset::NextStep`] only).
    ended: Vec<bool>,
}

impl VecEnv {
    /// `n_envs` environments of `cfg` with master seed `seed`; environment k starts at
    /// episode k and moves on by `n_envs` ([`Autoreset::SameStep`]).
    pub fn new(cfg: &EnvConfig, seed: u64, n_envs: usize) -> Result<Self> {
        let envs = (0..n_envs)
            .map(|k| {
                let mut env = Env::new(cfg.clone(), seed)?;
                env.reset(k as u64)?;
                Ok(env)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self::from_envs(envs, n_envs as u64, Autoreset::SameStep))
    }

    /// A vector of environments already in their episodes (each may have its own config
    /// and seed); an ended episode is followed by the one `stride` further on.
    pub fn from_envs(envs: Vec<Env>, stride: u64, autoreset: Autoreset) -> Self {
        let ended = vec![false; envs.len()];
        Self {
            envs,
            stride,
            autoreset,
            ended,
        }
    }

    /// Number of environments.
    pub fn len(&self) -> usize {
        self.envs.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.envs.is_empty()
    }

    /// The environments (for observations and records).
    pub fn envs(&self) -> &[Env] {
        &self.envs
    }

    /// Replaces every environment in parallel with what `make(k)` builds (e.g. each with
    /// another seed), forgetting any pending reset.
    pub fn replace_all(&mut self, make: impl Fn(usize) -> Result<Env> + Sync) -> Result<()> {
        self.envs
            .par_iter_mut()
            .enumerate()
            .try_for_each(|(k, env)| -> Result<()> {
                *env = make(k)?;
                Ok(())
            })?;
        self.ended.fill(false);
        Ok(())
    }

    /// Steps environment k with `actions[k]`, writing its result into `out[k]`; an
    /// environment whose episode ended starts its next one (for [`Autoreset::SameStep`] in
    /// this call, its `out` keeping the final step's outcome; for [`Autoreset::NextStep`]
    /// in the next call, whose `out` is a zero step with no outcome).
    pub fn step(&mut self, actions: &[Action], out: &mut [Step]) -> Result<()> {
        self.step_with(actions, out, |t, slot| {
            *slot = t.step.copied().unwrap_or(Step {
                reward: 0.0,
                terms: RewardTerms::default(),
                outcome: None,
            });
        })
    }

    /// [`VecEnv::step`] with a hook: `hook(transition, &mut state[k])` runs for every
    /// environment k after its step (or its reset) and before a same-step reset, in
    /// parallel; `state` is the caller's per-environment data.
    pub fn step_with<T: Send>(
        &mut self,
        actions: &[Action],
        state: &mut [T],
        hook: impl Fn(Transition<'_>, &mut T) + Sync,
    ) -> Result<()> {
        let (stride, autoreset) = (self.stride, self.autoreset);
        self.envs
            .par_iter_mut()
            .zip(self.ended.par_iter_mut())
            .zip(actions.par_iter())
            .zip(state.par_iter_mut())
            .try_for_each(|(((env, ended), &action), slot)| -> Result<()> {
                if *ended {
                    env.reset(env.episode() + stride)?;
                    *ended = false;
                    hook(
                        Transition {
                            env,
                            action,
                            step: None,
                        },
                        slot,
                    );
                    return Ok(());
                }
                let step = env.step(action)?;
                hook(
                    Transition {
                        env,
                        action,
                        step: Some(&step),
                    },
                    slot,
                );
                if step.outcome.is_some() {
                    match autoreset {
                        Autoreset::SameStep => env.reset(env.episode() + stride)?,
                        Autoreset::NextStep => *ended = true,
                    }
                }
                Ok(())
            })
    }

    /// Writes every environment's input of `layout` into `out` (`len() × layout.len()`
    /// values, environment-major), in parallel.
    pub fn write_inputs(&self, layout: &InputLayout, out: &mut [f32]) {
        out.par_chunks_mut(layout.len())
            .zip(self.envs.par_iter())
            .for_each_init(crate::InputScratch::default, |scratch, (o, env)| {
                layout.write(env, scratch, o)
            });
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::policies::straight;
    use crate::{Outcome, RewardTerms, Vec2};

    fn trace(threads: usize, n_envs: usize) -> Vec<(u64, Vec2)> {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            let mut venv = VecEnv::new(&EnvConfig::default(), 9, n_envs).unwrap();
            let blank = Step {
                reward: 0.0,
                terms: RewardTerms::default(),
                outcome: None,
            };
            let mut out = vec![blank; n_envs];
            let mut trace = Vec::new();
            for _ in 0..150 {
                let actions: Vec<Action> = venv.envs().iter().map(straight).collect();
                venv.step(&actions, &mut out).unwrap();
                trace.extend(
                    venv.envs()
                        .iter()
                        .map(|e| (e.episode(), e.human_positions()[0])),
                );
            }
            trace
        })
    }

    #[test]
    fn identical_for_any_thread_count() {
        assert_eq!(trace(1, 6), trace(4, 6));
    }

    /// Episode index → (outcome, steps, final robot position) of every episode finished in
    /// `rounds` steps of a vector of `n_envs`.
    fn finished(
        n_envs: usize,
        rounds: usize,
    ) -> std::collections::BTreeMap<u64, (Outcome, u64, Vec2)> {
        let mut venv = VecEnv::new(&EnvConfig::default(), 4, n_envs).unwrap();
        let blank = Step {
            reward: 0.0,
            terms: RewardTerms::default(),
            outcome: None,
        };
        let mut out = vec![blank; n_envs];
        let mut done = std::collections::BTreeMap::new();
        for _ in 0..rounds {
            let before: Vec<(u64, u64, Vec2)> = venv
                .envs()
                .iter()
                .map(|e| (e.episode(), e.steps(), e.robot().position))
                .collect();
            let actions: Vec<Action> = venv.envs().iter().map(straight).collect();
            venv.step(&actions, &mut out).unwrap();
            for (k, step) in out.iter().enumerate() {
                if let Some(outcome) = step.outcome {
                    let (episode, steps, _) = before[k];
                    done.insert(episode, (outcome, steps + 1, before[k].2));
                }
            }
        }
        done
    }

    #[test]
    fn each_episode_ends_the_same_for_any_number_of_envs() {
        let (three, five) = (finished(3, 120), finished(5, 120));
        let common: Vec<u64> = three
            .keys()
            .filter(|e| five.contains_key(e))
            .copied()
            .collect();
        assert!(common.len() >= 3, "{common:?}");
        for e in common {
            assert_eq!(three[&e], five[&e], "episode {e}");
        }
    }

    #[test]
    fn episode_i_is_the_same_scene_in_any_layout() {
        let cfg = EnvConfig::default();
        let venv = VecEnv::new(&cfg, 9, 4).unwrap();
        let mut single = Env::new(cfg, 9).unwrap();
        single.reset(3).unwrap();
        assert_eq!(venv.envs()[3].scene(), single.scene());
    }

    #[test]
    fn next_step_autoreset_starts_the_next_episode_one_step_late() {
        let cfg = EnvConfig::default();
        let envs = (0..2)
            .map(|k| {
                let mut e = Env::new(cfg.clone(), 20 + k).unwrap();
                e.reset(0).unwrap();
                e
            })
            .collect();
        let mut venv = VecEnv::from_envs(envs, 1, Autoreset::NextStep);
        let mut single = Env::new(cfg.clone(), 20).unwrap();
        single.reset(0).unwrap();
        let blank = Step {
            reward: 0.0,
            terms: RewardTerms::default(),
            outcome: None,
        };
        let mut out = vec![blank; 2];
        let mut resets = 0;
        for _ in 0..200 {
            let actions: Vec<Action> = venv.envs().iter().map(straight).collect();
            let episode_before = venv.envs()[0].episode();
            venv.step(&actions, &mut out).unwrap();
            if venv.envs()[0].episode() != episode_before {
                // The reset step: no reward, no outcome, the next episode's first state.
                resets += 1;
                assert_eq!(out[0].reward, 0.0);
                assert!(out[0].outcome.is_none());
                single.reset(episode_before + 1).unwrap();
                assert_eq!(venv.envs()[0].scene(), single.scene());
                continue;
            }
            let step = single.step(actions[0]).unwrap();
            assert_eq!(out[0].reward, step.reward);
            assert_eq!(out[0].outcome, step.outcome);
            assert_eq!(venv.envs()[0].robot().position, single.robot().position);
        }
        assert!(resets >= 2, "{resets} resets");
    }
}
