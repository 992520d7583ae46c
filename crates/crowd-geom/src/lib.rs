//! `crowd-geom`: the 2D geometry that the groupnav simulator, environment and metrics share.
//!
//! Layer 0 of the groupnav workspace: it depends on no other workspace crate and never on
//! candle, files or randomness.
//! Everything is in [`Real`] (`f64`) on [`Vec2`] (glam's `DVec2`), the single float alias
//! of the workspace, so that precision can change in one place.
//!
//! Kernels are named `<op>_<a>_<b>` (parry's convention) and every degenerate input
//! (no point, one point, two points, collinear or repeated points) has a defined answer:
//!
//! ```
//! use crowd_geom::{ConvexHull, Vec2, distance_point_segment};
//!
//! let hull = ConvexHull::from_points(&[
//!     Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0), Vec2::new(0.0, 2.0), Vec2::new(0.5, 0.5),
//! ]);
//! assert_eq!(hull.vertices().len(), 3);
//! assert_eq!(hull.distance_to_point(Vec2::new(0.2, 0.2)), 0.0); // inside
//! assert!((hull.distance_to_point(Vec2::new(3.0, 0.0)) - 1.0).abs() < 1e-12);
//! let d = distance_point_segment(Vec2::new(1.0, 1.0), Vec2::new(0.0, 0.0), Vec2::new(2.0, 0.0));
//! assert!((d - 1.0).abs() < 1e-12);
//! ```
#![warn(missing_docs)]

mod cell_layout;
mod clearance;
mod grid;
mod hull;
mod segment;
mod swept;

pub use cell_layout::CellLayout;
pub use clearance::ClearanceMap;
pub use grid::{GridScratch, SegmentGrid};
pub use hull::{ConvexHull, area_polygon, distance_point_polygon, point_in_polygon};
pub use segment::{
    Segment, closest_point_segment, distance_point_segment, distance_segment_segment,
    intersect_segment_segment, sample_count_pysocialforce, sample_segment_pysocialforce,
};
pub use swept::{closest_approach_discs, min_distance_moving_points};

/// The scalar type of every simulation, environment and metric computation (see
/// `docs/ARCHITECTURE.md`, "float policy").
pub type Real = f64;

/// A 2D vector or point, in metres (positions) or metres per second (velocities).
pub type Vec2 = glam::DVec2;
