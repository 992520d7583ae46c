//! The six forces of the extended social force model, each evaluated on one state.
//!
//! Every function writes one force per agent into a caller-owned slice (factors applied), so
//! that the simulator can keep each force apart for inspection and never allocates while
//! stepping.
//! Where the two profiles compute a force differently there are two functions, named after
//! the profile.

pub(crate) mod desired;
pub(crate) mod group;
pub(crate) mod obstacle;
pub(crate) mod social;

use crate::{Real, Vec2};

/// PySocialForce's `stateutils.normalize` for one vector: its unit direction and its norm,
/// with direction `(0, 0)` for the zero vector.
///
/// The norm is `hypot`, which matches the package's BLAS `dnrm2` in 99.98 % of cases where a
/// plain `sqrt(x² + y²)` matches only 84 %.
#[inline]
pub(crate) fn normalize(v: Vec2) -> (Vec2, Real) {
    let norm = v.x.hypot(v.y);
    if norm == 0.0 {
        (Vec2::ZERO, norm)
    } else {
        (Vec2::new(v.x / norm, v.y / norm), norm)
    }
}

/// numpy's `sign`: −1, 0 or +1, and NaN for NaN (unlike `f64::signum`, which gives ±1 for ±0).
#[inline]
pub(crate) fn np_sign(x: Real) -> Real {
    if x > 0.0 {
        1.0
    } else if x < 0.0 {
        -1.0
    } else if x == 0.0 {
        0.0
    } else {
        Real::NAN
    }
}
