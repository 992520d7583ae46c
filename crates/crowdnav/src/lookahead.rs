//! One-step lookahead for value-based robots (SARL): the pedestrians' next state is computed
//! once per step (it does not depend on the robot's action, because pedestrians react to
//! the robot's current state), then every candidate action is judged against it with the
//! same collision test, reward and outcome as [`Env::step`].

use crowd_geom::ConvexHull;

use crate::env::judge;
use crate::obs::{JOINT_STATE_LEN, RobotFrame, RobotState, rotate_in};
use crate::reward::RewardTerms;
use crate::{Action, Env, Outcome, Real, Result, Vec2};

/// The pedestrians one step ahead of an environment, shared by every candidate action.
#[derive(Debug, Clone, Default)]
pub struct Lookahead {
    robot: RobotState,
    before: Vec<Vec2>,
    after: Vec<Vec2>,
    velocities: Vec<Vec2>,
    start_v: Vec<Vec2>,
    hulls: Vec<ConvexHull>,
    time: Real,
}

impl Env {
    /// Computes the pedestrians' next positions and velocities, and their groups' hulls,
    /// as [`Env::step`] would move them under any action. A finished episode's pedestrians
    /// stay where they are.
    pub fn lookahead(&self, out: &mut Lookahead) -> Result<()> {
        let mut next = self.clone();
        next.set_recording(false);
        next.step(Action::Velocity(Vec2::ZERO))?;
        out.robot = *self.robot();
        out.before.clear();
        out.before.extend_from_slice(self.human_positions());
        out.start_v.clear();
        out.start_v.extend_from_slice(self.human_velocities());
        out.after.clear();
        out.after.extend_from_slice(next.human_positions());
        out.velocities.clear();
        out.velocities.extend_from_slice(next.human_velocities());
        out.hulls.clear();
        out.hulls.extend_from_slice(next.group_hulls());
        out.time = self.time() + self.config().scene.time_step;
        Ok(())
    }
}

impl Lookahead {
    /// The pedestrians' positions after the step.
    pub fn humans_after(&self) -> &[Vec2] {
        &self.after
    }

    /// Their velocities after the step.
    pub fn velocities_after(&self) -> &[Vec2] {
        &self.velocities
    }

    /// The robot after a step at `velocity` (already clipped or taken from the action
    /// space).
    pub fn robot_after(&self, env: &Env, velocity: Vec2) -> RobotState {
        let mut robot = self.robot;
        robot.position += velocity * env.config().scene.time_step;
        robot.velocity = velocity;
        robot
    }

    /// The reward and outcome [`Env::step`] gives for a step at `velocity`: exactly, as
    /// both go through the same code.
    pub fn judge(&self, env: &Env, velocity: Vec2) -> (Real, RewardTerms, Option<Outcome>) {
        let before = self.robot.position;
        let after = self.robot_after(env, velocity).position;
        let (terms, outcome) = judge(
            env.config(),
            self.robot.goal,
            (before, after),
            &self.before,
            &self.after,
            &self.start_v,
            &self.hulls,
            self.time,
        );
        let reward = if outcome == Some(Outcome::NonFinite) {
            0.0
        } else {
            terms.total()
        };
        (reward, terms, outcome)
    }

    /// The rotated joint state after a step at `velocity`, as
    /// [`Env::write_joint_state`] writes it (same row count, mask and padding).
    pub fn write_joint_state(&self, env: &Env, velocity: Vec2, out: &mut [f32], mask: &mut [f32]) {
        let robot = self.robot_after(env, velocity);
        let frame = RobotFrame::new(&robot);
        let radius = env.config().humans.radius;
        let n = self.after.len();
        for (slot, (row, m)) in out
            .chunks_exact_mut(JOINT_STATE_LEN)
            .zip(mask.iter_mut())
            .enumerate()
        {
            if slot < n {
                rotate_in(
                    &frame,
                    &robot,
                    self.after[slot],
                    self.velocities[slot],
                    radius,
                    row,
                );
                *m = 1.0;
            } else {
                row.fill(0.0);
                *m = 0.0;
            }
        }
    }
}
