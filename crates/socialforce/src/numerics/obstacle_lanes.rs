//! The corrected profile's obstacle force, eight wall segments at a time.
//!
//! An agent's candidate segments (its list of walls near it, in ascending wall order) are
//! kept in one array per quantity (start, direction, 1/length²), padded with segments far
//! out of reach; eight at a time, the nearest point, its distance and `exp(−δ/σ)`
//! ([`V::exp_nonpositive`]) are computed as vectors and each lane's term stored (zero out of
//! reach); the terms are then summed one after another in wall order, so the force is the
//! same whatever else the list holds. A lane whose agent overlaps the wall (distance ≤ its
//! radius, where the exponent turns positive, or zero) is redone with the scalar formula.
//! The arithmetic is [`V`]'s, compiled for the portable, AVX2 and AVX-512 levels and chosen
//! at run time; every level gives the same bits.
//!
//! Why: at station scale (80 agents, 816 segments) the scalar loop with the C library's
//! `exp` was half of an environment step (`docs/perf.md`).

#![allow(unsafe_code)]

use crate::numerics::lanes::{LANES, Portable, Simd, V};
use crate::numerics::social_lanes::Level;
use crate::{Real, Vec2};

/// One agent's candidate segments, one array per quantity, padded to whole vectors.
#[derive(Debug, Clone, Default)]
pub(crate) struct Candidates {
    ax: Vec<Real>,
    ay: Vec<Real>,
    dx: Vec<Real>,
    dy: Vec<Real>,
    inv: Vec<Real>,
    /// Each candidate's term (zero out of reach).
    tx: Vec<Real>,
    ty: Vec<Real>,
    /// Real candidates (the rest is padding).
    len: usize,
}

impl Candidates {
    /// Starts an agent's list.
    pub(crate) fn clear(&mut self) {
        self.len = 0;
        for xs in [
            &mut self.ax,
            &mut self.ay,
            &mut self.dx,
            &mut self.dy,
            &mut self.inv,
        ] {
            xs.clear();
        }
    }

    /// Adds the segment from `a` along `d` (`inv = 1/|d|²`).
    pub(crate) fn push(&mut self, a: Vec2, d: Vec2, inv: Real) {
        self.len += 1;
        self.raw_push(a, d, inv);
    }

    fn raw_push(&mut self, a: Vec2, d: Vec2, inv: Real) {
        self.ax.push(a.x);
        self.ay.push(a.y);
        self.dx.push(d.x);
        self.dy.push(d.y);
        self.inv.push(inv);
    }

    /// Pads to whole vectors; call once the list is complete.
    pub(crate) fn pad(&mut self) {
        while !self.ax.len().is_multiple_of(LANES) {
            // A unit segment a million metres away: out of every reach.
            self.raw_push(Vec2::splat(1.0e6), Vec2::new(1.0, 0.0), 1.0);
        }
        self.tx.resize(self.ax.len(), 0.0);
        self.ty.resize(self.ax.len(), 0.0);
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

/// `Σ ê·exp(−(d − r)/σ)` over the candidates in reach of `p`, in list order (factor not
/// applied). The list must be padded ([`Candidates::pad`]).
pub(crate) fn sum(params: &Params, p: Vec2, c: &mut Candidates) -> Vec2 {
    match Level::detect() {
        Level::Portable => body::<Portable>(params, p, c),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::detect` found the instruction set on this processor.
        Level::Avx2 => unsafe { body_avx2(params, p, c) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx512 => unsafe { body_avx512(params, p, c) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => body::<Portable>(params, p, c),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn body_avx2(params: &Params, p: Vec2, c: &mut Candidates) -> Vec2 {
    body::<crate::numerics::lanes::Avx2>(params, p, c)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq")]
fn body_avx512(params: &Params, p: Vec2, c: &mut Candidates) -> Vec2 {
    body::<crate::numerics::lanes::Avx512>(params, p, c)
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
fn body<S: Simd>(params: &Params, p: Vec2, c: &mut Candidates) -> Vec2 {
    let s = V::<S>::splat;
    let (px, py) = (s(p.x), s(p.y));
    let (zero, one_) = (s(0.0), s(1.0));
    let reach_sq = s(params.reach * params.reach);
    let (r, inv_sigma) = (s(params.radius), s(1.0 / params.sigma));
    let mut any = false;
    for at in (0..c.ax.len()).step_by(LANES) {
        let l = |xs: &[Real]| V::<S>::load(xs, at);
        let (ax, ay, dx, dy, inv) = (l(&c.ax), l(&c.ay), l(&c.dx), l(&c.dy), l(&c.inv));
        let (rx, ry) = (px - ax, py - ay);
        let t = (rx.mul_add(dx, ry * dy) * inv).max(zero).min(one_);
        let (ex, ey) = (rx - dx * t, ry - dy * t);
        let d_sq = ex.mul_add(ex, ey * ey);
        let pass = d_sq.lt(reach_sq);
        if pass.bits() == 0 {
            zero.store(&mut c.tx, at);
            zero.store(&mut c.ty, at);
            continue;
        }
        any = true;
        let dist = d_sq.sqrt();
        let overlap = dist.le(r).and(pass);
        let w = ((r - dist) * inv_sigma).min(zero).exp_nonpositive() / dist;
        let keep = pass.and(dist.gt(r));
        keep.select(ex * w, zero).store(&mut c.tx, at);
        keep.select(ey * w, zero).store(&mut c.ty, at);
        let mut bits = overlap.bits();
        while bits != 0 {
            let k = bits.trailing_zeros() as usize;
            bits &= bits - 1;
            let i = at + k;
            let f = one(
                params,
                p,
                Vec2::new(c.ax[i], c.ay[i]),
                Vec2::new(c.dx[i], c.dy[i]),
                c.inv[i],
            );
            c.tx[i] = f.x;
            c.ty[i] = f.y;
        }
    }
    let (mut sx, mut sy) = (0.0, 0.0);
    if any {
        // One after another in list order: terms out of reach are +0 and change nothing.
        for k in 0..c.len {
            sx += c.tx[k];
            sy += c.ty[k];
        }
    }
    Vec2::new(sx, sy)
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
        let mut c = Candidates::default();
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
            c.clear();
            let mut want = Vec2::ZERO;
            for (a, d) in &segs {
                c.push(*a, *d, 1.0 / d.length_squared());
                want += one(&params, p, *a, *d, 1.0 / d.length_squared());
            }
            c.pad();
            let got = sum(&params, p, &mut c);
            assert!(
                (got - want).length() <= 1e-12 * want.length().max(1.0),
                "{got:?} {want:?}"
            );
        }
    }
}
