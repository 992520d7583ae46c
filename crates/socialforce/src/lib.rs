//! `socialforce`: a group social force pedestrian simulator, step for step equal to
//! PySocialForce 1.1.2 (its `pysocialforce` profile, 55–112× faster than the package for
//! 5–10 agents), with a `corrected` profile about 200× faster.
//!
//! Layer 1 of groupnav: it depends only on `crowd-geom` and `groupnav-files` (its config
//! file), never on the environment, the
//! networks, candle or the file system (except [`SocialForceConfig::from_toml_file`]).
//! Two [`Profile`]s: `pysocialforce` copies the package with its quirks, `corrected` makes
//! every config value count and fixes its bugs (see `docs/socialforce.md`).
//!
//! ```
//! use socialforce::{Agent, Sim, SocialForceConfig, Vec2};
//!
//! let agents = [
//!     Agent::new(Vec2::new(0.0, 0.0), Vec2::new(1.0, 0.0), Vec2::new(10.0, 0.0)),
//!     Agent::new(Vec2::new(10.0, 0.3), Vec2::new(-1.0, 0.0), Vec2::new(0.0, 0.3)),
//!     Agent::new(Vec2::new(0.0, 1.0), Vec2::new(1.0, 0.0), Vec2::new(10.0, 1.0)),
//! ];
//! let groups = [vec![0, 2]]; // agents 0 and 2 walk together
//! let mut sim = Sim::new(SocialForceConfig::default(), &agents, &groups, &[]).unwrap();
//! sim.step_n(50);
//! assert!(sim.positions()[0].x > 8.0);
//! println!("social force on agent 1: {:?}", sim.forces().social[1]);
//! ```
#![warn(missing_docs)]

mod config;
mod error;
mod forces;
mod numerics;
mod replay;
pub mod scenarios;
mod sim;

pub use config::{
    DesiredForceConfig, FactorConfig, GazeConfig, GroupRepulsiveConfig, NeighbourSearch,
    ObstacleForceConfig, Profile, SceneConfig, SocialForceConfig, SocialTermConfig,
};
pub use crowd_geom::{Real, Segment, Vec2};
pub use error::{Error, Result};
pub use replay::{ReplayInputs, ReplayScenario};
pub use sim::{Agent, Forces, MAX_WALL_POINTS, Sim, check_obstacles, social_force_pair};
