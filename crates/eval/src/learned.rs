//! Learned policies in the evaluation: a [`policy::AttentionNet`] acting by the argmax of its
//! logits (the paper's choice), fed the environment's rotated joint state with its mask.

use std::sync::Arc;

use crowdnav::{Action, Env, JOINT_STATE_LEN};
use policy::{AttentionNet, NetConfig};

use crate::Policy;

/// Writes the network input of one environment: `max_humans` rows of the 13 rotated
/// features followed by the mask value. `out` holds `max_humans × 14` values; `scratch`
/// is reused between calls.
pub fn write_input(env: &Env, cfg: &NetConfig, scratch: &mut Vec<f32>, out: &mut [f32]) {
    write_rows(env, cfg.max_humans, cfg.input_width(), scratch, out);
}

/// Width of one observation row: the 13 rotated features, then the mask.
pub const OBSERVATION_ROW: usize = JOINT_STATE_LEN + 1;

/// [`write_input`] for the environment's own `humans.max_humans` rows of
/// [`OBSERVATION_ROW`] values (what the Python environment observes).
pub fn write_observation(env: &Env, scratch: &mut Vec<f32>, out: &mut [f32]) {
    let n = env.config().humans.max_humans;
    write_rows(env, n, OBSERVATION_ROW, scratch, out);
}

fn write_rows(env: &Env, n: usize, w: usize, scratch: &mut Vec<f32>, out: &mut [f32]) {
    scratch.resize(n * JOINT_STATE_LEN + n, 0.0);
    let (rows, mask) = scratch.split_at_mut(n * JOINT_STATE_LEN);
    env.write_joint_state(rows, mask);
    for (slot, o) in out.chunks_exact_mut(w).enumerate() {
        o[..JOINT_STATE_LEN]
            .copy_from_slice(&rows[slot * JOINT_STATE_LEN..(slot + 1) * JOINT_STATE_LEN]);
        o[JOINT_STATE_LEN] = mask[slot];
    }
}

/// Whether a network fits an environment configuration: 13 features per row, as many
/// rows as the environment writes, as many actions as it has.
pub fn check_fits(cfg: &NetConfig, env: &crowdnav::EnvConfig) -> std::result::Result<(), String> {
    let actions = 1 + env.actions.speed_samples * env.actions.rotation_samples;
    if cfg.row_features != JOINT_STATE_LEN
        || cfg.max_humans != env.humans.max_humans
        || cfg.n_actions != actions
    {
        return Err(format!(
            "the network reads {} rows of {} features and has {} actions; the environment writes {} rows of {} and has {} actions",
            cfg.max_humans,
            cfg.row_features,
            cfg.n_actions,
            env.humans.max_humans,
            JOINT_STATE_LEN,
            actions
        ));
    }
    Ok(())
}

/// A network acting greedily, one environment at a time.
#[derive(Debug, Clone)]
pub struct Learned {
    net: Arc<AttentionNet>,
    flat: Arc<Vec<f32>>,
    input: Vec<f32>,
    scratch: Vec<f32>,
    /// The attention weights of the last action (one per pedestrian slot).
    pub attention: Vec<f32>,
    /// The logits behind the last action.
    pub logits: Vec<f32>,
}

impl Learned {
    /// A policy from a network (its parameters are read once).
    pub fn new(net: Arc<AttentionNet>) -> policy::Result<Self> {
        let flat = Arc::new(net.flat()?);
        Ok(Self::with_flat(net, flat))
    }

    /// A policy sharing already-read parameters (cheap to clone per trial).
    pub fn with_flat(net: Arc<AttentionNet>, flat: Arc<Vec<f32>>) -> Self {
        let n = net.config().max_humans * net.config().input_width();
        Self {
            net,
            flat,
            input: vec![0.0; n],
            scratch: Vec::new(),
            attention: Vec::new(),
            logits: Vec::new(),
        }
    }
}

impl Policy for Learned {
    fn act(&mut self, env: &Env) -> Action {
        write_input(env, self.net.config(), &mut self.scratch, &mut self.input);
        let out = self.net.forward_with(&self.flat, &self.input, 1);
        self.attention.clone_from(&out.attention);
        let action = policy::act::argmax(&out.logits);
        self.logits = out.logits;
        Action::Discrete(action)
    }

    fn attention(&self) -> Option<&[f32]> {
        Some(&self.attention)
    }

    fn outputs(&self) -> Option<crate::Outputs<'_>> {
        Some(crate::Outputs::Logits(&self.logits))
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn a_network_must_fit_the_environment() {
        let env = crowdnav::EnvConfig::paper();
        assert!(check_fits(&NetConfig::default(), &env).is_ok());
        let small = NetConfig {
            max_humans: 5,
            ..NetConfig::default()
        };
        let err = check_fits(&small, &env).unwrap_err();
        assert!(
            err.contains("5 rows") && err.contains("writes 10 rows"),
            "{err}"
        );
    }

    #[test]
    fn input_rows_are_the_rotated_state_then_the_mask() {
        let mut cfg = crowdnav::EnvConfig::paper();
        cfg.humans.n_humans = 3;
        let env = Env::new(cfg, 0).unwrap();
        let net = NetConfig::default();
        let mut out = vec![0f32; net.max_humans * net.input_width()];
        write_input(&env, &net, &mut Vec::new(), &mut out);
        let masks: Vec<f32> = out.chunks_exact(14).map(|r| r[13]).collect();
        assert_eq!(masks, [1.0, 1.0, 1.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]);
        // Feature 0 is the robot's distance to its goal (8 m at the start), in every real row.
        assert!(
            out.chunks_exact(14)
                .take(3)
                .all(|r| (r[0] - 8.0).abs() < 1e-5)
        );
    }
}
