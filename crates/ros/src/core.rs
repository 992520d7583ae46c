//! The node's logic without the wire: messages in (each with the node's clock at arrival),
//! a command out at each tick, and every safety rule. `dds.rs` only moves messages.
//!
//! Safety rules (`docs/deploy.md`):
//! - no robot pose for longer than `pose_timeout` (by arrival time), no people message for
//!   longer than `people_timeout`, or no goal yet: a zero command;
//! - a message with a non-finite value, or stamped earlier than the last one on its topic,
//!   is dropped with a warning and changes nothing;
//! - within `goal_tolerance` of the goal: a zero command (arrived);
//! - an error from the policy: a zero command and a warning. Nothing here panics.

use groupnav_deploy::{Controller, Detection, Vec2};

use crate::msgs::{Header, Odometry, People, Pose, PoseArray, PoseStamped, Twist};

/// The node's parameters beyond the controller's (`docs/deploy.md` lists the defaults).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Safety {
    /// Seconds without a robot pose after which the command is zero.
    pub pose_timeout: f64,
    /// Seconds without a people message after which the command is zero.
    pub people_timeout: f64,
    /// Metres from the goal within which the robot stops.
    pub goal_tolerance: f64,
    /// Send (vx, vy) in the world frame instead of the robot's body frame.
    pub world_frame: bool,
    /// Take the robot's velocity in the observation from odometry (its twist, in the body
    /// frame) instead of the last unscaled command.
    pub measured_velocity: bool,
}

impl Default for Safety {
    fn default() -> Self {
        Self {
            pose_timeout: 0.5,
            people_timeout: 0.5,
            goal_tolerance: 0.3,
            world_frame: false,
            measured_velocity: false,
        }
    }
}

/// Why a message was dropped, or a tick gave zero.
#[derive(Debug, Clone, PartialEq)]
pub struct Warning(pub String);

impl std::fmt::Display for Warning {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str(&self.0)
    }
}

#[derive(Debug, Clone, Copy)]
struct RobotPose {
    arrived: f64,
    stamp: f64,
    position: Vec2,
    yaw: f64,
    /// The measured velocity (world frame), from odometry.
    velocity: Option<Vec2>,
}

#[derive(Debug, Clone)]
struct Seen {
    arrived: f64,
    stamp: f64,
    people: Vec<Detection>,
}

/// What a tick decided.
#[derive(Debug, Clone, PartialEq)]
pub enum Decision {
    /// The policy's command.
    Drive(Twist),
    /// A zero command, and why.
    Stop(Warning),
}

impl Decision {
    /// The message to send.
    pub fn twist(&self) -> Twist {
        match self {
            Decision::Drive(t) => *t,
            Decision::Stop(_) => Twist::default(),
        }
    }
}

/// The node's state between messages.
pub struct NodeCore {
    controller: Controller,
    safety: Safety,
    pose: Option<RobotPose>,
    seen: Option<Seen>,
    goal: Option<Vec2>,
    /// Names of `people_msgs` tracks, by id (their index here).
    names: Vec<String>,
    /// The stamp of the last state answered in lockstep.
    answered: Option<f64>,
}

impl NodeCore {
    /// A node acting with `controller` (whose goal waits for the first `goal_pose` unless
    /// `goal` is given).
    pub fn new(controller: Controller, safety: Safety, goal: Option<Vec2>) -> Self {
        Self {
            controller,
            safety,
            pose: None,
            seen: None,
            goal,
            names: Vec::new(),
            answered: None,
        }
    }

    /// The controller.
    pub fn controller(&self) -> &Controller {
        &self.controller
    }

    /// The robot's pose from a `PoseStamped` arriving at `now` (the node's clock, s).
    pub fn on_pose(&mut self, now: f64, msg: &PoseStamped) -> Result<(), Warning> {
        self.robot_pose(now, &msg.header, &msg.pose, None, "pose")
    }

    /// The robot's pose (and its velocity, for `measured_velocity`) from an `Odometry`
    /// arriving at `now`.
    pub fn on_odometry(&mut self, now: f64, msg: &Odometry) -> Result<(), Warning> {
        let v = msg.twist.twist.linear;
        self.robot_pose(
            now,
            &msg.header,
            &msg.pose.pose,
            Some(Vec2::new(v.x, v.y)),
            "odometry",
        )
    }

    fn robot_pose(
        &mut self,
        now: f64,
        header: &Header,
        pose: &Pose,
        body_velocity: Option<Vec2>,
        topic: &str,
    ) -> Result<(), Warning> {
        let (p, q) = (pose.position, pose.orientation);
        let v = body_velocity.unwrap_or(Vec2::ZERO);
        if ![p.x, p.y, q.x, q.y, q.z, q.w, v.x, v.y]
            .iter()
            .all(|v| v.is_finite())
        {
            return Err(Warning(format!(
                "{topic} dropped: non-finite value in ({}, {}) / ({}, {}, {}, {})",
                p.x, p.y, q.x, q.y, q.z, q.w
            )));
        }
        let stamp = stamp_or(header, now);
        if let Some(last) = self.pose
            && stamp < last.stamp
        {
            return Err(Warning(format!(
                "{topic} dropped: stamped {stamp:.3} s, before the last one ({:.3} s)",
                last.stamp
            )));
        }
        let yaw = q.yaw();
        let (s, c) = yaw.sin_cos();
        self.pose = Some(RobotPose {
            arrived: now,
            stamp,
            position: Vec2::new(p.x, p.y),
            yaw,
            // Body to world: rotate by the yaw.
            velocity: body_velocity.map(|b| Vec2::new(c * b.x - s * b.y, s * b.x + c * b.y)),
        });
        Ok(())
    }

    /// A goal (`goal_pose`).
    pub fn on_goal(&mut self, msg: &PoseStamped) -> Result<(), Warning> {
        let p = msg.pose.position;
        let goal = Vec2::new(p.x, p.y);
        self.controller
            .set_goal(goal)
            .map_err(|e| Warning(format!("goal dropped: {e}")))?;
        self.goal = Some(goal);
        Ok(())
    }

    /// Tracked people from a `PoseArray` (pose k is track k; velocities by differences).
    pub fn on_pose_array(&mut self, now: f64, msg: &PoseArray) -> Result<(), Warning> {
        let people = msg
            .poses
            .iter()
            .enumerate()
            .map(|(k, pose)| Detection {
                id: k as u64,
                position: Vec2::new(pose.position.x, pose.position.y),
                velocity: None,
            })
            .collect();
        self.people(now, &msg.header, people)
    }

    /// Tracked people from `people_msgs/People` (tracks by name, velocities as given).
    pub fn on_people(&mut self, now: f64, msg: &People) -> Result<(), Warning> {
        let people = msg
            .people
            .iter()
            .map(|p| Detection {
                id: self.id_of(&p.name),
                position: Vec2::new(p.position.x, p.position.y),
                velocity: Some(Vec2::new(p.velocity.x, p.velocity.y)),
            })
            .collect();
        self.people(now, &msg.header, people)
    }

    fn id_of(&mut self, name: &str) -> u64 {
        match self.names.iter().position(|n| n == name) {
            Some(k) => k as u64,
            None => {
                self.names.push(name.to_owned());
                (self.names.len() - 1) as u64
            }
        }
    }

    fn people(&mut self, now: f64, header: &Header, people: Vec<Detection>) -> Result<(), Warning> {
        if let Some(bad) = people
            .iter()
            .find(|d| !(d.position.is_finite() && d.velocity.is_none_or(|v| v.is_finite())))
        {
            return Err(Warning(format!(
                "people dropped: non-finite value for track {} ({}, {})",
                bad.id, bad.position.x, bad.position.y
            )));
        }
        let stamp = stamp_or(header, now);
        if let Some(last) = &self.seen
            && stamp < last.stamp
        {
            return Err(Warning(format!(
                "people dropped: stamped {stamp:.3} s, before the last message ({:.3} s)",
                last.stamp
            )));
        }
        self.seen = Some(Seen {
            arrived: now,
            stamp,
            people,
        });
        Ok(())
    }

    /// In lockstep (a simulation that waits for each command): whether a state to answer
    /// is in, i.e. a goal, and a robot pose and a people message with the same stamp, later
    /// than the last state answered. [`NodeCore::tick`] then answers it.
    pub fn lockstep_ready(&self) -> bool {
        if self.goal.is_none() {
            return false;
        }
        match (&self.pose, &self.seen) {
            (Some(p), Some(s)) => p.stamp == s.stamp && self.answered.is_none_or(|a| s.stamp > a),
            _ => false,
        }
    }

    /// The command at `now` (the node's clock, s).
    pub fn tick(&mut self, now: f64) -> Decision {
        self.answered = self.seen.as_ref().map(|s| s.stamp);
        let stop = |why: String| Decision::Stop(Warning(why));
        let Some(goal) = self.goal else {
            return stop("no goal yet (goal_pose)".to_owned());
        };
        let Some(pose) = self.pose else {
            return stop("no robot pose yet".to_owned());
        };
        if now - pose.arrived > self.safety.pose_timeout {
            return stop(format!(
                "no robot pose for {:.2} s (timeout {} s)",
                now - pose.arrived,
                self.safety.pose_timeout
            ));
        }
        let Some(seen) = &self.seen else {
            return stop("no people message yet".to_owned());
        };
        if now - seen.arrived > self.safety.people_timeout {
            return stop(format!(
                "no people message for {:.2} s (timeout {} s)",
                now - seen.arrived,
                self.safety.people_timeout
            ));
        }
        if (goal - pose.position).length() <= self.safety.goal_tolerance {
            return stop("at the goal".to_owned());
        }
        if self.safety.measured_velocity
            && let Some(v) = pose.velocity
            && let Err(e) = self.controller.set_robot_velocity(v)
        {
            return stop(format!("the robot's velocity: {e}"));
        }
        // The people's stamp is the tracker's time: a tick without a new people message
        // repeats the last command (the controller's rule for repeated timestamps).
        let v = match self
            .controller
            .update(seen.stamp, pose.position, &seen.people)
        {
            Ok(v) => v,
            Err(e) => return stop(format!("the policy failed: {e}")),
        };
        let v = if self.safety.world_frame {
            v
        } else {
            let (s, c) = pose.yaw.sin_cos();
            Vec2::new(c * v.x + s * v.y, -s * v.x + c * v.y)
        };
        let mut twist = Twist::default();
        twist.linear.x = v.x;
        twist.linear.y = v.y;
        Decision::Drive(twist)
    }
}

/// A header's stamp in seconds, or `now` where the publisher left it zero.
fn stamp_or(header: &Header, now: f64) -> f64 {
    if header.stamp.is_zero() {
        now
    } else {
        header.stamp.seconds()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::msgs::{Person, Point, Quaternion, Time};
    use crowdnav::EnvConfig;
    use groupnav_deploy::ControllerConfig;

    /// A node with the straight robot (full speed at the goal), so commands are known.
    fn node(safety: Safety) -> NodeCore {
        let choice = eval::Choice::parse("straight", &EnvConfig::paper()).unwrap();
        let ctl = Controller::new(
            choice,
            EnvConfig::paper(),
            Vec2::ZERO,
            ControllerConfig::default(),
        )
        .unwrap();
        NodeCore::new(ctl, safety, None)
    }

    fn pose(t: f64, x: f64, y: f64, yaw: f64) -> PoseStamped {
        let mut p = PoseStamped::default();
        p.header.stamp = Time::from_seconds(t);
        p.pose.position = Point { x, y, z: 0.0 };
        p.pose.orientation = Quaternion::from_yaw(yaw);
        p
    }

    fn people(t: f64, xs: &[(f64, f64)]) -> PoseArray {
        let mut a = PoseArray::default();
        a.header.stamp = Time::from_seconds(t);
        a.poses = xs
            .iter()
            .map(|&(x, y)| Pose {
                position: Point { x, y, z: 0.0 },
                ..Pose::default()
            })
            .collect();
        a
    }

    fn stopped_because(d: Decision, why: &str) {
        match d {
            Decision::Stop(w) => assert!(w.0.contains(why), "{w} (wanted {why})"),
            Decision::Drive(t) => panic!("drove {t:?}, wanted a stop: {why}"),
        }
    }

    #[test]
    fn it_stops_until_it_has_a_goal_a_pose_and_people() {
        let mut n = node(Safety::default());
        stopped_because(n.tick(0.0), "no goal");
        n.on_goal(&pose(0.0, 0.0, 4.0, 0.0)).unwrap();
        stopped_because(n.tick(0.0), "no robot pose");
        n.on_pose(0.0, &pose(1.0, 0.0, -4.0, 0.0)).unwrap();
        stopped_because(n.tick(0.1), "no people");
        n.on_pose_array(0.1, &people(1.0, &[(3.0, 0.0)])).unwrap();
        let d = n.tick(0.2);
        assert!(matches!(d, Decision::Drive(_)), "{d:?}");
    }

    #[test]
    fn body_frame_scale_and_world_frame() {
        for world_frame in [false, true] {
            let mut n = node(Safety {
                world_frame,
                ..Safety::default()
            });
            n.on_goal(&pose(0.0, 0.0, 4.0, 0.0)).unwrap();
            // Facing +y (yaw π/2): the goal is straight ahead.
            n.on_pose(0.0, &pose(1.0, 0.0, -4.0, std::f64::consts::FRAC_PI_2))
                .unwrap();
            n.on_pose_array(0.0, &people(1.0, &[(3.0, 0.0)])).unwrap();
            let t = n.tick(0.1).twist();
            let (want_x, want_y) = if world_frame { (0.0, 0.5) } else { (0.5, 0.0) };
            assert!(
                (t.linear.x - want_x).abs() < 1e-12 && (t.linear.y - want_y).abs() < 1e-12,
                "{t:?}"
            );
            assert_eq!(t.angular, Point::default());
        }
    }

    #[test]
    fn timeouts_and_arrival_stop_it() {
        let mut n = node(Safety::default());
        n.on_goal(&pose(0.0, 0.0, 4.0, 0.0)).unwrap();
        n.on_pose(0.0, &pose(1.0, 0.0, -4.0, 0.0)).unwrap();
        n.on_pose_array(0.0, &people(1.0, &[(3.0, 0.0)])).unwrap();
        assert!(matches!(n.tick(0.4), Decision::Drive(_)));
        stopped_because(n.tick(0.6), "no robot pose for 0.60 s");
        n.on_pose(0.7, &pose(1.7, 0.0, -3.0, 0.0)).unwrap();
        stopped_because(n.tick(0.7), "no people message for 0.70 s");
        n.on_pose_array(0.7, &people(1.7, &[(3.0, 0.0)])).unwrap();
        assert!(matches!(n.tick(0.7), Decision::Drive(_)));
        n.on_pose(0.8, &pose(1.8, 0.1, 3.8, 0.0)).unwrap();
        stopped_because(n.tick(0.8), "at the goal");
    }

    #[test]
    fn bad_and_late_messages_are_dropped() {
        let mut n = node(Safety::default());
        n.on_goal(&pose(0.0, 0.0, 4.0, 0.0)).unwrap();
        n.on_pose(0.0, &pose(2.0, 0.0, -4.0, 0.0)).unwrap();
        n.on_pose_array(0.0, &people(2.0, &[(3.0, 0.0)])).unwrap();
        let before = n.tick(0.1);
        let w = n.on_pose(0.2, &pose(2.5, f64::NAN, 0.0, 0.0)).unwrap_err();
        assert!(w.0.contains("non-finite"), "{w}");
        let w = n.on_pose(0.2, &pose(1.0, 0.0, 0.0, 0.0)).unwrap_err();
        assert!(w.0.contains("before the last one"), "{w}");
        let w = n
            .on_pose_array(0.2, &people(1.5, &[(3.0, 0.0)]))
            .unwrap_err();
        assert!(w.0.contains("before the last"), "{w}");
        let w = n
            .on_pose_array(0.2, &people(2.5, &[(f64::INFINITY, 0.0)]))
            .unwrap_err();
        assert!(w.0.contains("non-finite"), "{w}");
        let mut bad_goal = pose(0.0, 0.0, 0.0, 0.0);
        bad_goal.pose.position.x = f64::NAN;
        assert!(n.on_goal(&bad_goal).is_err());
        // Nothing changed: the same command.
        assert_eq!(n.tick(0.3), before);
    }

    #[test]
    fn people_are_tracked_by_name() {
        let mut n = node(Safety::default());
        let person = |name: &str, x: f64| Person {
            name: name.to_owned(),
            position: Point { x, y: 0.0, z: 0.0 },
            velocity: Point {
                x: 0.5,
                y: 0.0,
                z: 0.0,
            },
            ..Person::default()
        };
        let mut msg = People::default();
        msg.header.stamp = Time::from_seconds(1.0);
        msg.people = vec![person("bob", 1.0), person("ann", 2.0)];
        n.on_people(0.0, &msg).unwrap();
        msg.header.stamp = Time::from_seconds(2.0);
        msg.people = vec![person("ann", 2.5), person("cy", 0.0), person("bob", 1.5)];
        n.on_people(1.0, &msg).unwrap();
        assert_eq!(n.names, vec!["bob", "ann", "cy"]);
        let ids: Vec<u64> = n
            .seen
            .as_ref()
            .unwrap()
            .people
            .iter()
            .map(|d| d.id)
            .collect();
        assert_eq!(ids, vec![1, 2, 0]);
        assert!(
            n.seen
                .as_ref()
                .unwrap()
                .people
                .iter()
                .all(|d| d.velocity == Some(Vec2::new(0.5, 0.0)))
        );
    }
}
