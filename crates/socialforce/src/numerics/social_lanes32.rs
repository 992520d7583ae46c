//! The corrected social force's pair geometry and force in `f32`, for the crowd settings
//! (`single_precision = true`): the formulas of [`crate::numerics::social_lanes`]'s
//! `geometry` and `force`, operation for operation, on sixteen lanes (AVX-512) or eight
//! (AVX2, the portable array) of [`crate::numerics::lanes32`].
//!
//! A pair comes in as its `f64` differences `p_i − p_j` and `v_j − v_i` (so positions far
//! from the origin lose nothing: each difference is rounded once to `f32`); its force goes
//! out as `f32`, to be added to `f64` sums in pair order. The reciprocal square roots take
//! three Newton steps instead of four, `exp` and `atan2` polynomials half as long, and a
//! vector holds twice the lanes. What that costs in accuracy is measured in
//! `docs/socialforce.md` ("Crowds": within 10⁻⁵ relative of the double-precision force).
//!
//! The bound is evaluated in `f32` too: a pair whose exponent is within rounding (about
//! 10⁻⁶ relative) of the limit may be kept or skipped where double precision would decide
//! otherwise; either way its force is ε to within that rounding.

use crate::forces::social::CorrectedSocial;
use crate::numerics::lanes32::{F, K32, Simd32};

/// The constants of the pair formula, rounded to `f32`.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Params32 {
    lambda: f32,
    gamma: f32,
    inv_gamma: f32,
    n: f32,
    n_prime: f32,
    n_min: f32,
    max_exponent: f32,
    factor: f32,
}

impl Params32 {
    pub(crate) fn new(p: &CorrectedSocial) -> Self {
        Params32 {
            lambda: p.lambda as f32,
            gamma: p.gamma as f32,
            inv_gamma: (1.0 / p.gamma) as f32,
            n: p.n as f32,
            n_prime: p.n_prime as f32,
            n_min: p.n_min as f32,
            // An infinite limit stays infinite; a finite one beyond f32 saturates.
            max_exponent: p.max_exponent as f32,
            factor: p.factor as f32,
        }
    }
}

/// Squared lengths at or below this count as zero (their `1/√` would leave the normal
/// range of `f32`).
const TINY32: f32 = 1e-30;

/// One vector of pairs' geometry (see [`crate::numerics::social_lanes::Geometry`]).
#[derive(Clone, Copy)]
pub(crate) struct Geometry32<S: Simd32> {
    /// Lanes that pass every bound.
    pub(crate) pass: K32<S>,
    tx: F<S>,
    ty: F<S>,
    b: F<S>,
    radial: F<S>,
    sin: F<S>,
    cos: F<S>,
}

/// The geometry and bounds of pairs with `p_i − p_j = (dx, dy)` and `v_j − v_i = (ux, uy)`
/// (`cross` their cross product), as `social_lanes::geometry_of` (no cut-off: the cell list
/// has none), but for sin θ: `ê × t̂ = λ·(d × u)/(|d|·|w|)` from the cross product taken in
/// `f64`, where `ê_x·t̂_y − ê_y·t̂_x` in `f32` would cancel to noise for nearly parallel
/// vectors. The sideways term's sign jumps at θ = 0 (`−sign θ`: 0.1 m/s² for two
/// pedestrians 1.7 m apart), so θ's sign must be that of double precision, however small θ.
#[inline(always)]
pub(crate) fn geometry32<S: Simd32>(
    p: &Params32,
    [dx, dy, ux, uy, cross]: [F<S>; 5],
) -> Geometry32<S> {
    let s = F::<S>::splat;
    let zero = s(0.0);
    let lambda = s(p.lambda);
    let dist_sq = dx.mul_add(dx, dy * dy);
    let apart = dist_sq.gt(s(TINY32));
    let inv = apart.select(dist_sq.rsqrt(), zero);
    let dist = dist_sq * inv;
    let (ex, ey) = (dx * inv, dy * inv);
    let wx = lambda.mul_add(ux, ex);
    let wy = lambda.mul_add(uy, ey);
    let length_sq = wx.mul_add(wx, wy * wy);
    let moving = length_sq.gt(s(TINY32));
    let inv_length = length_sq.rsqrt();
    let length = length_sq * inv_length;
    let (tx, ty) = (wx * inv_length, wy * inv_length);
    let b = s(p.gamma) * length;
    let radial = dist * inv_length * s(p.inv_gamma);
    let sin = lambda * cross * inv * inv_length;
    let cos = ex.mul_add(tx, ey * ty);
    let theta_min = cos.lt(zero).select(
        s(std::f32::consts::PI) - s(std::f32::consts::FRAC_PI_2) * sin.abs(),
        sin.abs(),
    );
    let bound = s(p.n_min) * b * theta_min;
    let weak = bound.mul_add(bound, radial).le(s(p.max_exponent));
    Geometry32 {
        pass: moving.and(weak),
        tx,
        ty,
        b,
        radial,
        sin,
        cos,
    }
}

/// The force on i of each lane's pair, as `social_lanes::force`: `(x, y)`, factor applied.
#[inline(always)]
pub(crate) fn force32<S: Simd32>(p: &Params32, g: &Geometry32<S>) -> [F<S>; 2] {
    let s = F::<S>::splat;
    let theta = g.sin.atan2(g.cos);
    let bt = g.b * theta;
    let nb = s(p.n_prime) * bt;
    let k_v = (-nb).mul_add(nb, -g.radial).exp_nonpositive();
    let nb = s(p.n) * bt;
    let k_a = -theta.signum0() * (-nb).mul_add(nb, -g.radial).exp_nonpositive();
    let factor = s(p.factor);
    [
        factor * k_v.mul_add(g.tx, k_a * -g.ty),
        factor * k_v.mul_add(g.ty, k_a * g.tx),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SocialTermConfig;
    use crate::forces::social::tests::crowd;
    use crate::numerics::lanes32::Portable32;
    use crate::{Real, Vec2};

    /// Two pedestrians 1.7 m apart whose relative velocity is all but parallel to their
    /// separation (θ = −4.3·10⁻⁹, met in the crowd room): the sideways push (0.11 m/s²
    /// here) takes the sign of θ, which single precision must get as double does.
    #[test]
    fn nearly_parallel_pairs_push_sideways_as_in_double_precision() {
        let params = CorrectedSocial::new(&SocialTermConfig::default());
        let p32 = Params32::new(&params);
        let pi = Vec2::new(60.58985362917823, 70.07871115755111);
        let vi = Vec2::new(0.032658593197901445, -0.09691011934570168);
        let pj = Vec2::new(58.924876410176424, 70.21308494649493);
        let vj = Vec2::new(0.06031420274555385, -0.09914209752607121);
        let want = params.pair(pi, vi, pj, vj).expect("the pair pushes");
        let columns: Vec<[Real; 8]> = [pj.x, pj.y, vj.x, vj.y].iter().map(|c| [*c; 8]).collect();
        let d = F::<Portable32>::pair_diffs(
            [&columns[0], &columns[1], &columns[2], &columns[3]],
            0,
            [pi.x, pi.y, vi.x, vi.y],
        );
        let g = geometry32(&p32, d);
        assert_eq!(g.pass.bits() & 1, 1);
        let f = force32(&p32, &g);
        let (mut x, mut y) = ([0.0f32; 8], [0.0f32; 8]);
        f[0].store(&mut x, 0);
        f[1].store(&mut y, 0);
        let got = Vec2::new(Real::from(x[0]), Real::from(y[0]));
        assert!(
            (got - want).length() <= 1e-6 * want.length(),
            "{got:?} against {want:?}"
        );
    }

    /// Every pair of a crowd through both precisions: the same pairs pass (but for those
    /// within rounding of the limit) and the forces agree to 10⁻⁵ of the largest.
    #[test]
    fn single_precision_pairs_are_the_double_precision_pairs_rounded() {
        let cfg = SocialTermConfig {
            pair_force_epsilon: 1e-3,
            ..SocialTermConfig::default()
        };
        let params = CorrectedSocial::new(&cfg);
        let p32 = Params32::new(&params);
        let (p, v) = crowd(300, 12.0);
        // Far from the origin: the differences carry the precision.
        let p: Vec<Vec2> = p.iter().map(|p| *p + Vec2::new(3e5, -2e5)).collect();
        let (mut worst, mut largest, mut flipped, mut pairs) = (0.0 as Real, 0.0 as Real, 0, 0);
        for i in 0..p.len() {
            for j in 0..p.len() {
                if i == j {
                    continue;
                }
                let want = params.pair(p[i], v[i], p[j], v[j]);
                let d = p[i] - p[j];
                let u = v[j] - v[i];
                let lane = |x: Real| {
                    let xs = [x; 8];
                    F::<Portable32>::pair_diffs([&xs, &xs, &xs, &xs], 0, [0.0; 4])[2]
                };
                let cross = d.x.mul_add(u.y, -(d.y * u.x));
                let g = geometry32(
                    &p32,
                    [lane(d.x), lane(d.y), lane(u.x), lane(u.y), lane(cross)],
                );
                let got = (g.pass.bits() & 1 == 1).then(|| {
                    let f = force32(&p32, &g);
                    let (mut x, mut y) = ([0.0f32; 8], [0.0f32; 8]);
                    f[0].store(&mut x, 0);
                    f[1].store(&mut y, 0);
                    Vec2::new(x[0] as Real, y[0] as Real)
                });
                match (want, got) {
                    (Some(w), Some(g)) => {
                        pairs += 1;
                        largest = largest.max(w.length());
                        worst = worst.max((w - g).length());
                    }
                    (None, None) => {}
                    (w, g) => {
                        flipped += 1;
                        // A pair decided differently is at the limit: its force about ε.
                        let f = w.or(g).map_or(0.0, |f| f.length());
                        assert!(f < 2e-3, "pair {i}, {j}: {f}");
                    }
                }
            }
        }
        assert!(pairs > 1000, "{pairs} pairs");
        assert!(
            flipped * 1000 < pairs,
            "{flipped} of {pairs} decided otherwise"
        );
        assert!(worst <= 1e-5 * largest, "{worst} against {largest}");
    }
}
