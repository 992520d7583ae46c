//! groupnav on a robot: what a controller does between a tracker's poses and a velocity
//! command, in one implementation that the ROS 2 node (`groupnav-ros`) and the Python
//! `groupnav.deploy.Controller` both call, so the two cannot drift.
//!
//! - [`Tracker`]: pedestrians' velocities by finite differences of timestamped positions
//!   (optionally smoothed), appearances, dropouts and repeated timestamps.
//! - [`observed_env`] / [`command`]: an environment put in an observed world-frame state and
//!   the command a policy gives there, by the very code the evaluation acts with.
//! - [`Controller`]: the two together, the paper's speed scale, and the robot's own velocity
//!   as the policy saw it in training (its last unscaled command).
//!
//! `docs/deploy.md` states every rule.

mod controller;
mod error;
mod observed;
mod tracker;

pub use controller::{Controller, ControllerConfig};
pub use error::{Error, Result};
pub use observed::{check_map, command, model_rows, observed_env, reads_nearest};
pub use tracker::{Detection, Track, Tracker, TrackerConfig};

pub use crowdnav::Vec2;
