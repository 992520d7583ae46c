//! The C library's `exp`, `atan2` and `hypot` to the last bit, eight lanes at a time.
//!
//! The bit-exact profile must give the bits the C library gives (PySocialForce's numpy calls
//! it), and the C library is one call per value: four fifths of that profile's step.
//!
//! `exp` and `atan2` are evaluated in double-double arithmetic ([`V`]'s `+ − × ÷ √` and
//! fused multiply-add, every step exact or with an error below 2⁻⁹⁰ relative), giving
//! `hi + lo` with `|lo| ≤ ½ ulp(hi)` and a total error below 1/1000 ulp of the result. `hi`
//! is then the correctly rounded value unless the exact value is close to the midpoint
//! between two doubles, and so is the C library's result wherever its own error is below
//! 0.5 + (distance to the midpoint) ulp. A lane is kept only when `hi + lo·KEEP` still
//! rounds to `hi`, i.e. when its exact value is far enough from a midpoint (the test is one
//! fused multiply-add and uses the right spacing below a power of two): at least 0.029 ulp
//! for `exp` (glibc documents 0.511 ulp) and 0.055 ulp for `atan2` (glibc's largest error
//! measured on 4·10⁶ arguments is 0.521 ulp: `double_double`'s test of the C library).
//! Every other lane is recomputed by the C library itself: about 6 % of the `exp` and 12 %
//! of the `atan2` lanes.
//!
//! `hypot` is not correctly rounded in glibc (0.79 ulp documented), so glibc's algorithm is
//! replicated instead ([`V::hypot_exact`]).
//!
//! [`lanes_are_this_c_library`] checks all three against the C library at first use.
//!
//! Domains evaluated in lanes (every other argument goes to the C library): `exp(x)` for
//! −700 < x ≤ 0; `atan2(y, x)` and `hypot(x, y)` for |x|, |y| in (2⁻⁴⁵⁰, 2⁴⁵⁰) (so never for
//! a zero, infinity or NaN).

#![allow(unsafe_code)]

use std::sync::OnceLock;

use crate::Real;
use crate::numerics::double_double as dd;
use crate::numerics::lanes::{INV_FACTORIALS, LANES, Simd, V};

/// `exp` lanes with `|lo|·KEEP_EXP` beyond half an ulp go to the C library: kept lanes are
/// ≥ 0.029 ulp from a midpoint (glibc documents 0.511 ulp).
pub(crate) const KEEP_EXP: Real = 1.0 + 1.0 / 16.0;

/// The same for `atan2`: kept lanes are ≥ 0.055 ulp from a midpoint (glibc's errors measured
/// here reach 0.521 ulp).
pub(crate) const KEEP_ATAN2: Real = 1.0 + 1.0 / 8.0;

/// Adding 1.5·2⁵² rounds a double below 2⁵¹ in magnitude to an integer.
const ROUND: Real = 6_755_399_441_055_744.0;

/// Table points per unit: `exp` uses 2^(j/32), `atan2` atan(k/32).
const STEPS: usize = 32;

/// `(s, e)` with `s = fl(a + b)` and `s + e = a + b` exactly.
#[inline(always)]
fn two_sum<S: Simd>(a: V<S>, b: V<S>) -> (V<S>, V<S>) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// [`two_sum`] for `|a| ≥ |b|` (or `a = 0`).
#[inline(always)]
fn fast_two_sum<S: Simd>(a: V<S>, b: V<S>) -> (V<S>, V<S>) {
    let s = a + b;
    (s, b - (s - a))
}

/// `(p, e)` with `p = fl(a·b)` and `p + e = a·b` exactly.
#[inline(always)]
fn two_prod<S: Simd>(a: V<S>, b: V<S>) -> (V<S>, V<S>) {
    let p = a * b;
    (p, a.mul_add(b, -p))
}

/// Lanes of `hi + lo` that are not safely away from a rounding midpoint, as bits.
#[inline(always)]
fn unsure<S: Simd>(hi: V<S>, lo: V<S>, keep: Real) -> u32 {
    (lo.mul_add(V::splat(keep), hi)).ne(hi).bits()
}

/// Every lane, as bits.
#[inline(always)]
fn lane_mask<S: Simd>() -> u32 {
    u32::MAX >> (32 - S::N)
}

/// Lanes of `a` in (2⁻⁴⁵⁰, 2⁴⁵⁰) in magnitude, as bits.
#[inline(always)]
fn moderate<S: Simd>(a: V<S>) -> u32 {
    let a = a.abs();
    a.gt(V::splat(Real::from_bits(0x03d0_0000_0000_0000)))
        .and(a.lt(V::splat(Real::from_bits(0x7c10_0000_0000_0000))))
        .bits()
}

/// `table[idx]` lane by lane ([`Simd::gather`]).
#[inline(always)]
fn gather<S: Simd>(table: &[Real], idx: V<S>) -> V<S> {
    V::new(S::gather(table, idx.0))
}

/// The most lanes an instruction set here has ([`crate::numerics::lanes::Two`] of eight).
const MAX_LANES: usize = 4 * LANES;

/// Replaces the lanes in `redo` of `value` by `f` of the lanes of `args`.
#[inline(always)]
fn redo<S: Simd, const A: usize>(
    value: V<S>,
    redo: u32,
    args: [V<S>; A],
    f: impl Fn([Real; A]) -> Real,
) -> V<S> {
    if redo == 0 {
        return value;
    }
    let mut out = [0.0; MAX_LANES];
    S::store(value.0, &mut out, 0);
    let mut lanes = [[0.0; MAX_LANES]; A];
    for (l, a) in lanes.iter_mut().zip(args) {
        S::store(a.0, l, 0);
    }
    let mut bits = redo;
    while bits != 0 {
        let l = bits.trailing_zeros() as usize;
        out[l] = f(std::array::from_fn(|k| lanes[k][l]));
        bits &= bits - 1;
    }
    V::load(&out, 0)
}

/// The tables, in double-double (`hi` rounded, `lo` the rest).
#[derive(Debug)]
pub(crate) struct Tables {
    /// 2^(j/32), j = 0..32.
    exp_hi: [Real; STEPS],
    exp_lo: [Real; STEPS],
    /// atan(k/32), k = 0..=32.
    atan_hi: [Real; STEPS + 1],
    atan_lo: [Real; STEPS + 1],
}

impl Tables {
    /// Computed once, in scalar double-double arithmetic ([`dd`]).
    pub(crate) fn get() -> &'static Tables {
        static TABLES: OnceLock<Tables> = OnceLock::new();
        TABLES.get_or_init(|| {
            let mut t = Tables {
                exp_hi: [0.0; STEPS],
                exp_lo: [0.0; STEPS],
                atan_hi: [0.0; STEPS + 1],
                atan_lo: [0.0; STEPS + 1],
            };
            let step = (0..5).fold(dd::Dd::from(2.0), |x, _| x.sqrt());
            let mut power = dd::Dd::from(1.0);
            for j in 0..STEPS {
                (t.exp_hi[j], t.exp_lo[j]) = (power.hi, power.lo);
                power = power * step;
            }
            for k in 0..=STEPS {
                let a = dd::atan(k as Real / STEPS as Real);
                (t.atan_hi[k], t.atan_lo[k]) = (a.hi, a.lo);
            }
            t
        })
    }
}

impl<S: Simd> V<S> {
    /// The C library's `exp(self)`, bit for bit.
    ///
    /// `x = k·ln2/32 + r` with k an integer and |r| ≤ ln2/64 (r exact in two parts);
    /// `e^x = 2^(k div 32) · 2^((k mod 32)/32) · e^r`, with e^r − 1 − r by its Taylor
    /// polynomial to degree 7 (truncation 5e-21).
    #[inline(always)]
    pub(crate) fn exp_exact(self, t: &Tables) -> Self {
        let (value, bad) = self.exp_parts(t);
        redo(value, bad, [self], |[x]| x.exp())
    }

    /// [`V::exp_exact`] before the C library redoes the lanes in the mask.
    #[inline(always)]
    fn exp_parts(self, t: &Tables) -> (Self, u32) {
        const LN2_32_HI: Real = std::f64::consts::LN_2 / 32.0;
        const LN2_32_LO: Real = 2.319_046_813_846_299_6e-17 / 32.0;
        let s = Self::splat;
        let x = self;
        let inside = x.gt(s(-700.0)).and(x.le(s(0.0)));
        let ok = inside.bits();
        let x = inside.select(x, s(0.0));
        let k = x.mul_add(s(32.0 / std::f64::consts::LN_2), s(ROUND)) - s(ROUND);
        // k·ln2/32 in three parts; x − k·LN2_32_HI is exact (Sterbenz).
        let (p, pe) = two_prod(k, s(LN2_32_HI));
        let c = k.mul_add(s(LN2_32_LO), pe);
        let (rh, rl) = two_sum(x - p, -c);
        let tail = (rh * rh) * rh.poly(&INV_FACTORIALS[2..8]);
        let q = rh.mul_add(rl, rl) + tail;
        // k = 32·e + j, 0 ≤ j < 32.
        let e = (k.mul_add(s(1.0 / 32.0), s(-15.5 / 32.0)) + s(ROUND)) - s(ROUND);
        let j = e.mul_add(s(-32.0), k);
        let th = gather(&t.exp_hi, j);
        let tl = gather(&t.exp_lo, j);
        // T·(1 + rh + q) = th + th·rh + (th·q + tl·(1 + rh)).
        let small = th.mul_add(q, tl.mul_add(rh, tl));
        let (ph, pl) = two_prod(th, rh);
        let (a, ae) = fast_two_sum(th, ph);
        let (hi, lo) = fast_two_sum(a, ae + (pl + small));
        let bad = unsure(hi, lo, KEEP_EXP) | (!ok & lane_mask::<S>());
        (Self::new(S::ldexp(hi.0, e.0)), bad)
    }

    /// glibc's `hypot(self, y)` (2.35 and later, built without FMA as on x86-64), bit for
    /// bit: the rounded √(a² + b²) with the correction of Borges' "An Improved Algorithm for
    /// hypot(a, b)" (arXiv:1904.09481, MyHypot3), every operation unfused in its order, and
    /// `a + b` where b ≤ a·2⁻⁵⁴. Not a correctly rounded value (glibc documents 0.79 ulp),
    /// so nothing is redone but the lanes outside (2⁻⁴⁵⁰, 2⁴⁵⁰), where glibc scales; a C
    /// library whose `hypot` is another is found by [`lanes_are_this_c_library`].
    #[inline(always)]
    pub(crate) fn hypot_exact(self, y: Self) -> Self {
        let (value, bad) = self.hypot_parts(y);
        redo(value, bad, [self, y], |[x, y]| x.hypot(y))
    }

    /// [`V::hypot_exact`] before the C library redoes the lanes in the mask.
    #[inline(always)]
    fn hypot_parts(self, y: Self) -> (Self, u32) {
        let s = Self::splat;
        let x = self;
        let ok = moderate(x) & moderate(y);
        let (x, y) = (x.abs(), y.abs());
        let small = x.lt(y);
        let ax = small.select(y, x);
        let ay = small.select(x, y);
        let h = (ax * ax + ay * ay).sqrt();
        let two = s(2.0);
        // h ≤ 2·ay: δ = h − ay.
        let da = h - ay;
        let t1a = ax * (two * da - ax);
        let t2a = (da - two * (ax - ay)) * da;
        // Else δ = h − ax.
        let db = h - ax;
        let t1b = two * db * (ax - two * ay);
        let t2b = (s(4.0) * db - ay) * ay + db * db;
        let near = h.le(two * ay);
        let (t1, t2) = (near.select(t1a, t1b), near.select(t2a, t2b));
        let h = h - (t1 + t2) / (two * h);
        let value = ay.le(ax * s(Real::EPSILON / 4.0)).select(ax + ay, h);
        (value, !ok & lane_mask::<S>())
    }

    /// The C library's `atan2(self, x)`, bit for bit.
    ///
    /// With `t = min(|x|,|y|)/max(|x|,|y|)` (in two parts) and `c = round(32t)/32`,
    /// atan t = atan c + atan v, `v = (t − c)/(1 + t·c)`, |v| ≤ 1/64; atan v − v by its
    /// Taylor polynomial to degree 13; the octant restored as `B + σ·atan t` with B ∈
    /// {0, π/2, π} in two parts and σ = ±1, and the sign of y.
    #[inline(always)]
    pub(crate) fn atan2_exact(self, x: Self, t: &Tables) -> Self {
        let (value, bad) = self.atan2_parts(x, t);
        redo(value, bad, [self, x], |[y, x]| y.atan2(x))
    }

    /// [`V::atan2_exact`] before the C library redoes the lanes in the mask.
    #[inline(always)]
    fn atan2_parts(self, x: Self, t: &Tables) -> (Self, u32) {
        const PI_LO: Real = 1.224_646_799_147_353_2e-16;
        use std::f64::consts::{FRAC_PI_2, PI};
        const C: [Real; 6] = [
            -1.0 / 3.0,
            1.0 / 5.0,
            -1.0 / 7.0,
            1.0 / 9.0,
            -1.0 / 11.0,
            1.0 / 13.0,
        ];
        let s = Self::splat;
        let y = self;
        let ok = moderate(x) & moderate(y);
        let (ax, ay) = (x.abs(), y.abs());
        let swap = ay.gt(ax);
        let num = ax.min(ay);
        let den = ax.max(ay);
        // t = num/den in two parts from one reciprocal: th is within about an ulp of the
        // quotient, the fused remainder nearly exact, so th + tl errs by ~2⁻¹⁰⁴ relative.
        let rd = s(1.0) / den;
        let th = num * rd;
        let tl = (-th).mul_add(den, num) * rd;
        let k = th.mul_add(s(STEPS as Real), s(ROUND)) - s(ROUND);
        let c = k * s(1.0 / STEPS as Real);
        // Exact: Sterbenz for k ≥ 1, c = 0 otherwise.
        let nh = th - c;
        // 1 + t·c in two parts (the fused residual is exact).
        let dh = th.mul_add(c, s(1.0));
        let dl = th.mul_add(c, s(1.0) - dh) + tl * c;
        let rdh = s(1.0) / dh;
        let vh = nh * rdh;
        let vl = ((-vh).mul_add(dh, nh) + tl - vh * dl) * rdh;
        let v2 = vh * vh;
        let tail = (vh * v2) * v2.poly(&C);
        let ah = gather(&t.atan_hi, k);
        let al = gather(&t.atan_lo, k);
        let (r0, re) = two_sum(ah, vh);
        let (r, rl) = fast_two_sum(r0, re + (al + (vl + tail)));
        // Octant: B + σ·r.
        let neg_x = x.sign_negative();
        let zero = s(0.0);
        let base_hi = swap.select(s(FRAC_PI_2), neg_x.select(s(PI), zero));
        let base_lo = swap.select(s(PI_LO / 2.0), neg_x.select(s(PI_LO), zero));
        // σ = −1 for exactly one of `swap` and `neg_x`.
        let flip = swap.select(neg_x.select(s(1.0), s(-1.0)), neg_x.select(s(-1.0), s(1.0)));
        let (b0, be) = two_sum(base_hi, flip * r);
        let (hi, lo) = fast_two_sum(b0, be + flip.mul_add(rl, base_lo));
        let bad = unsure(hi, lo, KEEP_ATAN2) | (!ok & lane_mask::<S>());
        (hi.copysign(y), bad)
    }
}

/// One of the three functions, for [`eval_on`].
#[derive(Debug, Clone, Copy)]
pub(crate) enum Func {
    Exp,
    Atan2,
    Hypot,
}

/// `f(a[k], b[k])` into `out[k]` on a chosen instruction set (lengths a multiple of eight);
/// returns how many lanes went to the C library.
pub(crate) fn eval_on(
    level: crate::numerics::social_lanes::Level,
    f: Func,
    a: &[Real],
    b: &[Real],
    out: &mut [Real],
) -> usize {
    use crate::numerics::social_lanes::Level;
    #[inline(always)]
    fn run<S: Simd>(f: Func, a: &[Real], b: &[Real], out: &mut [Real]) -> usize {
        let t = Tables::get();
        let mut redone = 0;
        for at in (0..a.len()).step_by(LANES) {
            let (x, y) = (V::<S>::load(a, at), V::<S>::load(b, at));
            let (value, bad) = match f {
                Func::Exp => x.exp_parts(t),
                Func::Atan2 => x.atan2_parts(y, t),
                Func::Hypot => x.hypot_parts(y),
            };
            redone += bad.count_ones() as usize;
            redo(value, bad, [x, y], |[a, b]| f.libm(a, b)).store(out, at);
        }
        redone
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx2,fma")]
    fn avx2(f: Func, a: &[Real], b: &[Real], out: &mut [Real]) -> usize {
        run::<crate::numerics::lanes::Avx2>(f, a, b, out)
    }
    #[cfg(target_arch = "x86_64")]
    #[target_feature(enable = "avx512f,avx512dq")]
    fn avx512(f: Func, a: &[Real], b: &[Real], out: &mut [Real]) -> usize {
        run::<crate::numerics::lanes::Avx512>(f, a, b, out)
    }
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: the tests pass only levels from `Level::available`.
        Level::Avx2 => unsafe { avx2(f, a, b, out) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx512 => unsafe { avx512(f, a, b, out) },
        _ => run::<crate::numerics::lanes::Portable>(f, a, b, out),
    }
}

/// Uniform in [0, 1) from a counter (splitmix64).
pub(crate) fn uniform(seed: u64) -> impl FnMut() -> Real {
    let mut state = seed;
    move || {
        state = state.wrapping_add(0x9e37_79b9_7f4a_7c15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xbf58_476d_1ce4_e5b9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94d0_49bb_1331_11eb);
        ((z ^ (z >> 31)) >> 11) as Real / (1u64 << 53) as Real
    }
}

/// Arguments over each function's whole domain and the social force's range, with the
/// edges and values outside (which go to the C library).
pub(crate) fn arguments(f: Func, n: usize) -> (Vec<Real>, Vec<Real>) {
    let mut u = uniform(f as u64 + 1);
    let mut a = Vec::with_capacity(n);
    let mut b = Vec::with_capacity(n);
    let edges = [
        0.0,
        -0.0,
        1.0,
        -1.0,
        -700.0,
        -699.999,
        1e-300,
        -1e-300,
        1e300,
        Real::INFINITY,
        Real::NEG_INFINITY,
        Real::NAN,
        Real::MIN_POSITIVE,
        5e-324,
    ];
    for (k, &e) in edges.iter().enumerate() {
        a.push(e);
        b.push(edges[(k * 5 + 3) % edges.len()]);
    }
    while a.len() < n {
        let (x, y) = match f {
            Func::Exp if a.len() % 2 == 0 => (-40.0 * u(), 0.0),
            Func::Exp => (-700.0 * u(), 0.0),
            _ if a.len() % 3 == 0 => {
                // The unit vectors the force takes atan2 of, every angle.
                let angle = std::f64::consts::TAU * u();
                (angle.sin(), angle.cos())
            }
            _ => {
                let scale = (2.0 as Real).powi((u() * 60.0) as i32 - 30);
                (scale * (2.0 * u() - 1.0), (2.0 * u() - 1.0))
            }
        };
        a.push(x);
        b.push(y);
    }
    (a, b)
}

/// Whether the lanes give this C library's bits: each function on 4096 arguments of
/// [`arguments`] on `level`, against the C library. Checked once per level; where it fails
/// (a C library whose `hypot` is not glibc's, or whose `exp` or `atan2` errs by more than
/// the margins allow), the bit-exact profile runs its scalar loop.
pub(crate) fn lanes_are_this_c_library(level: crate::numerics::social_lanes::Level) -> bool {
    use crate::numerics::social_lanes::Level;
    static CHECKED: [OnceLock<bool>; 3] = [OnceLock::new(), OnceLock::new(), OnceLock::new()];
    let slot = match level {
        Level::Portable => 0,
        Level::Avx2 => 1,
        Level::Avx512 => 2,
    };
    *CHECKED[slot].get_or_init(|| {
        [Func::Exp, Func::Atan2, Func::Hypot].into_iter().all(|f| {
            let (a, b) = arguments(f, 4096);
            let mut got = vec![0.0; a.len()];
            eval_on(level, f, &a, &b, &mut got);
            got.iter().zip(a.iter().zip(&b)).all(|(g, (&x, &y))| {
                let want = f.libm(x, y);
                g.to_bits() == want.to_bits() || (g.is_nan() && want.is_nan())
            })
        })
    })
}

impl Func {
    /// The C library's value.
    pub(crate) fn libm(self, a: Real, b: Real) -> Real {
        match self {
            Func::Exp => a.exp(),
            Func::Atan2 => a.atan2(b),
            Func::Hypot => a.hypot(b),
        }
    }
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;
    use crate::numerics::social_lanes::Level;

    /// Arguments per check: `default`, or `SOCIALFORCE_CHECK_ARGUMENTS` (e.g. 10⁷ in a
    /// release build, as done for `docs/socialforce.md`).
    pub(crate) fn arguments_per_check(default: usize) -> usize {
        std::env::var("SOCIALFORCE_CHECK_ARGUMENTS")
            .ok()
            .and_then(|v| v.parse().ok())
            .unwrap_or(default)
    }

    fn check(f: Func, n: usize) -> Vec<Real> {
        let (a, b) = arguments(f, n);
        let want: Vec<Real> = a.iter().zip(&b).map(|(&x, &y)| f.libm(x, y)).collect();
        let mut shares = Vec::new();
        for level in Level::available() {
            let mut got = vec![0.0; n];
            let redone = eval_on(level, f, &a, &b, &mut got);
            for k in 0..n {
                assert!(
                    got[k].to_bits() == want[k].to_bits() || (got[k].is_nan() && want[k].is_nan()),
                    "{level:?} {f:?}({}, {}) = {} where the C library gives {}",
                    a[k],
                    b[k],
                    got[k],
                    want[k]
                );
            }
            shares.push(redone as Real / n as Real);
        }
        shares
    }

    #[test]
    fn exp_is_the_c_librarys_to_the_bit() {
        let shares = check(Func::Exp, arguments_per_check(1 << 16));
        assert!(shares.iter().all(|&s| s < 0.15), "{shares:?}");
    }

    #[test]
    fn atan2_is_the_c_librarys_to_the_bit() {
        let shares = check(Func::Atan2, arguments_per_check(1 << 16));
        assert!(shares.iter().all(|&s| s < 0.15), "{shares:?}");
    }

    #[test]
    fn hypot_is_the_c_librarys_to_the_bit() {
        let shares = check(Func::Hypot, arguments_per_check(1 << 16));
        assert!(shares.iter().all(|&s| s < 0.15), "{shares:?}");
    }
}
