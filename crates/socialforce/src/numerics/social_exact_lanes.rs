//! The bit-exact profile's social force ([`social::social_pysocialforce`]) eight partners at
//! a time, with the same bits.
//!
//! For agent i and eight partners j at once: PySocialForce's pair formula
//! ([`social::pair_pysocialforce`]) operation by operation (`+ − × ÷` unfused, in its
//! order) with `hypot`, `atan2` and `exp` from [`exact_lanes`] (the C library's bits); the
//! eight forces are then added to i's sum one by one in increasing j, as the package sums.
//! Nothing is shared between (i, j) and (j, i): the package evaluates both, and their
//! angles round differently.
//!
//! Why: the C library's three functions, one call per value, were 81 % of a step of the
//! bit-exact profile at 200 agents (`docs/perf.md`). The vectors are issued side by side
//! (two of eight lanes on AVX2, four on AVX-512) for the processor to overlap their
//! dependency chains. On a processor without AVX2 and FMA the scalar loop runs (fused
//! multiply-adds in software would be slower than it).

#![allow(unsafe_code)]

use crate::config::SocialTermConfig;
use crate::forces::social;
use crate::numerics::exact_lanes::{Tables, lanes_are_this_c_library};
#[cfg(target_arch = "x86_64")]
use crate::numerics::lanes::{Avx2, Avx512};
use crate::numerics::lanes::{LANES, Simd, Two, V};
use crate::numerics::social_lanes::Level;
use crate::{Real, Vec2};

/// The agents one array per coordinate, padded to whole vectors, and their indices.
#[derive(Debug, Clone, Default)]
pub(crate) struct Scratch {
    px: Vec<Real>,
    py: Vec<Real>,
    vx: Vec<Real>,
    vy: Vec<Real>,
    index: Vec<Real>,
    /// A small crowd's pairs (i, j ≠ i) one after another, by i then j: `p_i`, `v_i`, `p_j`,
    /// `v_j` by coordinate, padded to whole vectors of [`FLAT_PAD`] harmless pairs
    /// (filled only when [`body`] takes this layout, for at most [`FLAT_MAX`] agents).
    flat: [Vec<Real>; 8],
    /// The crowd size `flat` was padded for.
    flat_agents: usize,
}

/// Crowds of at most this many agents also get their pairs laid out one after another.
const FLAT_MAX: usize = 32;

/// The padding of the pair columns: the widest block.
const FLAT_PAD: usize = 4 * LANES;

impl Scratch {
    /// Lays out the pairs of the `n` agents of the rows one after another
    /// ([`Scratch::flat`]), for [`body_flat`].
    fn fill_flat(&mut self, n: usize) {
        // Harmless pairs (1, 0.5) apart at rest pad the columns (their forces are not
        // summed), written when the crowd's size changes: the pairs overwrite the rest.
        let pairs = n * (n - 1);
        let padded = pairs.div_ceil(FLAT_PAD) * FLAT_PAD;
        if self.flat_agents != n {
            for (k, column) in self.flat.iter_mut().enumerate() {
                let pad = match k {
                    4 => 1.0,
                    5 => 0.5,
                    _ => 0.0,
                };
                column.clear();
                column.resize(padded, pad);
            }
            self.flat_agents = n;
        }
        let rows = [&self.px, &self.py, &self.vx, &self.vy];
        let (own, partners) = self.flat.split_at_mut(4);
        // Element by element: a row is a few values, too short for a copy call.
        for (column, row) in own.iter_mut().zip(rows) {
            for (pairs, &x) in column[..pairs].chunks_exact_mut(n - 1).zip(&row[..n]) {
                pairs.fill(x);
            }
        }
        for (column, row) in partners.iter_mut().zip(rows) {
            for (i, pairs) in column[..pairs].chunks_exact_mut(n - 1).enumerate() {
                let (before, after) = pairs.split_at_mut(i);
                for (c, &x) in before.iter_mut().zip(&row[..i]) {
                    *c = x;
                }
                for (c, &x) in after.iter_mut().zip(&row[i + 1..n]) {
                    *c = x;
                }
            }
        }
    }

    fn fill(&mut self, p: &[Vec2], v: &[Vec2]) {
        let padded = p.len().div_ceil(4 * LANES) * 4 * LANES;
        let columns = [
            (&mut self.px, p, 0),
            (&mut self.py, p, 1),
            (&mut self.vx, v, 0),
            (&mut self.vy, v, 1),
        ];
        for (xs, from, axis) in columns {
            xs.clear();
            xs.extend(from.iter().map(|a| if axis == 0 { a.x } else { a.y }));
            xs.resize(padded, 0.0);
        }
        // The lane indices depend on the padded length only.
        if self.index.len() != padded {
            self.index.clear();
            self.index.extend((0..padded).map(|k| k as Real));
        }
    }
}

/// The social force on every agent, PySocialForce's bits, on the widest instruction set
/// this processor has.
pub(crate) fn social_pysocialforce_lanes(
    positions: &[Vec2],
    velocities: &[Vec2],
    cfg: &SocialTermConfig,
    scratch: &mut Scratch,
    out: &mut [Vec2],
) {
    match Level::detect() {
        level if level != Level::Portable && lanes_are_this_c_library(level) => {
            social_pysocialforce_on(level, positions, velocities, cfg, scratch, out)
        }
        _ => social::social_pysocialforce(positions, velocities, cfg, out),
    }
}

/// [`social_pysocialforce_lanes`] on a chosen instruction set (one this processor has;
/// the portable one only for the tests).
pub(crate) fn social_pysocialforce_on(
    level: Level,
    positions: &[Vec2],
    velocities: &[Vec2],
    cfg: &SocialTermConfig,
    scratch: &mut Scratch,
    out: &mut [Vec2],
) {
    scratch.fill(positions, velocities);
    let n = positions.len();
    let tables = Tables::get();
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::detect` found the instruction set on this processor.
        Level::Avx2 => unsafe { body_avx2(scratch, n, cfg, tables, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx512 => unsafe { body_avx512(scratch, n, cfg, tables, out) },
        _ => {
            use crate::numerics::lanes::Portable;
            body::<Portable, Portable, Portable>(scratch, n, cfg, tables, out)
        }
    }
}

/// Vectors side by side in optimised builds; one at a time in debug builds, whose
/// unoptimised frames (a stack slot per temporary) would near 2 MB otherwise. The same bits
/// either way (the arithmetic is lane by lane; tested).
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma")]
fn body_avx2(s: &mut Scratch, n: usize, cfg: &SocialTermConfig, t: &Tables, out: &mut [Vec2]) {
    if cfg!(debug_assertions) {
        body::<Avx2, Avx2, Avx2>(s, n, cfg, t, out)
    } else {
        body::<Two<Avx2>, Two<Avx2>, Avx2>(s, n, cfg, t, out)
    }
}

/// See [`body_avx2`].
#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq")]
fn body_avx512(s: &mut Scratch, n: usize, cfg: &SocialTermConfig, t: &Tables, out: &mut [Vec2]) {
    if cfg!(debug_assertions) {
        body::<Avx512, Avx512, Avx512>(s, n, cfg, t, out)
    } else {
        body::<Two<Two<Avx512>>, Two<Avx512>, Avx512>(s, n, cfg, t, out)
    }
}

/// The optimised builds' loops, for the tests of debug builds (on a thread with a large
/// stack).
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx2,fma")]
fn body_avx2_wide(s: &mut Scratch, n: usize, cfg: &SocialTermConfig, t: &Tables, out: &mut [Vec2]) {
    body::<Two<Avx2>, Two<Avx2>, Avx2>(s, n, cfg, t, out)
}

/// See [`body_avx2_wide`].
#[cfg(all(test, target_arch = "x86_64"))]
#[target_feature(enable = "avx512f,avx512dq")]
fn body_avx512_wide(
    s: &mut Scratch,
    n: usize,
    cfg: &SocialTermConfig,
    t: &Tables,
    out: &mut [Vec2],
) {
    body::<Two<Two<Avx512>>, Two<Avx512>, Avx512>(s, n, cfg, t, out)
}

/// Every i against its partners a block at a time, the forces summed in increasing j:
/// blocks of `W::N` partners while they fill, then the rest in one block of `T::N`, `M::N`
/// or `W::N`, the narrowest that holds it. The wide blocks keep several dependency chains
/// in flight; a narrow last block keeps a small crowd's row from paying for a wide vector
/// of padding (10 agents on AVX-512: 16 lanes a row instead of 32), and one block rather
/// than several narrow ones keeps the chains side by side. Each pair's bits are the same
/// in any block (the arithmetic is lane by lane).
#[inline(always)]
fn body<W: Simd, M: Simd, T: Simd>(
    s: &mut Scratch,
    n: usize,
    cfg: &SocialTermConfig,
    t: &Tables,
    out: &mut [Vec2],
) {
    // Lanes evaluated for `count` values: whole blocks of `W::N`, then the narrowest block
    // that holds the rest.
    let lanes = |count: usize| {
        let rest = count % W::N;
        count - rest
            + if rest == 0 {
                0
            } else {
                block_width::<W, M, T>(rest)
            }
    };
    if (2..=FLAT_MAX).contains(&n) && lanes(n * (n - 1)) < n * lanes(n) {
        s.fill_flat(n);
        return body_flat::<W, M, T>(s, n, cfg, t, out);
    }
    let mut f = ([0.0; 4 * LANES], [0.0; 4 * LANES]);
    for (i, force) in out.iter_mut().enumerate().take(n) {
        let mut sum: (Real, Real) = (0.0, 0.0);
        let mut block = 0;
        while block + W::N <= n {
            row_block::<W>(s, i, block, n, cfg, t, &mut f, &mut sum);
            block += W::N;
        }
        // The rest in one block, the narrowest that holds it.
        match n - block {
            0 => {}
            r if r <= T::N => row_block::<T>(s, i, block, n, cfg, t, &mut f, &mut sum),
            r if r <= M::N => row_block::<M>(s, i, block, n, cfg, t, &mut f, &mut sum),
            _ => row_block::<W>(s, i, block, n, cfg, t, &mut f, &mut sum),
        }
        *force = Vec2::new(sum.0 * cfg.factor, sum.1 * cfg.factor);
    }
}

/// The block for `rest` values: `W::N` while they fill one, else the narrowest of `T`, `M`
/// and `W` that holds them.
#[inline(always)]
fn block_width<W: Simd, M: Simd, T: Simd>(rest: usize) -> usize {
    match rest {
        r if r >= W::N => W::N,
        r if r <= T::N => T::N,
        r if r <= M::N => M::N,
        _ => W::N,
    }
}

/// [`body`] over the pairs one after another ([`Scratch::flat`]): a small crowd whose rows
/// would leave much of a vector empty (10 agents on AVX-512: 96 lanes for the 90 pairs
/// instead of 16 a row, 160). Each agent's forces are added in increasing j as in `body`.
#[inline(always)]
fn body_flat<W: Simd, M: Simd, T: Simd>(
    s: &Scratch,
    n: usize,
    cfg: &SocialTermConfig,
    t: &Tables,
    out: &mut [Vec2],
) {
    let pairs = n * (n - 1);
    let mut f = ([0.0; 4 * LANES], [0.0; 4 * LANES]);
    // The agent whose pairs come next, how many of them are summed, and their sum.
    let (mut i, mut done, mut sum) = (0, 0, (0.0, 0.0));
    let mut at = 0;
    while at < pairs {
        let width = block_width::<W, M, T>(pairs - at);
        match width {
            w if w == T::N => flat_block::<T>(s, at, cfg, t, &mut f),
            w if w == M::N => flat_block::<M>(s, at, cfg, t, &mut f),
            _ => flat_block::<W>(s, at, cfg, t, &mut f),
        }
        for l in 0..width.min(pairs - at) {
            sum.0 += f.0[l];
            sum.1 += f.1[l];
            done += 1;
            if done == n - 1 {
                out[i] = Vec2::new(sum.0 * cfg.factor, sum.1 * cfg.factor);
                (i, done, sum) = (i + 1, 0, (0.0, 0.0));
            }
        }
        at += width;
    }
}

/// The forces of the `S::N` pairs of [`Scratch::flat`] from `at` on, into `f`.
#[inline(always)]
fn flat_block<S: Simd>(
    s: &Scratch,
    at: usize,
    cfg: &SocialTermConfig,
    t: &Tables,
    f: &mut ([Real; 4 * LANES], [Real; 4 * LANES]),
) {
    let l = |k: usize| V::<S>::load(&s.flat[k], at);
    let (gx, gy) = pair(
        (l(0), l(1)),
        (l(2), l(3)),
        (l(4), l(5)),
        (l(6), l(7)),
        cfg,
        t,
    );
    gx.store(&mut f.0, 0);
    gy.store(&mut f.1, 0);
}

/// Agent i against the `S::N` partners from `block` on: their forces added to `sum` in
/// increasing j (`f` holds the lanes' forces on the way).
#[inline(always)]
#[allow(clippy::too_many_arguments)]
fn row_block<S: Simd>(
    s: &Scratch,
    i: usize,
    block: usize,
    n: usize,
    cfg: &SocialTermConfig,
    t: &Tables,
    f: &mut ([Real; 4 * LANES], [Real; 4 * LANES]),
    sum: &mut (Real, Real),
) {
    let pi = (V::<S>::splat(s.px[i]), V::splat(s.py[i]));
    let vi = (V::<S>::splat(s.vx[i]), V::splat(s.vy[i]));
    // Lanes that are i itself or padding get a harmless partner (their forces are not
    // summed).
    let idx = V::<S>::load(&s.index, block);
    let real = idx.ne(V::splat(i as Real)).and(idx.lt(V::splat(n as Real)));
    let pj = (
        real.select(V::load(&s.px, block), pi.0 + V::splat(1.0)),
        real.select(V::load(&s.py, block), pi.1 + V::splat(0.5)),
    );
    let vj = (
        real.select(V::load(&s.vx, block), vi.0),
        real.select(V::load(&s.vy, block), vi.1),
    );
    let (gx, gy) = pair(pi, vi, pj, vj, cfg, t);
    gx.store(&mut f.0, 0);
    gy.store(&mut f.1, 0);
    for l in 0..S::N.min(n - block) {
        if block + l != i {
            sum.0 += f.0[l];
            sum.1 += f.1[l];
        }
    }
}

/// [`social::pair_pysocialforce`] for eight partners, operation by operation.
#[inline(always)]
fn pair<S: Simd>(
    pi: (V<S>, V<S>),
    vi: (V<S>, V<S>),
    pj: (V<S>, V<S>),
    vj: (V<S>, V<S>),
    cfg: &SocialTermConfig,
    t: &Tables,
) -> (V<S>, V<S>) {
    let s = V::<S>::splat;
    let zero = s(0.0);
    let (dx, dy) = (pi.0 - pj.0, pi.1 - pj.1);
    let dist = dx.hypot_exact(dy);
    let some = dist.ne(zero);
    let (ex, ey) = (some.select(dx / dist, zero), some.select(dy / dist, zero));
    let (ux, uy) = (-(vi.0 - vj.0), -(vi.1 - vj.1));
    let lambda = s(cfg.lambda_importance);
    let (wx, wy) = (lambda * ux + ex, lambda * uy + ey);
    let length = wx.hypot_exact(wy);
    let alive = length.ne(zero);
    let (tx, ty) = (
        alive.select(wx / length, zero),
        alive.select(wy / length, zero),
    );
    let theta = ty.atan2_exact(tx, t) - ey.atan2_exact(ex, t);
    let b = s(cfg.gamma) * length;
    let near = (-dist) / b;
    let turn_v = s(cfg.n_prime) * b * theta;
    let turn_a = s(cfg.n) * b * theta;
    let k_v = (near - turn_v * turn_v).exp_exact(t);
    // −np.sign(θ), NaN for NaN.
    let sign = theta.ne(theta).select(theta, theta.signum0());
    let k_a = -sign * (near - turn_a * turn_a).exp_exact(t);
    let gx = k_v * tx + k_a * (-ty);
    let gy = k_v * ty + k_a * tx;
    (alive.select(gx, zero), alive.select(gy, zero))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Crowds of several sizes, with agents on one line (zero differences), equal
    /// velocities, walking straight at each other and a pair on one spot.
    fn scenes() -> Vec<(Vec<Vec2>, Vec<Vec2>)> {
        let mut next = crate::numerics::exact_lanes::uniform(0x9e37_79b9_7f4a_7c15);
        let mut out = Vec::new();
        for n in [1, 2, 3, 7, 8, 9, 16, 20, 23, 32, 33, 40] {
            let p: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(20.0 * next() - 10.0, 20.0 * next() - 10.0))
                .collect();
            let v: Vec<Vec2> = (0..n)
                .map(|_| Vec2::new(2.0 * next() - 1.0, 2.0 * next() - 1.0))
                .collect();
            out.push((p, v));
        }
        // On a line, equal velocities, head-on, one spot shared.
        let p: Vec<Vec2> = (0..10).map(|k| Vec2::new(k as Real, 0.0)).collect();
        let mut v = vec![Vec2::new(0.5, 0.0); 10];
        v[3] = Vec2::new(-0.5, 0.0);
        out.push((p.clone(), v));
        let mut p2 = p;
        p2[4] = p2[5];
        out.push((p2, vec![Vec2::new(0.0, 1.0); 10]));
        // Signed zeros: agents on the y axis at x = ±0, some at rest, some with −0 speeds
        // (x − x is +0 either way round; −0 − +0 is −0).
        let p3: Vec<Vec2> = (0..12)
            .map(|k| Vec2::new(if k % 2 == 0 { 0.0 } else { -0.0 }, k as Real * 0.7))
            .collect();
        let v3: Vec<Vec2> = (0..12)
            .map(|k| match k % 3 {
                0 => Vec2::new(0.0, 0.0),
                1 => Vec2::new(-0.0, -0.0),
                _ => Vec2::new(0.0, 1.0),
            })
            .collect();
        out.push((p3, v3));
        // 70 agents: rows wider than one vector of 32, and the narrow tail.
        let (p4, v4): (Vec<Vec2>, Vec<Vec2>) = (0..70)
            .map(|k| {
                let a = k as Real * 0.37;
                (
                    Vec2::new(6.0 * a.cos(), 6.0 * a.sin()),
                    Vec2::new(-a.cos(), -a.sin()),
                )
            })
            .unzip();
        out.push((p4, v4));
        out
    }

    #[test]
    #[cfg(target_arch = "x86_64")]
    fn vectors_side_by_side_give_the_scalar_loops_bits() {
        // Debug builds' frames for vectors side by side are large.
        std::thread::Builder::new()
            .stack_size(64 << 20)
            .spawn(|| {
                let cfg = SocialTermConfig::default();
                let mut scratch = Scratch::default();
                for level in Level::available() {
                    for (p, v) in scenes() {
                        let mut want = vec![Vec2::ZERO; p.len()];
                        social::social_pysocialforce(&p, &v, &cfg, &mut want);
                        let mut got = vec![Vec2::ZERO; p.len()];
                        scratch.fill(&p, &v);
                        let (n, t) = (p.len(), Tables::get());
                        match level {
                            // SAFETY: the level is available on this processor.
                            Level::Avx2 => unsafe {
                                body_avx2_wide(&mut scratch, n, &cfg, t, &mut got)
                            },
                            // SAFETY: as above.
                            Level::Avx512 => unsafe {
                                body_avx512_wide(&mut scratch, n, &cfg, t, &mut got)
                            },
                            Level::Portable => continue,
                        }
                        for (g, w) in got.iter().zip(&want) {
                            assert_eq!(
                                (g.x.to_bits(), g.y.to_bits()),
                                (w.x.to_bits(), w.y.to_bits()),
                                "{level:?}, {n} agents"
                            );
                        }
                    }
                }
            })
            .expect("a test thread")
            .join()
            .expect("no failure");
    }

    #[test]
    fn every_level_gives_the_scalar_loops_bits() {
        let cfg = SocialTermConfig::default();
        let mut scratch = Scratch::default();
        for (p, v) in scenes() {
            let mut want = vec![Vec2::ZERO; p.len()];
            social::social_pysocialforce(&p, &v, &cfg, &mut want);
            for level in Level::available() {
                let mut got = vec![Vec2::ZERO; p.len()];
                social_pysocialforce_on(level, &p, &v, &cfg, &mut scratch, &mut got);
                for (k, (g, w)) in got.iter().zip(&want).enumerate() {
                    assert!(
                        g.x.to_bits() == w.x.to_bits() && g.y.to_bits() == w.y.to_bits(),
                        "{level:?}, {} agents, agent {k}: {g:?} vs {w:?}",
                        p.len()
                    );
                }
            }
        }
    }
}
