//! The six forces of the extended social force model, each evaluated on one state.
//!
//! Every function writes one force per agent into a caller-owned slice (factors applied), so
//! that the simulator can keep each force apart for inspection and never allocates while
//! stepping.
//! Where the two profiles compute a force differently there are two functions, named after
//! the profile.

pub(crate) mod cells;
pub(crate) mod desired;
pub(crate) mod group;
pub(crate) mod obstacle;
pub(crate) mod social;
pub(crate) mod wall_cells;

use crate::{Real, Vec2};

/// PySocialForce's `stateutils.normalize` for one vector: its unit direction and its norm,
/// with direction `(0, 0)` for the zero vector.
///
/// The norm is `hypot`, which matches the package's BLAS `dnrm2` (`sqrtl(x² + y²)` in
/// 80-bit precision) in 99.98 % of cases where a plain `sqrt(x² + y²)` matches only 84 %;
/// the last bit decides the sign of the sideways social force when two agents walk with
/// equal velocities.
#[inline]
pub(crate) fn normalize(v: Vec2) -> (Vec2, Real) {
    normalize_with(v, hypot)
}

/// [`normalize`] with the norm of the profile: [`hypot`] for PySocialForce parity,
/// [`fast_norm`] for the corrected profile.
#[inline]
pub(crate) fn normalize_with(v: Vec2, norm: impl Fn(Vec2) -> Real) -> (Vec2, Real) {
    let norm = norm(v);
    if norm == 0.0 {
        (Vec2::ZERO, norm)
    } else {
        (Vec2::new(v.x / norm, v.y / norm), norm)
    }
}

/// `hypot(x, y)`: the norm PySocialForce's `normalize` computes, to the last bit.
#[inline]
pub(crate) fn hypot(v: Vec2) -> Real {
    v.x.hypot(v.y)
}

/// `sqrt(x² + y²)`: within an ulp of [`hypot`] and several times faster (glibc's `hypot`
/// took a quarter of the step time in profiles).
#[inline]
pub(crate) fn fast_norm(v: Vec2) -> Real {
    v.length()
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
