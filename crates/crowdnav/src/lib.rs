//! `crowdnav`: the group crossing environment of the paper, a CrowdNav-style gym
//! environment with pedestrian groups simulated by `socialforce`.
//!
//! Layer 2 of groupnav: it depends on `crowd-geom`, `socialforce` and `groupnav-files`
//! (its config file) only, and never on candle or the policy crates; observations leave it
//! as `f32` buffers written through [`InputLayout`], and many environments step together in
//! [`VecEnv`].
//!
//! ```
//! use crowdnav::{Action, Env, EnvConfig};
//!
//! let mut env = Env::new(EnvConfig::default(), 0).unwrap();
//! let up = env.action_space().nearest(crowdnav::Vec2::new(0.0, 1.0)); // full speed to the goal
//! loop {
//!     let step = env.step(Action::Discrete(up)).unwrap();
//!     if let Some(outcome) = step.outcome {
//!         println!("episode ended: {outcome:?} after {} s", env.time());
//!         break;
//!     }
//! }
//! ```
#![warn(missing_docs)]

mod action;
mod cells;
mod config;
pub mod dynamics;
mod env;
mod error;
pub mod guide;
pub mod input;
mod lookahead;
mod obs;
pub mod policies;
mod record;
mod reward;
mod scenario;
mod scripted;
pub mod seed;
pub mod sensing;
pub mod suite;
mod traffic;
mod vec_env;
mod walls;

pub use action::{Action, ActionSpace, clip_velocity};
pub use config::{
    ActionConfig, CollisionTest, Dynamics, EnvConfig, Grouping, HumanConfig, Layout, RewardConfig,
    RobotConfig, ScenarioKind, SceneConfig, SpeedSpacing,
};
pub use crowd_geom::{Real, Vec2};
pub use env::{Env, Hit, Outcome, Step};
pub use error::{Error, Result};
pub use input::{InputKind, InputLayout, InputScratch};
pub use lookahead::{Lookahead, Propagation};
pub use obs::{
    HUMAN_STATE_LEN, JOINT_STATE_LEN, ROBOT_STATE_LEN, RobotFrame, RobotState, SELF_STATE_LEN,
    rotate, rotate_in,
};
pub use record::StepRecord;
pub use reward::RewardTerms;
pub use scenario::{PedPlan, Scene, sample_group_sizes, sample_scene};
pub use scripted::{PedestrianEntry, Place, RobotPlan, ScenarioSpec};
pub use sensing::{SensedPiece, SensingScratch, WALL_PIECE, WALL_RANGE, WallFrame};
pub use vec_env::{Autoreset, Transition, VecEnv};
pub use walls::{WallConfig, Walls};
