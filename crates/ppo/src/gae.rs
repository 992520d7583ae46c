//! Generalised advantage estimation (Schulman et al. 2016) over a batch of windows.
//!
//! Storage is step-major: index `t · n_envs + k` is step t of environment k.
//! `dones[t·n + k]` says the episode of environment k ended at step t (a terminal state:
//! nothing is bootstrapped across it). A time limit is not a terminal state: the caller
//! adds `γ · V(final state)` to that step's reward before calling this, so the value of
//! the truncated future is kept.

/// Advantages and returns (advantage + value) of `n_steps × n_envs` transitions, with
/// `last_values` the values of the states after the window.
#[allow(clippy::too_many_arguments)]
pub fn gae(
    rewards: &[f32],
    values: &[f32],
    dones: &[bool],
    last_values: &[f32],
    n_envs: usize,
    gamma: f32,
    lambda: f32,
    advantages: &mut Vec<f32>,
    returns: &mut Vec<f32>,
) {
    let total = rewards.len();
    assert!(total.is_multiple_of(n_envs) && values.len() == total && dones.len() == total);
    assert_eq!(last_values.len(), n_envs);
    let n_steps = total / n_envs;
    advantages.clear();
    advantages.resize(total, 0.0);
    for (k, &bootstrap) in last_values.iter().enumerate() {
        let mut next_adv = 0.0f32;
        for t in (0..n_steps).rev() {
            let i = t * n_envs + k;
            let next_value = if t + 1 == n_steps {
                bootstrap
            } else {
                values[i + n_envs]
            };
            let live = if dones[i] { 0.0 } else { 1.0 };
            let delta = rewards[i] + gamma * next_value * live - values[i];
            next_adv = delta + gamma * lambda * live * next_adv;
            advantages[i] = next_adv;
        }
    }
    returns.clear();
    returns.extend(advantages.iter().zip(values).map(|(a, v)| a + v));
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn hand_computed_window_with_an_episode_end() {
        // One environment, 3 steps; the episode ends at step 1 (terminal), a new one starts
        // at step 2. γ = 0.5, λ = 0.5.
        let rewards = [1.0, 2.0, 3.0];
        let values = [0.5, 1.0, 2.0];
        let dones = [false, true, false];
        let (mut adv, mut ret) = (Vec::new(), Vec::new());
        gae(
            &rewards,
            &values,
            &dones,
            &[4.0],
            1,
            0.5,
            0.5,
            &mut adv,
            &mut ret,
        );
        // Step 2: δ = 3 + 0.5·4 − 2 = 3; A = 3.
        // Step 1 (terminal): δ = 2 − 1 = 1; A = 1.
        // Step 0: δ = 1 + 0.5·1 − 0.5 = 1; A = 1 + 0.25·1 = 1.25.
        assert_eq!(adv, vec![1.25, 1.0, 3.0]);
        assert_eq!(ret, vec![1.75, 2.0, 5.0]);
    }

    #[test]
    fn environments_are_independent_in_step_major_storage() {
        // Two environments interleaved; the second's numbers alone give its advantages.
        let rewards = [1.0, 0.0, 1.0, 0.0];
        let values = [0.0, 1.0, 0.0, 1.0];
        let dones = [false, false, false, true];
        let (mut adv, mut ret) = (Vec::new(), Vec::new());
        gae(
            &rewards,
            &values,
            &dones,
            &[0.0, 10.0],
            2,
            0.9,
            1.0,
            &mut adv,
            &mut ret,
        );
        // Env 0: steps (r=1, v=0), (r=1, v=0), bootstrap 0: A1 = 1, A0 = 1 + 0.9·0 − 0 + 0.9·1 = 1.9.
        assert!((adv[0] - 1.9).abs() < 1e-6 && (adv[2] - 1.0).abs() < 1e-6);
        // Env 1: step 1 terminal: A1 = 0 − 1 = −1 (the 10 is not bootstrapped);
        // step 0: δ = 0 + 0.9·1 − 1 = −0.1, A0 = −0.1 + 0.9·(−1) = −1.0.
        assert!(
            (adv[3] + 1.0).abs() < 1e-6 && (adv[1] + 1.0).abs() < 1e-6,
            "{adv:?}"
        );
        assert_eq!(ret[3], 0.0);
    }
}
