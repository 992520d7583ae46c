//! N environments stepped together on rayon's pool, with automatic reset.
//!
//! Environment k runs episodes k, k + N, k + 2N, …, so the sequence of scenes depends only on
//! (seed, N), and each environment's stream is independent of the thread that steps it: the
//! results are identical for any thread count.

use rayon::prelude::*;

use crate::{Action, Env, EnvConfig, Result, Step};

/// A vector of environments.
#[derive(Debug, Clone)]
pub struct VecEnv {
    envs: Vec<Env>,
}

impl VecEnv {
    /// `n_envs` environments with master seed `seed`; environment k starts at episode k.
    pub fn new(cfg: &EnvConfig, seed: u64, n_envs: usize) -> Result<Self> {
        let envs = (0..n_envs)
            .map(|k| {
                let mut env = Env::new(cfg.clone(), seed)?;
                env.reset(k as u64)?;
                Ok(env)
            })
            .collect::<Result<Vec<_>>>()?;
        Ok(Self { envs })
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

    /// Steps environment k with `actions[k]`, writing its result into `out[k]`; an
    /// environment whose episode ended is reset to its next episode (its `out` keeps the
    /// final step's outcome).
    pub fn step(&mut self, actions: &[Action], out: &mut [Step]) -> Result<()> {
        let n = self.envs.len() as u64;
        self.envs
            .par_iter_mut()
            .zip(actions.par_iter())
            .zip(out.par_iter_mut())
            .try_for_each(|((env, action), slot)| {
                let step = env.step(*action)?;
                if step.outcome.is_some() {
                    env.reset(env.episode() + n)?;
                }
                *slot = step;
                Ok(())
            })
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
}
