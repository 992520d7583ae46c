//! The numeric kernels under the forces: the corrected profile's eight-lane arithmetic
//! (`lanes`: one implementation over a plain array, AVX2 and AVX-512, chosen at run time),
//! the corrected social force's pair loop on it (`social_lanes`), its `f32` lanes for the
//! crowd settings' single-precision pairs (`lanes32`), and the bit-exact
//! profile's vectorised pair loop (`social_exact_lanes`) with the C library's `exp` and
//! `atan2` reproduced lane by lane (`exact_lanes`) from double-double tables
//! (`double_double`). The forces themselves are in `crate::forces`; these files hold all of
//! the crate's `unsafe` (intrinsics and their run-time dispatch, each with its SAFETY note).

pub(crate) mod double_double;
pub(crate) mod exact_lanes;
pub(crate) mod lanes;
pub(crate) mod lanes32;
pub(crate) mod obstacle_lanes;
pub(crate) mod social_exact_lanes;
pub(crate) mod social_lanes;
pub(crate) mod social_lanes32;
