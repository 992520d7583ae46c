//! Social-NCE's student acting: the network's (vx, vy) taken as the robot's velocity (the
//! environment clips it to the preferred speed), fed the world-frame states of the robot
//! and the pedestrians (the authors' input, not robot-centric).

use std::sync::Arc;

use crowdnav::{Action, Env, HUMAN_STATE_LEN, ROBOT_STATE_LEN, Vec2};
use policy::sail::{SailNet, sail_input};

use crate::Policy;

/// The student's input of one environment: robot `[px, py, vx, vy, gx, gy]` and the real
/// pedestrians' `[px, py, vx, vy]`.
pub fn sail_state(env: &Env) -> ([f32; 6], Vec<[f32; 4]>) {
    let (mut robot, mut humans) = (
        [0f32; ROBOT_STATE_LEN],
        vec![0f32; env.config().humans.max_humans * HUMAN_STATE_LEN],
    );
    env.write_raw(&mut robot, &mut humans);
    let r = [robot[0], robot[1], robot[2], robot[3], robot[5], robot[6]];
    let n = env.config().humans.n_humans;
    let h = humans
        .chunks_exact(HUMAN_STATE_LEN)
        .take(n)
        .map(|c| [c[0], c[1], c[2], c[3]])
        .collect();
    (r, h)
}

/// A SAIL network acting directly, one environment at a time.
#[derive(Debug, Clone)]
pub struct SailPolicy {
    net: Arc<SailNet>,
    robot: Vec<f32>,
    humans: Vec<f32>,
    mask: Vec<f32>,
}

impl SailPolicy {
    /// A policy over a shared network.
    pub fn new(net: Arc<SailNet>) -> Self {
        let cfg = net.config();
        let (n, w) = (cfg.max_humans, cfg.human_features());
        Self {
            robot: vec![0.0; 6],
            humans: vec![0.0; n * w],
            mask: vec![0.0; n],
            net,
        }
    }
}

impl Policy for SailPolicy {
    fn act(&mut self, env: &Env) -> Action {
        let (robot, humans) = sail_state(env);
        sail_input(
            self.net.config(),
            robot,
            &humans,
            &mut self.robot,
            &mut self.humans,
            &mut self.mask,
        );
        match self.net.act(&self.robot, &self.humans, &self.mask) {
            Ok(v) => Action::Velocity(Vec2::new(v[0] as f64, v[1] as f64)),
            // A failed forward pass is a NaN action: the episode ends as invalid.
            Err(_) => Action::Velocity(Vec2::new(f64::NAN, f64::NAN)),
        }
    }
}
