//! One-step lookahead for value-based robots (SARL): the pedestrians' next state is computed
//! once per step (it does not depend on the robot's action), then every candidate action is
//! judged against it.
//!
//! Two propagations, CrowdNav's `query_env` switch ([`Propagation`]): the simulator's own
//! next state ([`Env::lookahead`], exact, because pedestrians react to the robot's current
//! state), or every pedestrian at its current velocity ([`Env::lookahead_constant_velocity`],
//! what the authors' fork runs). Two judges to match: [`Lookahead::judge`] /
//! [`Lookahead::judge_with`] go through [`Env::step`]'s own collision test, reward and
//! outcome; [`Lookahead::judge_crowdnav`] is CrowdNav's `MultiHumanRL.compute_reward`.

use crowd_geom::ConvexHull;
use serde::{Deserialize, Serialize};

use crate::config::RewardConfig;
use crate::env::judge;
use crate::obs::{JOINT_STATE_LEN, RobotFrame, RobotState, rotate_in};
use crate::reward::RewardTerms;
use crate::{Action, Env, Outcome, Real, Result, Vec2};

/// How a lookahead moves the pedestrians one step ahead (CrowdNav's `query_env`).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "kebab-case")]
pub enum Propagation {
    /// Each pedestrian at its current velocity (`query_env = false`, both policy configs of
    /// the authors' fork): `p + v·Δt`, velocity unchanged.
    #[default]
    ConstantVelocity,
    /// The simulator's next state, exactly as [`Env::step`] moves them (`query_env = true`,
    /// CrowdNav's shipped `policy.config`, `CrowdSim.onestep_lookahead`).
    Simulator,
}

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
        self.lookahead_fill(out);
        out.after.clear();
        out.after.extend_from_slice(next.human_positions());
        out.velocities.clear();
        out.velocities.extend_from_slice(next.human_velocities());
        out.hulls.clear();
        out.hulls.extend_from_slice(next.group_hulls());
        Ok(())
    }

    /// The pedestrians one step ahead at their current velocities (CrowdNav's
    /// `propagate(human, ActionXY(vx, vy))`); the groups' hulls are those of now. A
    /// finished episode's pedestrians stay where they are.
    pub fn lookahead_constant_velocity(&self, out: &mut Lookahead) {
        self.lookahead_fill(out);
        let dt = if self.outcome().is_some() {
            0.0
        } else {
            self.config().scene.time_step
        };
        out.after.clear();
        out.after.extend(
            out.before
                .iter()
                .zip(&out.start_v)
                .map(|(p, v)| *p + *v * dt),
        );
        out.velocities.clone_from(&out.start_v);
        out.hulls.clear();
        out.hulls.extend_from_slice(self.group_hulls());
    }

    /// The lookahead by `propagation`; only the simulator's can fail (a finished episode).
    pub fn lookahead_by(&self, propagation: Propagation, out: &mut Lookahead) -> Result<()> {
        match propagation {
            Propagation::Simulator => self.lookahead(out),
            Propagation::ConstantVelocity => {
                self.lookahead_constant_velocity(out);
                Ok(())
            }
        }
    }

    /// The state both propagations start from.
    fn lookahead_fill(&self, out: &mut Lookahead) {
        out.robot = *self.robot();
        out.before.clear();
        out.before.extend_from_slice(self.human_positions());
        out.start_v.clear();
        out.start_v.extend_from_slice(self.human_velocities());
        out.time = self.time() + self.config().scene.time_step;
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
    /// both go through the same code (with the simulator's propagation).
    pub fn judge(&self, env: &Env, velocity: Vec2) -> (Real, RewardTerms, Option<Outcome>) {
        self.judge_with(env, velocity, &env.config().reward)
    }

    /// As [`Lookahead::judge`], with `reward` in place of the environment's: a value
    /// network acts with the reward it learned its values under, whatever world it is in.
    pub fn judge_with(
        &self,
        env: &Env,
        velocity: Vec2,
        reward: &RewardConfig,
    ) -> (Real, RewardTerms, Option<Outcome>) {
        let before = self.robot.position;
        let after = self.robot_after(env, velocity).position;
        let wall = env
            .walls()
            .swept_hit(before, after, env.config().robot.radius, &mut Vec::new())
            .map(|s| env.walls().owner(s));
        let (terms, outcome, _) = judge(
            env.config(),
            reward,
            self.robot.goal,
            (before, after),
            &self.before,
            &self.after,
            &self.start_v,
            &self.hulls,
            self.time,
            wall,
        );
        let total = if outcome == Some(Outcome::NonFinite) {
            0.0
        } else {
            terms.total()
        };
        (total, terms, outcome)
    }

    /// CrowdNav's `MultiHumanRL.compute_reward` (what the lookahead scores with when
    /// `query_env = false`), with the constants of `reward`: at the robot's next position
    /// and the pedestrians' propagated ones, by centre distance `d` (no swept test),
    /// `−C_coll` if any `d < d_coll` (a collision), else `C_goal` if the goal is closer
    /// than `d_coll` (a success), else `−C_disc·(d_disc − d_min)` if the nearest
    /// `d_min < d_disc`, else 0. CrowdNav's rule has no progress, group or time term, and
    /// neither does this; a non-finite state scores 0.
    pub fn judge_crowdnav(
        &self,
        env: &Env,
        velocity: Vec2,
        reward: &RewardConfig,
    ) -> (Real, Option<Outcome>) {
        let robot = self.robot_after(env, velocity).position;
        if !robot.is_finite() || !self.after.iter().all(|p| p.is_finite()) {
            return (0.0, Some(Outcome::NonFinite));
        }
        let d_min = self
            .after
            .iter()
            .map(|h| (*h - robot).length())
            .fold(Real::INFINITY, Real::min);
        if d_min < reward.d_coll {
            (-reward.collision, Some(Outcome::Collision))
        } else if (self.robot.goal - robot).length() < reward.d_coll {
            (reward.goal, Some(Outcome::Success))
        } else if d_min < reward.d_disc {
            (-reward.discomfort * (reward.d_disc - d_min), None)
        } else {
            (0.0, None)
        }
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
