//! Value-based acting (SARL, Chen et al. 2019): one-step lookahead over the discrete
//! actions, `value(a) = r(s, a) + γ^(Δt·v_pref) · V(s'_a)`, with the pedestrians propagated
//! once per step ([`crowdnav::Lookahead`]) and the candidates' next states evaluated by the
//! value head of a [`policy::Network`] as one batch.

use std::sync::Arc;

use crowdnav::{Action, Env, JOINT_STATE_LEN, Lookahead, Vec2};
use policy::{NetConfig, Network};

use crate::Policy;

/// The discount of one step: `gamma^(dt · v_pref)` (CrowdNav's time-scaled discount).
pub fn step_discount(gamma: f64, env: &crowdnav::EnvConfig) -> f64 {
    gamma.powf(env.scene.time_step * env.robot.v_pref)
}

/// Interleaves rotated rows and their mask into network input rows (features, then mask).
pub fn interleave(cfg: &NetConfig, rows: &[f32], mask: &[f32], out: &mut [f32]) {
    let w = cfg.input_width();
    for (slot, o) in out.chunks_exact_mut(w).enumerate() {
        o[..JOINT_STATE_LEN]
            .copy_from_slice(&rows[slot * JOINT_STATE_LEN..(slot + 1) * JOINT_STATE_LEN]);
        o[JOINT_STATE_LEN] = mask[slot];
    }
}

/// A value network acting by one-step lookahead.
#[derive(Debug, Clone)]
pub struct ValueLookahead {
    net: Arc<Network>,
    flat: Arc<Vec<f32>>,
    /// Discount per second (CrowdNav: 0.9).
    gamma: f64,
    look: Lookahead,
    rows: Vec<f32>,
    mask: Vec<f32>,
    input: Vec<f32>,
    /// The value of each action at the last step (`r + γ̄·V(s')`, or `r` where the step
    /// would end the episode).
    pub values: Vec<f64>,
    /// The attention weights behind the chosen action.
    pub attention: Vec<f32>,
}

impl ValueLookahead {
    /// A policy from a network whose value head estimates V, with discount `gamma` per
    /// second; the parameters are shared, cheap to clone per trial.
    pub fn new(net: Arc<Network>, flat: Arc<Vec<f32>>, gamma: f64) -> Self {
        Self {
            net,
            flat,
            gamma,
            look: Lookahead::default(),
            rows: Vec::new(),
            mask: Vec::new(),
            input: Vec::new(),
            values: Vec::new(),
            attention: Vec::new(),
        }
    }

    /// Fills [`ValueLookahead::values`] for the environment's current state and returns
    /// the best action (the lowest index among equal values). A lookahead that fails (a
    /// finished episode) leaves the robot standing.
    pub fn best_action(&mut self, env: &Env) -> usize {
        if env.lookahead(&mut self.look).is_err() {
            return 0;
        }
        let cfg = self.net.config();
        let space = env.action_space();
        let (a, m) = (space.len(), cfg.max_humans);
        let w = m * cfg.input_width();
        self.rows.resize(m * JOINT_STATE_LEN, 0.0);
        self.mask.resize(m, 0.0);
        self.input.resize(a * w, 0.0);
        let gamma_bar = step_discount(self.gamma, env.config());
        self.values.clear();
        let mut done = Vec::with_capacity(a);
        for (k, out) in self.input.chunks_exact_mut(w).enumerate() {
            let v = space.velocity(k).unwrap_or(Vec2::ZERO);
            let (reward, _, outcome) = self.look.judge(env, v);
            self.values.push(reward);
            done.push(outcome.is_some());
            self.look
                .write_joint_state(env, v, &mut self.rows, &mut self.mask);
            interleave(cfg, &self.rows, &self.mask, out);
        }
        let out = self.net.forward_with(&self.flat, &self.input, a);
        for ((value, next), done) in self.values.iter_mut().zip(&out.values).zip(done) {
            if !done {
                *value += gamma_bar * *next as f64;
            }
        }
        let mut best = 0;
        for (k, v) in self.values.iter().enumerate() {
            if *v > self.values[best] {
                best = k;
            }
        }
        self.attention.clear();
        self.attention
            .extend_from_slice(&out.attention[best * m..(best + 1) * m]);
        best
    }
}

impl Policy for ValueLookahead {
    fn act(&mut self, env: &Env) -> Action {
        Action::Discrete(self.best_action(env))
    }

    fn attention(&self) -> Option<&[f32]> {
        Some(&self.attention)
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdnav::{EnvConfig, Grouping, Scene};

    /// A network whose value is the constant `c` everywhere (all weights 0, value bias c).
    fn constant(c: f32) -> (Arc<Network>, Arc<Vec<f32>>) {
        let cfg = NetConfig::default();
        let net = Network::new(cfg, 0).unwrap();
        let mut flat = vec![0f32; net.layout().size];
        let bias = net
            .layout()
            .params
            .iter()
            .find(|p| p.name == "value.bias")
            .unwrap();
        flat[bias.offset] = c;
        net.set_flat(&flat).unwrap();
        (Arc::new(net), Arc::new(flat))
    }

    #[test]
    fn lookahead_picks_the_best_action_on_a_hand_built_scene() {
        // One pedestrian standing 0.75 m straight ahead of the robot, walking towards the
        // robot's start; the robot's goal is 8 m up. With a constant value the best action
        // is the step of best immediate reward (progress, discomfort, collision): never the
        // collision straight up.
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 1;
        cfg.humans.grouping = Grouping::None;
        let mut env = Env::new(cfg, 0).unwrap();
        let scene = Scene {
            starts: vec![Vec2::new(0.0, -3.25)],
            goals: vec![Vec2::new(0.0, -8.0)],
            groups: vec![vec![0]],
            robot_start: Vec2::new(0.0, -4.0),
            robot_goal: Vec2::new(0.0, 4.0),
        };
        env.reset_to_scene(0, scene).unwrap();
        let (net, flat) = constant(0.5);
        let mut policy = ValueLookahead::new(net, flat, 0.9);
        let best = policy.best_action(&env);
        let gamma_bar = 0.9f64.powf(0.25);
        // Check every value by stepping a copy of the environment.
        let mut top = (f64::NEG_INFINITY, 0);
        for k in 0..env.action_space().len() {
            let mut copy = env.clone();
            let step = copy.step(Action::Discrete(k)).unwrap();
            let want = step.reward
                + if step.outcome.is_some() {
                    0.0
                } else {
                    gamma_bar * 0.5
                };
            assert!(
                (policy.values[k] - want).abs() < 1e-6,
                "action {k}: {} vs {want}",
                policy.values[k]
            );
            if want > top.0 + 1e-12 {
                top = (want, k);
            }
        }
        assert_eq!(best, top.1);
        // Full speed straight up (index 1 + 4·5 + 4 = 25) runs into the pedestrian.
        let mut copy = env.clone();
        let up = copy.step(Action::Discrete(25)).unwrap();
        assert_eq!(up.outcome, Some(crowdnav::Outcome::Collision));
        assert_ne!(best, 25);
        // The chosen step does not collide.
        let mut copy = env.clone();
        assert_eq!(copy.step(Action::Discrete(best)).unwrap().outcome, None);
    }
}
