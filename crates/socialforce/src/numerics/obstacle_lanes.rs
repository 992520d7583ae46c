//! The corrected profile's obstacle force, eight wall segments at a time.
//!
//! The candidate segments near a place (a run of [`Segments`], in ascending wall order,
//! padded with segments far out of reach) are read eight at a time: the nearest point, its
//! distance and `exp(−δ/σ)` ([`V::exp_nonpositive`]) are computed as vectors, and the
//! lanes' terms are added one after another in list order, a lane out of reach adding `+0`
//! (which changes no sum that starts at `+0`), so the force is the same whatever else the
//! run holds; a vector with no lane in reach is skipped. A lane whose agent overlaps the wall
//! (distance ≤ its radius, where the exponent turns positive, or zero) is redone with the
//! scalar formula. The arithmetic is [`V`]'s, compiled for the portable, AVX2 and AVX-512
//! levels and chosen at run time; every level gives the same bits.
//!
//! Why: at station scale (80 agents, 816 segments) the scalar loop with the C library's
//! `exp` was half of an environment step (`docs/perf.md`).

#![allow(unsafe_code)]

use std::ops::Range;

use crate::numerics::lanes::{LANES, Portable, Simd, V};
use crate::numerics::social_lanes::Level;
use crate::{Real, Vec2};

/// Segments, one array per quantity (start, direction, 1/length²), in runs padded to
/// whole vectors.
#[derive(Debug, Clone, Default)]
pub(crate) struct Segments {
    ax: Vec<Real>,
    ay: Vec<Real>,
    dx: Vec<Real>,
    dy: Vec<Real>,
    inv: Vec<Real>,
}

/// The padding: a unit segment 10³⁰⁰ m away, out of every reach wherever the walls are (a
/// map frame in UTM coordinates is millions of metres from its origin); its squared
/// distance overflows to infinity, which is never in reach.
const FAR: (Vec2, Vec2, Real) = (Vec2::splat(1.0e300), Vec2::new(1.0, 0.0), 1.0);

impl Segments {
    /// Entries so far (padding included).
    pub(crate) fn len(&self) -> usize {
        self.ax.len()
    }

    /// `n` entries of padding, to be overwritten with [`Segments::set`].
    pub(crate) fn with_padding(n: usize) -> Self {
        let (a, d, inv) = FAR;
        Self {
            ax: vec![a.x; n],
            ay: vec![a.y; n],
            dx: vec![d.x; n],
            dy: vec![d.y; n],
            inv: vec![inv; n],
        }
    }

    /// Entry `i` becomes the segment from `a` along `d` (`inv = 1/|d|²`).
    pub(crate) fn set(&mut self, i: usize, a: Vec2, d: Vec2, inv: Real) {
        self.ax[i] = a.x;
        self.ay[i] = a.y;
        self.dx[i] = d.x;
        self.dy[i] = d.y;
        self.inv[i] = inv;
    }

    /// Entry `k`'s start.
    #[cfg(test)]
    pub(crate) fn start(&self, k: usize) -> Vec2 {
        Vec2::new(self.ax[k], self.ay[k])
    }

    /// Entry `k`'s direction (end − start).
    #[cfg(test)]
    pub(crate) fn direction(&self, k: usize) -> Vec2 {
        Vec2::new(self.dx[k], self.dy[k])
    }

    /// Appends the segment from `a` along `d`.
    #[cfg(test)]
    fn push(&mut self, a: Vec2, d: Vec2, inv: Real) {
        self.ax.push(a.x);
        self.ay.push(a.y);
        self.dx.push(d.x);
        self.dy.push(d.y);
        self.inv.push(inv);
    }

    /// Pads to whole vectors.
    #[cfg(test)]
    fn pad(&mut self) {
        while !self.len().is_multiple_of(LANES) {
            let (a, d, inv) = FAR;
            self.push(a, d, inv);
        }
    }
}

/// The force's parameters.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Params {
    /// Agent radius (m).
    pub(crate) radius: Real,
    /// Centre distance below which a segment counts (m).
    pub(crate) reach: Real,
    /// Decay length σ (m).
    pub(crate) sigma: Real,
}

/// For every agent, `factor · Σ ê·exp(−(d − r)/σ)` over the segments of its run in reach
/// of it, in run order: `out[k]` for `positions[k]` and the run `run_of(positions[k])`
/// (starting and ending on whole vectors), the instruction set chosen once for all of them
/// (an agent far from every wall, most of a crowd, costs its cell's lookup only).
pub(crate) fn sum_all(
    params: &Params,
    positions: &[Vec2],
    segs: &Segments,
    run_of: impl Fn(Vec2) -> Range<usize>,
    factor: Real,
    out: &mut [Vec2],
) {
    #[inline(always)]
    fn each<S: Simd>(
        params: &Params,
        positions: &[Vec2],
        segs: &Segments,
        run_of: impl Fn(Vec2) -> Range<usize>,
        factor: Real,
        out: &mut [Vec2],
    ) {
        for (f, p) in out.iter_mut().zip(positions) {
            let run = run_of(*p);
            debug_assert!(run.start.is_multiple_of(LANES) && run.end.is_multiple_of(LANES));
            debug_assert!(run.end <= segs.len());
            *f = if run.is_empty() {
                Vec2::ZERO
            } else {
                let acc = body::<S>(params, *p, segs, run);
                Vec2::new(acc.x * factor, acc.y * factor)
            };
        }
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn all_avx2(
        params: &Params,
        positions: &[Vec2],
        segs: &Segments,
        run_of: impl Fn(Vec2) -> Range<usize>,
        factor: Real,
        out: &mut [Vec2],
    ) {
        each::<crate::numerics::lanes::Avx2>(params, positions, segs, run_of, factor, out)
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn all_avx512(
        params: &Params,
        positions: &[Vec2],
        segs: &Segments,
        run_of: impl Fn(Vec2) -> Range<usize>,
        factor: Real,
        out: &mut [Vec2],
    ) {
        each::<crate::numerics::lanes::Avx512>(params, positions, segs, run_of, factor, out)
    }
    match Level::detect() {
        Level::Portable => each::<Portable>(params, positions, segs, run_of, factor, out),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::detect` found the instruction set on this processor.
        Level::Avx2 => unsafe { all_avx2(params, positions, segs, run_of, factor, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx512 => unsafe { all_avx512(params, positions, segs, run_of, factor, out) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => each::<Portable>(params, positions, segs, run_of, factor, out),
    }
}

/// The scalar formula for one segment (the overlapping lanes).
fn one(params: &Params, p: Vec2, a: Vec2, d: Vec2, inv: Real) -> Vec2 {
    let t = ((p - a).dot(d) * inv).clamp(0.0, 1.0);
    let e = p - (a + d * t);
    let dist = e.length();
    if dist >= params.reach {
        return Vec2::ZERO;
    }
    let dir = if dist > 0.0 {
        e / dist
    } else {
        Vec2::new(-d.y, d.x) / d.length()
    };
    dir * (-(dist - params.radius) / params.sigma).exp()
}

#[inline(always)]
fn body<S: Simd>(params: &Params, p: Vec2, c: &Segments, run: Range<usize>) -> Vec2 {
    let s = V::<S>::splat;
    let (px, py) = (s(p.x), s(p.y));
    let (zero, one_) = (s(0.0), s(1.0));
    let reach_sq = s(params.reach * params.reach);
    let (r, inv_sigma) = (s(params.radius), s(1.0 / params.sigma));
    let (mut sx, mut sy) = (0.0, 0.0);
    let (mut tx, mut ty) = ([0.0; LANES], [0.0; LANES]);
    for at in run.step_by(LANES) {
        let l = |xs: &[Real]| V::<S>::load(xs, at);
        let (ax, ay, dx, dy, inv) = (l(&c.ax), l(&c.ay), l(&c.dx), l(&c.dy), l(&c.inv));
        let (rx, ry) = (px - ax, py - ay);
        let t = (rx.mul_add(dx, ry * dy) * inv).max(zero).min(one_);
        let (ex, ey) = (rx - dx * t, ry - dy * t);
        let d_sq = ex.mul_add(ex, ey * ey);
        let pass = d_sq.lt(reach_sq);
        if pass.bits() == 0 {
            continue;
        }
        let dist = d_sq.sqrt();
        let w = ((r - dist) * inv_sigma).min(zero).exp_nonpositive() / dist;
        let keep = pass.and(dist.gt(r));
        keep.select(ex * w, zero).store(&mut tx, 0);
        keep.select(ey * w, zero).store(&mut ty, 0);
        let mut overlap = dist.le(r).and(pass).bits();
        while overlap != 0 {
            let k = overlap.trailing_zeros() as usize;
            overlap &= overlap - 1;
            let i = at + k;
            let f = one(
                params,
                p,
                Vec2::new(c.ax[i], c.ay[i]),
                Vec2::new(c.dx[i], c.dy[i]),
                c.inv[i],
            );
            (tx[k], ty[k]) = (f.x, f.y);
        }
        // Every lane in order, without a branch: a lane out of reach holds +0, which
        // changes no sum that starts at +0, so this is the sum over the terms in reach.
        for k in 0..LANES {
            sx += tx[k];
            sy += ty[k];
        }
    }
    Vec2::new(sx, sy)
}

/// One agent's sum over `run` ([`sum_all`] with factor 1).
#[cfg(test)]
fn sum(params: &Params, p: Vec2, segs: &Segments, run: Range<usize>) -> Vec2 {
    let mut out = [Vec2::ZERO];
    sum_all(params, &[p], segs, |_| run.clone(), 1.0, &mut out);
    out[0]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lanes_match_the_scalar_formula() {
        let params = Params {
            radius: 0.35,
            reach: 3.7,
            sigma: 0.2,
        };
        let segs: Vec<(Vec2, Vec2)> = (0..21)
            .map(|k| {
                let a = Vec2::new(-3.0 + 0.3 * k as Real, -1.0 + 0.1 * (k % 5) as Real);
                (a, Vec2::new(0.4, 0.05 * k as Real + 0.01))
            })
            .collect();
        for p in [
            Vec2::new(0.0, 0.0),
            Vec2::new(-2.0, 0.0),
            Vec2::new(5.0, 5.0),
        ] {
            let mut c = Segments::default();
            let mut want = Vec2::ZERO;
            for (a, d) in &segs {
                c.push(*a, *d, 1.0 / d.length_squared());
                want += one(&params, p, *a, *d, 1.0 / d.length_squared());
            }
            c.pad();
            let got = sum(&params, p, &c, 0..c.len());
            assert!(
                (got - want).length() <= 1e-12 * want.length().max(1.0),
                "{got:?} {want:?}"
            );
        }
    }

    /// Segments out of reach anywhere in a run change no bit of the sum: what a cell's
    /// list holds beyond the segments in reach does not matter.
    #[test]
    fn segments_out_of_reach_change_no_bit() {
        let params = Params {
            radius: 0.35,
            reach: 3.7,
            sigma: 0.2,
        };
        let p = Vec2::new(0.3, -0.2);
        // In reach (one of them overlapping the agent), in wall order.
        let near: Vec<(Vec2, Vec2)> = (0..13)
            .map(|k| {
                let a = Vec2::new(-2.0 + 0.31 * k as Real, 0.9 - 0.17 * (k % 4) as Real);
                (a, Vec2::new(0.27, -0.4 + 0.07 * k as Real))
            })
            .chain([(Vec2::new(0.1, -0.3), Vec2::new(0.5, 0.2))])
            .collect();
        let out_of_reach = |k: usize| {
            let a = Vec2::new(3.71 + 0.5 * k as Real, -3.0 + 0.4 * k as Real);
            (a, Vec2::new(0.0, 0.3))
        };
        let run = |with_others: bool| {
            let mut c = Segments::default();
            for (k, (a, d)) in near.iter().enumerate() {
                if with_others {
                    for j in 0..k % 3 {
                        let (a, d) = out_of_reach(j + k);
                        c.push(a + p, d, 1.0 / d.length_squared());
                    }
                }
                c.push(*a, *d, 1.0 / d.length_squared());
            }
            c.pad();
            sum(&params, p, &c, 0..c.len())
        };
        let (alone, mixed) = (run(false), run(true));
        assert!(alone.length() > 1.0, "{alone:?}");
        assert_eq!(alone.x.to_bits(), mixed.x.to_bits());
        assert_eq!(alone.y.to_bits(), mixed.y.to_bits());
    }
}
