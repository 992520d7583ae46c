//! The paper's hardware path in one object: timestamped poses in, the velocity command
//! out (Section V: poses from motion capture, velocities by finite differences, the
//! policy's `(vx, vy)` times a speed scale).

use crowdnav::{EnvConfig, Vec2, WallConfig};
use eval::{Agent, Choice};

use crate::error::{Error, Result};
use crate::observed::{check_map, command, model_rows, observed_env, reads_nearest};
use crate::tracker::{Detection, Track, Tracker, TrackerConfig};

/// A controller's parameters (`docs/deploy.md`).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ControllerConfig {
    /// The command sent is the policy's velocity times this, in (0, 1] (the paper: 0.5).
    pub speed_scale: f64,
    /// How pedestrians are tracked.
    pub tracker: TrackerConfig,
}

impl Default for ControllerConfig {
    fn default() -> Self {
        Self {
            speed_scale: 0.5,
            tracker: TrackerConfig::default(),
        }
    }
}

/// Turns timestamped poses into velocity commands.
///
/// The observation the policy reads is built as in training: the robot's own velocity is
/// its last *unscaled* command (the holonomic robot moves at its action), whatever speed
/// scale the robot runs at; when more pedestrians are in view than the model reads, the
/// nearest ones (ties by the order given), in the order given; with nobody in view the
/// paper's networks head for the goal at up to 1 m/s (they need a pedestrian), while a
/// wall-aware network or a built-in robot acts on the empty view. Walls come as a static
/// map ([`Controller::set_walls`], world frame), seen only by a model that sees walls.
pub struct Controller {
    choice: Choice,
    agent: Agent,
    env: EnvConfig,
    rows: usize,
    nearest: bool,
    goal: Vec2,
    speed_scale: f64,
    tracker: Tracker,
    robot_velocity: Vec2,
    last: Vec2,
}

impl Controller {
    /// A controller acting with `choice` in worlds of `env`, heading for `goal`.
    pub fn new(choice: Choice, env: EnvConfig, goal: Vec2, cfg: ControllerConfig) -> Result<Self> {
        if !(cfg.speed_scale > 0.0 && cfg.speed_scale <= 1.0) {
            return Err(Error::Parameter {
                name: "speed_scale",
                value: cfg.speed_scale,
                expected: "must be in (0, 1]",
            });
        }
        check_point("goal", goal)?;
        if env.has_walls() && !choice.sees_walls() {
            return Err(Error::Observation(format!(
                "`{}` cannot see walls and the world has {} of them; give it a world without walls, or use a wall-aware model",
                choice.name(),
                env.scene.walls.len()
            )));
        }
        Ok(Self {
            rows: model_rows(&choice, &env),
            nearest: reads_nearest(&choice),
            agent: choice.make(),
            choice,
            env,
            goal,
            speed_scale: cfg.speed_scale,
            tracker: Tracker::new(cfg.tracker)?,
            robot_velocity: Vec2::ZERO,
            last: Vec2::ZERO,
        })
    }

    /// The policy it acts with.
    pub fn choice(&self) -> &Choice {
        &self.choice
    }

    /// How many pedestrians the model reads.
    pub fn rows(&self) -> usize {
        self.rows
    }

    /// The goal (world frame).
    pub fn goal(&self) -> Vec2 {
        self.goal
    }

    /// A new goal (a `goal_pose` message); tracks and the robot's velocity stay.
    pub fn set_goal(&mut self, goal: Vec2) -> Result<()> {
        check_point("goal", goal)?;
        self.goal = goal;
        Ok(())
    }

    /// The static map: walls as polylines in the world frame (replacing the world's own).
    /// A model that cannot see walls refuses a map with any; a bad wall is an error that
    /// names it, and changes nothing.
    pub fn set_walls(&mut self, walls: Vec<WallConfig>) -> Result<()> {
        check_map(&self.choice, &walls)?;
        self.env.scene.walls = walls;
        Ok(())
    }

    /// The robot's velocity as the next observation will carry it (world frame, m/s):
    /// normally the last unscaled command; a measured one (odometry) may replace it, as
    /// the simulation in the loop does.
    pub fn set_robot_velocity(&mut self, v: Vec2) -> Result<()> {
        check_point("robot velocity", v)?;
        self.robot_velocity = v;
        Ok(())
    }

    /// The pedestrian tracks.
    pub fn tracker(&self) -> &Tracker {
        &self.tracker
    }

    /// The last command returned (scaled).
    pub fn last_command(&self) -> Vec2 {
        self.last
    }

    /// The command (m/s, world frame, scaled) for the poses seen at time `t`: the robot's
    /// position and the pedestrians in view. A repeated or earlier timestamp returns the
    /// last command and changes nothing; bad input is an error and changes nothing.
    pub fn update(&mut self, t: f64, robot: Vec2, seen: &[Detection]) -> Result<Vec2> {
        if self.tracker.time().is_some_and(|last| t <= last) {
            return Ok(self.last);
        }
        check_point("robot position", robot)?;
        let Some(tracks) = self.tracker.update(t, seen)? else {
            return Ok(self.last);
        };
        let v = if tracks.is_empty() && !self.nearest {
            let d = self.goal - robot;
            let n = (d.x * d.x + d.y * d.y).sqrt();
            if n > 0.0 {
                Vec2::new(d.x / n * n.min(1.0), d.y / n * n.min(1.0))
            } else {
                Vec2::ZERO
            }
        } else {
            let humans = nearest(&tracks, robot, self.rows);
            let env = observed_env(
                &self.env,
                self.rows,
                self.nearest,
                (robot, self.robot_velocity),
                self.goal,
                &humans,
            )?;
            command(&mut self.agent, &env)?
        };
        self.robot_velocity = v;
        self.last = v * self.speed_scale;
        Ok(self.last)
    }
}

/// The `rows` tracks nearest `robot` (a stable sort: ties by the order given), kept in the
/// order given, as `(position, velocity)`.
fn nearest(tracks: &[Track], robot: Vec2, rows: usize) -> Vec<(Vec2, Vec2)> {
    let all = || tracks.iter().map(|t| (t.position, t.velocity));
    if tracks.len() <= rows {
        return all().collect();
    }
    let dist = |t: &Track| {
        let d = t.position - robot;
        (d.x * d.x + d.y * d.y).sqrt()
    };
    let mut order: Vec<usize> = (0..tracks.len()).collect();
    order.sort_by(|&a, &b| dist(&tracks[a]).total_cmp(&dist(&tracks[b])));
    let mut keep = order[..rows].to_vec();
    keep.sort_unstable();
    keep.iter()
        .map(|&k| (tracks[k].position, tracks[k].velocity))
        .collect()
}

fn check_point(what: &str, p: Vec2) -> Result<()> {
    for (axis, value) in [("x", p.x), ("y", p.y)] {
        if !value.is_finite() {
            return Err(Error::NonFinite {
                what: format!("{what} {axis}"),
                value,
            });
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn model() -> Choice {
        let path = concat!(
            env!("CARGO_MANIFEST_DIR"),
            "/../../models/group_aware.safetensors"
        );
        Choice::parse(&format!("learned={path}"), &EnvConfig::paper()).unwrap()
    }

    fn at(id: u64, x: f64, y: f64) -> Detection {
        Detection {
            id,
            position: Vec2::new(x, y),
            velocity: None,
        }
    }

    #[test]
    fn a_replayed_episode_commands_what_the_environment_did() {
        // The paper's world, single/5: the environment's own states as pose logs.
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 5;
        cfg.humans.grouping = crowdnav::Grouping::Single;
        let choice = model();
        let mut env = crowdnav::Env::new(cfg.clone(), 3).unwrap();
        env.reset(1).unwrap();
        let mut agent = choice.make();
        let mut ctl = Controller::new(
            choice,
            EnvConfig::paper(),
            env.robot().goal,
            ControllerConfig {
                speed_scale: 1.0,
                ..ControllerConfig::default()
            },
        )
        .unwrap();
        let mut steps = 0;
        loop {
            let humans = &env.sim().positions()[..5];
            let seen: Vec<Detection> = humans
                .iter()
                .enumerate()
                .map(|(i, p)| at(i as u64, p.x, p.y))
                .collect();
            let got = ctl.update(env.time(), env.robot().position, &seen).unwrap();
            // The environment's command from its own state, through the same observation.
            let obs: Vec<(Vec2, Vec2)> = humans
                .iter()
                .zip(env.sim().velocities())
                .map(|(p, v)| (*p, *v))
                .collect();
            let r = env.robot();
            let probe = observed_env(
                &EnvConfig::paper(),
                5,
                false,
                (r.position, r.velocity),
                r.goal,
                &obs,
            )
            .unwrap();
            let want = command(&mut agent, &probe).unwrap();
            if steps > 0 {
                // From the second step on the differences are the simulator's velocities.
                assert!(
                    (got - want).length() < 1e-9,
                    "step {steps}: {got} vs {want}"
                );
            }
            let step = env.step(crowdnav::Action::Velocity(got)).unwrap();
            steps += 1;
            if step.outcome.is_some() || steps > 200 {
                break;
            }
        }
        assert!(steps > 10);
    }

    #[test]
    fn scale_frame_repeats_and_an_empty_view() {
        let mut ctl = Controller::new(
            model(),
            EnvConfig::paper(),
            Vec2::new(0.0, 4.0),
            ControllerConfig::default(),
        )
        .unwrap();
        let first = ctl
            .update(0.0, Vec2::new(0.0, -4.0), &[at(1, 1.0, 0.0)])
            .unwrap();
        assert!(first.length() <= 0.5 + 1e-12, "scaled by 0.5: {first}");
        assert_eq!(ctl.update(0.0, Vec2::new(9.0, 9.0), &[]).unwrap(), first);
        let free = ctl.update(1.0, Vec2::new(0.0, 3.5), &[]).unwrap();
        assert_eq!(
            free,
            Vec2::new(0.0, 0.25),
            "0.5 m short: half speed, scaled"
        );
        assert!(ctl.update(2.0, Vec2::new(f64::NAN, 0.0), &[]).is_err());
        assert_eq!(ctl.last_command(), free);
        for scale in [0.0, 1.5, f64::NAN] {
            let cfg = ControllerConfig {
                speed_scale: scale,
                ..ControllerConfig::default()
            };
            assert!(Controller::new(model(), EnvConfig::paper(), Vec2::ZERO, cfg).is_err());
        }
    }

    #[test]
    fn the_nearest_pedestrians_in_the_order_given() {
        let tracks: Vec<Track> = [5.0, 1.0, 3.0, 1.0, 0.5]
            .iter()
            .map(|&x| Track {
                t: 0.0,
                position: Vec2::new(x, 0.0),
                velocity: Vec2::new(x, 1.0),
            })
            .collect();
        let kept = nearest(&tracks, Vec2::ZERO, 3);
        let xs: Vec<f64> = kept.iter().map(|h| h.0.x).collect();
        assert_eq!(xs, vec![1.0, 1.0, 0.5]);
        assert_eq!(nearest(&tracks, Vec2::ZERO, 9).len(), 5);
    }
}
