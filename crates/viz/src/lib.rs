//! `groupnav-viz`: the figures of groupnav trials, drawn with plotters and an embedded
//! font (no system font needed): one frame of a trial (the animations of
//! `cargo xtask render`, the Python environment's `rgb_array`), whole trials (`trials`:
//! paths, the side-by-side pair with its time series, animations), a scene before it runs
//! (`scene`), the world chart, group colours and hull outlines they share, and the
//! training curves of a run's `log.csv` (`curve`). Every figure of groupnav is drawn here.
//!
//! Layer 4 (beside `ppo` and `baselines`): it depends on `eval`'s trials, `crowdnav` and
//! `crowd-geom`.
#![warn(missing_docs)]

pub mod chart;
pub mod curve;
pub mod frame;
pub mod scene;
pub mod trials;

pub use chart::{draw_walls, group_colour, hull_ring, register_font, walls_extent, world_chart};
pub use frame::{attention_share, draw_frame, extent, frame_rgb};
pub use scene::draw_scene;
pub use trials::draw_trials;

/// Why a figure could not be drawn (plotters' message).
#[derive(Debug, thiserror::Error)]
#[error("cannot draw: {0}")]
pub struct Error(pub String);

/// Result alias of this crate.
pub type Result<T, E = Error> = std::result::Result<T, E>;

/// Wraps any drawing error.
pub fn draw_error(e: impl std::fmt::Display) -> Error {
    Error(e.to_string())
}
