//! Observations: the paper's raw states (Ped_i and Rob) and SARL's robot-centric rotated
//! joint state (CrowdNav's `rotate`), written into caller-owned `f32` buffers.

use crate::{Real, Vec2};

/// Length of the robot's raw state `[px, py, vx, vy, r, gx, gy, v_pref, θ]`.
pub const ROBOT_STATE_LEN: usize = 9;
/// Length of a pedestrian's raw state `[px, py, vx, vy, r]`.
pub const HUMAN_STATE_LEN: usize = 5;
/// Length of one row of the rotated joint state.
pub const JOINT_STATE_LEN: usize = 13;
/// Of which the first are the robot's own features, repeated on every row.
pub const SELF_STATE_LEN: usize = 6;

/// The robot's full state.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct RobotState {
    /// Position (m).
    pub position: Vec2,
    /// Velocity (m/s).
    pub velocity: Vec2,
    /// Radius (m).
    pub radius: Real,
    /// Goal (m).
    pub goal: Vec2,
    /// Preferred speed (m/s).
    pub v_pref: Real,
    /// Heading (rad); constant π/2 for the holonomic robot.
    pub theta: Real,
}

impl RobotState {
    /// Writes `[px, py, vx, vy, r, gx, gy, v_pref, θ]`.
    pub fn write_raw(&self, out: &mut [f32]) {
        let v = [
            self.position.x,
            self.position.y,
            self.velocity.x,
            self.velocity.y,
            self.radius,
            self.goal.x,
            self.goal.y,
            self.v_pref,
            self.theta,
        ];
        for (o, x) in out[..ROBOT_STATE_LEN].iter_mut().zip(v) {
            *o = x as f32;
        }
    }
}

/// The robot-centric frame of one observation: x-axis from the robot towards its goal.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct RobotFrame {
    cos: Real,
    sin: Real,
    goal_dist: Real,
}

impl RobotFrame {
    /// The frame of `robot` (CrowdNav's `rot = atan2(gy − py, gx − px)`, taken as the unit
    /// vector itself: no trigonometry; the identity frame when the robot is on its goal).
    pub fn new(robot: &RobotState) -> Self {
        let to_goal = robot.goal - robot.position;
        let goal_dist = to_goal.length();
        let (cos, sin) = if goal_dist > 0.0 {
            (to_goal.x / goal_dist, to_goal.y / goal_dist)
        } else {
            (1.0, 0.0)
        };
        Self {
            cos,
            sin,
            goal_dist,
        }
    }

    /// The frame of `robot` with its x-axis along the unit vector `direction` (a way round
    /// the walls, [`crate::Env::guided_frame`]) and the paper's goal distance.
    pub fn along(robot: &RobotState, direction: Vec2) -> Self {
        Self {
            cos: direction.x,
            sin: direction.y,
            goal_dist: (robot.goal - robot.position).length(),
        }
    }

    /// `v` (a world-frame vector) in this frame.
    #[inline]
    pub(crate) fn turn(&self, v: Vec2) -> Vec2 {
        Vec2::new(
            v.x * self.cos + v.y * self.sin,
            v.y * self.cos - v.x * self.sin,
        )
    }
}

/// CrowdNav's `rotate` for a holonomic robot: the 13 features of one (robot, pedestrian) row
/// in the frame whose x-axis points from the robot to its goal.
///
/// Order: `dg, v_pref, θ' (0 for holonomic), r, vx', vy', px1', py1', vx1', vy1', r1, da,
/// r + r1`.
pub fn rotate(
    robot: &RobotState,
    human_pos: Vec2,
    human_vel: Vec2,
    human_radius: Real,
    out: &mut [f32],
) {
    rotate_in(
        &RobotFrame::new(robot),
        robot,
        human_pos,
        human_vel,
        human_radius,
        out,
    );
}

/// [`rotate`] in a precomputed frame (one frame serves every row of an observation).
pub fn rotate_in(
    frame: &RobotFrame,
    robot: &RobotState,
    human_pos: Vec2,
    human_vel: Vec2,
    human_radius: Real,
    out: &mut [f32],
) {
    let v = frame.turn(robot.velocity);
    let rel = human_pos - robot.position;
    let p1 = frame.turn(rel);
    let v1 = frame.turn(human_vel);
    let row = [
        frame.goal_dist,
        robot.v_pref,
        0.0,
        robot.radius,
        v.x,
        v.y,
        p1.x,
        p1.y,
        v1.x,
        v1.y,
        human_radius,
        rel.length(),
        robot.radius + human_radius,
    ];
    for (o, x) in out[..JOINT_STATE_LEN].iter_mut().zip(row) {
        *o = x as f32;
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rotate_against_hand_computed_values() {
        // Goal straight up: rot = π/2, so world (x, y) becomes (y, −x).
        let robot = RobotState {
            position: Vec2::new(0.0, -4.0),
            velocity: Vec2::new(0.5, 1.0),
            radius: 0.3,
            goal: Vec2::new(0.0, 4.0),
            v_pref: 1.0,
            theta: std::f64::consts::FRAC_PI_2,
        };
        let mut row = [0f32; 13];
        rotate(
            &robot,
            Vec2::new(1.0, -2.0),
            Vec2::new(-1.0, 0.0),
            0.3,
            &mut row,
        );
        let want = [
            8.0,
            1.0,
            0.0,
            0.3,
            1.0,
            -0.5,
            2.0,
            -1.0,
            0.0,
            1.0,
            0.3,
            5f32.sqrt(),
            0.6,
        ];
        for (k, (g, w)) in row.iter().zip(want).enumerate() {
            assert!((g - w).abs() < 1e-6, "feature {k}: {g} vs {w}");
        }
        // Goal to the left (rot = π): x flips, y flips.
        let robot = RobotState {
            goal: Vec2::new(-8.0, -4.0),
            ..robot
        };
        rotate(&robot, Vec2::new(1.0, -4.0), Vec2::ZERO, 0.3, &mut row);
        assert!(
            (row[6] + 1.0).abs() < 1e-6 && row[7].abs() < 1e-6,
            "{row:?}"
        );
        assert!(
            (row[4] + 0.5).abs() < 1e-6 && (row[5] + 1.0).abs() < 1e-6,
            "{row:?}"
        );
    }
}
