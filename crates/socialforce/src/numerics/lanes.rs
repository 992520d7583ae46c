//! Eight `f64` lanes on three instruction sets (a plain array, AVX2, AVX-512), with the
//! arithmetic, comparisons, `exp` and `atan2` the corrected social force needs.
//!
//! The math is written once over [`V`], generic in the instruction set [`Simd`], and
//! compiled for each of them inside a `#[target_feature]` function chosen at run time
//! ([`crate::numerics::social_lanes`]). Only `+ − × ÷ √`, fused multiply-add, min/max,
//! comparisons and bit operations are used, each correctly rounded (the plain array's
//! `mul_add` is the C library's `fma` where the processor has no FMA unit: the same result,
//! slowly), and the lanes never mix (sums across lanes go through [`V::sum`] in one fixed
//! order), so every instruction set gives the same bits: results do not depend on the
//! processor.
//!
//! `exp` and `atan2` are our own polynomials (Cody–Waite reduction and a degree-13 Taylor
//! polynomial; octant reduction and a degree-11 fit of atan(z)/z on |z| ≤ tan(π/8)), within
//! 3 ulp of the C library (tested).

#![allow(unsafe_code)]

use std::marker::PhantomData;

use crate::Real;
use std::ops::{Add, Div, Mul, Neg, Sub};

/// Lanes per vector.
pub(crate) const LANES: usize = 8;

/// 1/k! for k = 0..14: Taylor coefficients of eˣ.
pub(crate) const INV_FACTORIALS: [Real; 14] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
    1.0 / 40_320.0,
    1.0 / 362_880.0,
    1.0 / 3_628_800.0,
    1.0 / 39_916_800.0,
    1.0 / 479_001_600.0,
    1.0 / 6_227_020_800.0,
];

/// The constant of [`Simd::rsqrt_seed`] (Lomont's for `f64`; the guess's relative error is
/// below 3.5 % for every positive normal argument).
pub(crate) const RSQRT_MAGIC: u64 = 0x5fe6_eb50_c7b5_37a9;

/// One instruction set: a register of eight `f64` (`R`) and a mask of eight lanes (`K`).
///
/// Every function is `#[inline(always)]` and meant to run inside a function compiled for
/// the instruction set (the caller's obligation; see the `SAFETY` notes of the dispatch).
pub(crate) trait Simd: Copy {
    /// Lanes per register.
    const N: usize;
    type R: Copy;
    type K: Copy;
    fn splat(x: Real) -> Self::R;
    /// Lanes `at..at + N` of `xs` (which must be that long).
    fn load(xs: &[Real], at: usize) -> Self::R;
    fn store(r: Self::R, xs: &mut [Real], at: usize);
    fn add(a: Self::R, b: Self::R) -> Self::R;
    fn sub(a: Self::R, b: Self::R) -> Self::R;
    fn mul(a: Self::R, b: Self::R) -> Self::R;
    fn div(a: Self::R, b: Self::R) -> Self::R;
    /// `a·b + c` rounded once (fused multiply-add; in software where the processor has
    /// none, with the same result).
    fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R;
    fn sqrt(a: Self::R) -> Self::R;
    /// `if a < b { a } else { b }` lane by lane.
    fn min(a: Self::R, b: Self::R) -> Self::R;
    /// `if a > b { a } else { b }` lane by lane.
    fn max(a: Self::R, b: Self::R) -> Self::R;
    fn lt(a: Self::R, b: Self::R) -> Self::K;
    fn le(a: Self::R, b: Self::R) -> Self::K;
    fn gt(a: Self::R, b: Self::R) -> Self::K;
    fn ne(a: Self::R, b: Self::R) -> Self::K;
    fn and(a: Self::K, b: Self::K) -> Self::K;
    /// The mask as bits, lane 0 lowest.
    fn bits(k: Self::K) -> u32;
    /// `a` where `k`, else `b`.
    fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R;
    /// Lanes whose sign bit is set.
    fn sign_negative(a: Self::R) -> Self::K;
    /// `|a|` (sign bit cleared).
    fn abs(a: Self::R) -> Self::R;
    /// `a` with the sign bit of `b`.
    fn copysign(a: Self::R, b: Self::R) -> Self::R;
    /// The bits of `a` shifted left by 52, as `f64`: `2^(m − 1023)` for `a = 1.5·2⁵² + m`.
    fn shl52(a: Self::R) -> Self::R;
    /// The first guess of `1/√a` for [`V::rsqrt`]: the bits `RSQRT_MAGIC − (bits(a) >> 1)`
    /// (integer arithmetic, so the same on every instruction set), within 3.5 % of `1/√a`
    /// for a positive normal `a`.
    fn rsqrt_seed(a: Self::R) -> Self::R;
    /// `table[i]` for each lane's `i`, an integral value below 2³¹; indices below 0 (and
    /// NaN) read entry 0, those past the end the last entry. By default lane by lane through
    /// memory; AVX2 and AVX-512 have gather instructions, with the same result (the tests of
    /// `exact_lanes`, whose tables it reads, run on every instruction set).
    #[inline(always)]
    fn gather(table: &[Real], idx: Self::R) -> Self::R {
        let mut buf = [0.0; 4 * LANES];
        Self::store(idx, &mut buf, 0);
        let last = table.len() - 1;
        for o in &mut buf[..Self::N] {
            // `as` saturates (NaN and negatives → 0).
            *o = table[(*o as usize).min(last)];
        }
        Self::load(&buf, 0)
    }
    /// Writes the lanes of `r` whose bit is set in `keep`, in lane order, to `xs[at..]`,
    /// one after another. May write up to `Self::N` entries from `at` (those past the kept
    /// lanes arbitrary). By default lane by lane through memory; AVX-512 has one
    /// instruction for it (`vcompresspd`), with the same result.
    #[inline(always)]
    fn compress_store(r: Self::R, keep: u32, xs: &mut [Real], at: usize) {
        let mut buf = [0.0; 4 * LANES];
        Self::store(r, &mut buf, 0);
        compress_lanes(&buf, keep, xs, at);
    }
    /// `p·2ᵏ` for integral `k` in [−1010, 0] and `p` in [½, 2]: exact, as the result is
    /// normal. By default `2ᵏ` is put into the exponent bits and multiplied; AVX-512 has
    /// one instruction for it (`vscalefpd`), with the same result.
    #[inline(always)]
    fn ldexp(p: Self::R, k: Self::R) -> Self::R {
        // Adding 1.5·2⁵² + 1023 leaves k + 1023 in the low mantissa bits.
        Self::mul(
            p,
            Self::shl52(Self::add(k, Self::splat(6_755_399_441_055_744.0 + 1023.0))),
        )
    }
}

/// The lanes of `lanes` whose bit is set in `keep`, in lane order, written one after
/// another to `xs[at..]`: [`Simd::compress_store`] lane by lane (and its `f32` twin's).
#[inline(always)]
pub(crate) fn compress_lanes<T: Copy>(lanes: &[T], keep: u32, xs: &mut [T], at: usize) {
    let mut bits = keep;
    let mut n = at;
    while bits != 0 {
        xs[n] = lanes[bits.trailing_zeros() as usize];
        bits &= bits - 1;
        n += 1;
    }
}

/// Eight lanes of instruction set `S`, with operators.
#[derive(Clone, Copy)]
pub(crate) struct V<S: Simd>(pub(crate) S::R, PhantomData<S>);

/// Eight lane conditions of instruction set `S`.
#[derive(Clone, Copy)]
pub(crate) struct M<S: Simd>(pub(crate) S::K, PhantomData<S>);

macro_rules! op {
    ($trait:ident, $fn:ident) => {
        impl<S: Simd> $trait for V<S> {
            type Output = V<S>;
            #[inline(always)]
            fn $fn(self, rhs: V<S>) -> V<S> {
                V::new(S::$fn(self.0, rhs.0))
            }
        }
    };
}
op!(Add, add);
op!(Sub, sub);
op!(Mul, mul);
op!(Div, div);

impl<S: Simd> Neg for V<S> {
    type Output = V<S>;
    #[inline(always)]
    fn neg(self) -> V<S> {
        V::new(S::sub(S::splat(-0.0), self.0))
    }
}

impl<S: Simd> V<S> {
    #[inline(always)]
    pub(crate) fn new(r: S::R) -> Self {
        Self(r, PhantomData)
    }
    #[inline(always)]
    pub(crate) fn splat(x: Real) -> Self {
        Self::new(S::splat(x))
    }
    #[inline(always)]
    pub(crate) fn load(xs: &[Real], at: usize) -> Self {
        Self::new(S::load(xs, at))
    }
    #[inline(always)]
    pub(crate) fn store(self, xs: &mut [Real], at: usize) {
        S::store(self.0, xs, at)
    }
    /// [`Simd::compress_store`].
    #[inline(always)]
    pub(crate) fn compress_store(self, keep: u32, xs: &mut [Real], at: usize) {
        S::compress_store(self.0, keep, xs, at)
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        Self::new(S::sqrt(self.0))
    }
    /// `1/√self` for a positive normal `self`, within 2 ulp: [`Simd::rsqrt_seed`]'s guess
    /// and four Newton steps `y ← y·(3/2 − (a/2)·y²)` (relative error 3.5 % → 1.8·10⁻³ →
    /// 4.6·10⁻⁶ → 3·10⁻¹¹ → rounding). Multiplications and fused multiply-adds only, where
    /// `√` and `÷` would queue on the one divider (`docs/perf.md`).
    #[inline(always)]
    pub(crate) fn rsqrt(self) -> Self {
        let s = Self::splat;
        let half = self * s(0.5);
        let mut y = Self::new(S::rsqrt_seed(self.0));
        for _ in 0..4 {
            y = y * (-(half * y)).mul_add(y, s(1.5));
        }
        y
    }
    /// `self·b + c`, rounded once.
    #[inline(always)]
    pub(crate) fn mul_add(self, b: Self, c: Self) -> Self {
        Self::new(S::mul_add(self.0, b.0, c.0))
    }
    #[inline(always)]
    pub(crate) fn abs(self) -> Self {
        Self::new(S::abs(self.0))
    }
    #[inline(always)]
    pub(crate) fn min(self, o: Self) -> Self {
        Self::new(S::min(self.0, o.0))
    }
    #[inline(always)]
    pub(crate) fn max(self, o: Self) -> Self {
        Self::new(S::max(self.0, o.0))
    }
    #[inline(always)]
    pub(crate) fn lt(self, o: Self) -> M<S> {
        M(S::lt(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn le(self, o: Self) -> M<S> {
        M(S::le(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn gt(self, o: Self) -> M<S> {
        M(S::gt(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn ne(self, o: Self) -> M<S> {
        M(S::ne(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn sign_negative(self) -> M<S> {
        M(S::sign_negative(self.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn copysign(self, sign: Self) -> Self {
        Self::new(S::copysign(self.0, sign.0))
    }
    /// The lanes of an eight-lane vector.
    #[inline(always)]
    pub(crate) fn to_array(self) -> [Real; LANES] {
        debug_assert_eq!(S::N, LANES);
        let mut out = [0.0; LANES];
        S::store(self.0, &mut out, 0);
        out
    }

    /// Lane 0.
    #[inline(always)]
    pub(crate) fn first(self) -> Real {
        let mut out = [0.0; LANES];
        S::store(self.0, &mut out, 0);
        out[0]
    }

    /// The sum of the eight lanes, always as `((0+1)+(2+3))+((4+5)+(6+7))`.
    #[inline(always)]
    pub(crate) fn sum(self) -> Real {
        let a = self.to_array();
        ((a[0] + a[1]) + (a[2] + a[3])) + ((a[4] + a[5]) + (a[6] + a[7]))
    }

    /// `Σ c[k]·selfᵏ` (lowest power first, at most 16 terms) by Estrin's scheme: pairs
    /// `c[2i] + c[2i+1]·x`, then pairs of those with `x²`, with `x⁴`, …: about log₂(n)
    /// dependent steps where Horner's rule takes n.
    ///
    /// Why: the pair loop was waiting on its polynomials' chains (every step depending on
    /// the last), not on arithmetic throughput; the same width ran as fast on AVX2.
    #[inline(always)]
    pub(crate) fn poly(self, c: &[Real]) -> Self {
        debug_assert!(!c.is_empty() && c.len() <= 16);
        let mut terms = [Self::splat(0.0); 16];
        for (t, c) in terms.iter_mut().zip(c) {
            *t = Self::splat(*c);
        }
        let mut len = c.len();
        let mut power = self;
        while len > 1 {
            let half = len / 2;
            for i in 0..half {
                terms[i] = terms[2 * i + 1].mul_add(power, terms[2 * i]);
            }
            if len % 2 == 1 {
                terms[half] = terms[len - 1];
            }
            len = half + len % 2;
            if len > 1 {
                power = power * power;
            }
        }
        terms[0]
    }

    /// `numpy.sign`: −1, 0 or 1 (0 for ±0).
    #[inline(always)]
    pub(crate) fn signum0(self) -> Self {
        let zero = Self::splat(0.0);
        let one = Self::splat(1.0);
        self.gt(zero)
            .select(one, self.lt(zero).select(Self::splat(-1.0), zero))
    }

    /// `eˣ` for `x ≤ 0`; lanes below −700 (results under 1e-304) give 0.
    ///
    /// `x = k·ln 2 + r` with `k` rounded to nearest and |r| ≤ ln 2 / 2 (ln 2 split in two
    /// so that `k·ln2_hi` is exact), `eʳ` by its Taylor polynomial to degree 13 (truncation
    /// below 5e-18), then scaled by `2ᵏ` ([`Simd::ldexp`]).
    #[inline(always)]
    pub(crate) fn exp_nonpositive(self) -> Self {
        const LOG2_E: Real = std::f64::consts::LOG2_E;
        const LN2_HI: Real = Real::from_bits(0x3fe6_2e42_fee0_0000);
        const LN2_LO: Real = 1.908_214_929_270_587_7e-10; // ln 2 − LN2_HI
        // Adding 1.5·2⁵² rounds to an integer held in the low mantissa bits.
        const ROUND: Real = 6_755_399_441_055_744.0;

        let s = Self::splat;
        let tiny = self.lt(s(-700.0));
        let x = self.max(s(-700.0)).min(s(0.0));
        let k = x.mul_add(s(LOG2_E), s(ROUND)) - s(ROUND);
        let r = k.mul_add(s(-LN2_LO), k.mul_add(s(-LN2_HI), x));
        let p = r.poly(&INV_FACTORIALS);
        tiny.select(s(0.0), Self::new(S::ldexp(p.0, k.0)))
    }

    /// `atan2(self, x)`: the angle of `(x, self)` in [−π, π], with the C library's signs of
    /// zero (`atan2(±0, +0) = ±0`, `atan2(±0, −0) = ±π`).
    ///
    /// With `a = min(|x|, |y|)` and `b = max(|x|, |y|)`, atan(a/b) comes from one division:
    /// `z = a/b` when `a ≤ tan(π/8)·b`, else `z = (a − b)/(a + b)` and π/4 is added; then
    /// `atan z = z·P(z²)`; the octant is restored by `π/2 −`, `π −` and the sign of y, with
    /// π's rounding error added last (the sums cancel near the octant edges).
    #[inline(always)]
    pub(crate) fn atan2(self, x: Self) -> Self {
        const TAN_PI_8: Real = 0.414_213_562_373_095_05;
        // atan(z)/z = P(z²) on z² ≤ tan²(π/8), lowest power first (a Chebyshev fit,
        // relative error 4.5e-16).
        const P: [Real; 12] = [
            1.0,
            -0.333_333_333_333_295_84,
            0.199_999_999_990_862_9,
            -0.142_857_141_971_104_13,
            0.111_111_067_027_612_7,
            -0.090_907_810_531_518_82,
            0.076_899_830_002_988_92,
            -0.066_394_010_590_388_46,
            0.056_744_542_530_025_61,
            -0.042_527_719_297_234_08,
            0.017_944_267_876_031_64,
            0.004_279_241_075_559_763,
        ];
        const PI_LO: Real = 1.224_646_799_147_353_2e-16;
        use std::f64::consts::{FRAC_PI_2, FRAC_PI_4, PI};
        let s = Self::splat;
        let y = self;
        let (ax, ay) = (x.abs(), y.abs());
        let swap = ay.gt(ax);
        let a = ax.min(ay);
        let b = ax.max(ay);
        let far = a.gt(s(TAN_PI_8) * b);
        let num = far.select(a - b, a);
        let den = far.select(a + b, b);
        // den = 0 only for (±0, ±0): z = 0.
        let z = den.ne(s(0.0)).select(num / den, s(0.0));
        let z2 = z * z;
        let p = z2.poly(&P);
        let base = far.select(s(FRAC_PI_4), s(0.0));
        let base_lo = far.select(s(PI_LO / 4.0), s(0.0));
        // Not fused: at the π/8 edge the fused form is 3.2 ulp off, this one 2.6.
        let mut angle = base + (z * p + base_lo);
        angle = swap.select(s(FRAC_PI_2) + (s(PI_LO / 2.0) - angle), angle);
        angle = x.sign_negative().select(s(PI) + (s(PI_LO) - angle), angle);
        angle.copysign(y)
    }
}

impl<S: Simd> M<S> {
    /// `a` where the condition holds, else `b`.
    #[inline(always)]
    pub(crate) fn select(self, a: V<S>, b: V<S>) -> V<S> {
        V::new(S::select(self.0, a.0, b.0))
    }
    #[inline(always)]
    pub(crate) fn and(self, o: M<S>) -> M<S> {
        M(S::and(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn bits(self) -> u32 {
        S::bits(self.0)
    }
}

/// Two registers of `S` side by side (sixteen lanes), each operation issued for both halves
/// back to back: two independent dependency chains for the processor to overlap.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Two<S>(PhantomData<S>);

impl<S: Simd> Two<S> {
    /// The low and high halves.
    #[inline(always)]
    pub(crate) fn halves(v: V<Two<S>>) -> [V<S>; 2] {
        [V::new(v.0[0]), V::new(v.0[1])]
    }
}

macro_rules! both {
    ($f:ident, $($a:expr),+) => {
        [S::$f($($a[0]),+), S::$f($($a[1]),+)]
    };
}

impl<S: Simd> Simd for Two<S> {
    const N: usize = 2 * S::N;
    type R = [S::R; 2];
    type K = [S::K; 2];
    #[inline(always)]
    fn splat(x: Real) -> Self::R {
        [S::splat(x); 2]
    }
    #[inline(always)]
    fn load(xs: &[Real], at: usize) -> Self::R {
        [S::load(xs, at), S::load(xs, at + S::N)]
    }
    #[inline(always)]
    fn store(r: Self::R, xs: &mut [Real], at: usize) {
        S::store(r[0], xs, at);
        S::store(r[1], xs, at + S::N);
    }
    #[inline(always)]
    fn add(a: Self::R, b: Self::R) -> Self::R {
        both!(add, a, b)
    }
    #[inline(always)]
    fn sub(a: Self::R, b: Self::R) -> Self::R {
        both!(sub, a, b)
    }
    #[inline(always)]
    fn mul(a: Self::R, b: Self::R) -> Self::R {
        both!(mul, a, b)
    }
    #[inline(always)]
    fn div(a: Self::R, b: Self::R) -> Self::R {
        both!(div, a, b)
    }
    #[inline(always)]
    fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
        both!(mul_add, a, b, c)
    }
    #[inline(always)]
    fn sqrt(a: Self::R) -> Self::R {
        both!(sqrt, a)
    }
    #[inline(always)]
    fn min(a: Self::R, b: Self::R) -> Self::R {
        both!(min, a, b)
    }
    #[inline(always)]
    fn max(a: Self::R, b: Self::R) -> Self::R {
        both!(max, a, b)
    }
    #[inline(always)]
    fn lt(a: Self::R, b: Self::R) -> Self::K {
        both!(lt, a, b)
    }
    #[inline(always)]
    fn le(a: Self::R, b: Self::R) -> Self::K {
        both!(le, a, b)
    }
    #[inline(always)]
    fn gt(a: Self::R, b: Self::R) -> Self::K {
        both!(gt, a, b)
    }
    #[inline(always)]
    fn ne(a: Self::R, b: Self::R) -> Self::K {
        both!(ne, a, b)
    }
    #[inline(always)]
    fn and(a: Self::K, b: Self::K) -> Self::K {
        both!(and, a, b)
    }
    #[inline(always)]
    fn bits(k: Self::K) -> u32 {
        S::bits(k[0]) | (S::bits(k[1]) << S::N)
    }
    #[inline(always)]
    fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R {
        both!(select, k, a, b)
    }
    #[inline(always)]
    fn sign_negative(a: Self::R) -> Self::K {
        both!(sign_negative, a)
    }
    #[inline(always)]
    fn abs(a: Self::R) -> Self::R {
        both!(abs, a)
    }
    #[inline(always)]
    fn copysign(a: Self::R, b: Self::R) -> Self::R {
        both!(copysign, a, b)
    }
    #[inline(always)]
    fn shl52(a: Self::R) -> Self::R {
        both!(shl52, a)
    }
    #[inline(always)]
    fn rsqrt_seed(a: Self::R) -> Self::R {
        both!(rsqrt_seed, a)
    }
    #[inline(always)]
    fn ldexp(p: Self::R, k: Self::R) -> Self::R {
        both!(ldexp, p, k)
    }
    #[inline(always)]
    fn gather(table: &[Real], idx: Self::R) -> Self::R {
        [S::gather(table, idx[0]), S::gather(table, idx[1])]
    }
}

const SIGN: u64 = 1 << 63;

/// One lane in a plain `f64`: the element-wise definition of every operation (the other
/// instruction sets do the same lane by lane), and the arithmetic of a single pair.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Scalar;

impl Simd for Scalar {
    const N: usize = 1;
    type R = Real;
    type K = bool;
    #[inline(always)]
    fn splat(x: Real) -> Real {
        x
    }
    #[inline(always)]
    fn load(xs: &[Real], at: usize) -> Real {
        xs[at]
    }
    #[inline(always)]
    fn store(r: Real, xs: &mut [Real], at: usize) {
        xs[at] = r;
    }
    #[inline(always)]
    fn add(a: Real, b: Real) -> Real {
        a + b
    }
    #[inline(always)]
    fn sub(a: Real, b: Real) -> Real {
        a - b
    }
    #[inline(always)]
    fn mul(a: Real, b: Real) -> Real {
        a * b
    }
    #[inline(always)]
    fn div(a: Real, b: Real) -> Real {
        a / b
    }
    #[inline(always)]
    fn mul_add(a: Real, b: Real, c: Real) -> Real {
        a.mul_add(b, c)
    }
    #[inline(always)]
    fn sqrt(a: Real) -> Real {
        a.sqrt()
    }
    #[inline(always)]
    fn min(a: Real, b: Real) -> Real {
        if a < b { a } else { b }
    }
    #[inline(always)]
    fn max(a: Real, b: Real) -> Real {
        if a > b { a } else { b }
    }
    #[inline(always)]
    fn lt(a: Real, b: Real) -> bool {
        a < b
    }
    #[inline(always)]
    fn le(a: Real, b: Real) -> bool {
        a <= b
    }
    #[inline(always)]
    fn gt(a: Real, b: Real) -> bool {
        a > b
    }
    #[inline(always)]
    fn ne(a: Real, b: Real) -> bool {
        a != b
    }
    #[inline(always)]
    fn and(a: bool, b: bool) -> bool {
        a & b
    }
    #[inline(always)]
    fn bits(k: bool) -> u32 {
        k as u32
    }
    #[inline(always)]
    fn select(k: bool, a: Real, b: Real) -> Real {
        if k { a } else { b }
    }
    #[inline(always)]
    fn sign_negative(a: Real) -> bool {
        a.to_bits() >> 63 == 1
    }
    #[inline(always)]
    fn abs(a: Real) -> Real {
        Real::from_bits(a.to_bits() & !SIGN)
    }
    #[inline(always)]
    fn copysign(a: Real, b: Real) -> Real {
        Real::from_bits((a.to_bits() & !SIGN) | (b.to_bits() & SIGN))
    }
    #[inline(always)]
    fn shl52(a: Real) -> Real {
        Real::from_bits(a.to_bits() << 52)
    }
    #[inline(always)]
    fn rsqrt_seed(a: Real) -> Real {
        Real::from_bits(RSQRT_MAGIC.wrapping_sub(a.to_bits() >> 1))
    }
}

/// The build's baseline: a plain array, each lane by [`Scalar`]'s operation (LLVM
/// vectorises what it can), so the two agree by construction.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Portable;

#[inline(always)]
fn each(a: [Real; LANES], f: impl Fn(Real) -> Real) -> [Real; LANES] {
    a.map(f)
}

#[inline(always)]
fn each2(a: [Real; LANES], b: [Real; LANES], f: impl Fn(Real, Real) -> Real) -> [Real; LANES] {
    std::array::from_fn(|l| f(a[l], b[l]))
}

#[inline(always)]
fn test2(a: [Real; LANES], b: [Real; LANES], f: impl Fn(Real, Real) -> bool) -> u32 {
    let mut out = 0;
    for l in 0..LANES {
        out |= (f(a[l], b[l]) as u32) << l;
    }
    out
}

impl Simd for Portable {
    const N: usize = LANES;
    type R = [Real; LANES];
    type K = u32;
    #[inline(always)]
    fn splat(x: Real) -> Self::R {
        [x; LANES]
    }
    #[inline(always)]
    fn load(xs: &[Real], at: usize) -> Self::R {
        xs[at..at + LANES].try_into().expect("eight lanes")
    }
    #[inline(always)]
    fn store(r: Self::R, xs: &mut [Real], at: usize) {
        xs[at..at + LANES].copy_from_slice(&r);
    }
    #[inline(always)]
    fn add(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::add)
    }
    #[inline(always)]
    fn sub(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::sub)
    }
    #[inline(always)]
    fn mul(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::mul)
    }
    #[inline(always)]
    fn div(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::div)
    }
    #[inline(always)]
    fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
        std::array::from_fn(|l| Scalar::mul_add(a[l], b[l], c[l]))
    }
    #[inline(always)]
    fn sqrt(a: Self::R) -> Self::R {
        each(a, Scalar::sqrt)
    }
    #[inline(always)]
    fn min(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::min)
    }
    #[inline(always)]
    fn max(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::max)
    }
    #[inline(always)]
    fn lt(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, Scalar::lt)
    }
    #[inline(always)]
    fn le(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, Scalar::le)
    }
    #[inline(always)]
    fn gt(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, Scalar::gt)
    }
    #[inline(always)]
    fn ne(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, Scalar::ne)
    }
    #[inline(always)]
    fn and(a: Self::K, b: Self::K) -> Self::K {
        a & b
    }
    #[inline(always)]
    fn bits(k: Self::K) -> u32 {
        k
    }
    #[inline(always)]
    fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R {
        std::array::from_fn(|l| Scalar::select(k & (1 << l) != 0, a[l], b[l]))
    }
    #[inline(always)]
    fn sign_negative(a: Self::R) -> Self::K {
        test2(a, a, |x, _| Scalar::sign_negative(x))
    }
    #[inline(always)]
    fn abs(a: Self::R) -> Self::R {
        each(a, Scalar::abs)
    }
    #[inline(always)]
    fn copysign(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, Scalar::copysign)
    }
    #[inline(always)]
    fn shl52(a: Self::R) -> Self::R {
        each(a, Scalar::shl52)
    }
    #[inline(always)]
    fn rsqrt_seed(a: Self::R) -> Self::R {
        each(a, Scalar::rsqrt_seed)
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{Avx2, Avx512};

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The intrinsics behind [`Avx2`] and [`Avx512`]. SAFETY (every `unsafe` block): the
    //! functions run only inside functions compiled with the instruction set, which the
    //! dispatch enables after detecting it; loads and stores are bounds-checked first.

    use super::{LANES, Simd};
    use crate::Real;
    use std::arch::x86_64::*;

    /// AVX2: two 256-bit registers.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Avx2;

    /// AVX-512F and DQ: one 512-bit register and a mask register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Avx512;

    macro_rules! two {
        ($f:ident, $a:expr, $b:expr) => {
            unsafe { [$f($a[0], $b[0]), $f($a[1], $b[1])] }
        };
    }

    /// For each 4-bit mask, the `f32` lane pairs of its set `f64` lanes in order (the
    /// permutation of [`Simd::compress_store`] on AVX2; lanes past them take lane 0).
    static COMPRESS4: [[u8; 8]; 16] = {
        let mut out = [[0u8; 8]; 16];
        let mut mask = 0;
        while mask < 16 {
            let (mut bit, mut k) = (0, 0);
            while bit < 4 {
                if mask & (1 << bit) != 0 {
                    out[mask][2 * k] = 2 * bit as u8;
                    out[mask][2 * k + 1] = 2 * bit as u8 + 1;
                    k += 1;
                }
                bit += 1;
            }
            mask += 1;
        }
        out
    };

    impl Simd for Avx2 {
        const N: usize = LANES;
        type R = [__m256d; 2];
        type K = [__m256d; 2];
        #[inline(always)]
        fn compress_store(r: Self::R, keep: u32, xs: &mut [Real], at: usize) {
            // Each half's kept lanes moved to its front by one permutation from a table
            // indexed by its four bits; the second half stored after the first's.
            let low = keep & 0xf;
            let second = at + low.count_ones() as usize;
            for (half, bits, at) in [(r[0], low, at), (r[1], (keep >> 4) & 0xf, second)] {
                let xs = &mut xs[at..at + 4];
                unsafe {
                    let bytes = &COMPRESS4[bits as usize];
                    let idx = _mm256_cvtepu8_epi32(_mm_loadl_epi64(bytes.as_ptr().cast()));
                    let moved = _mm256_permutevar8x32_ps(_mm256_castpd_ps(half), idx);
                    _mm256_storeu_pd(xs.as_mut_ptr(), _mm256_castps_pd(moved));
                }
            }
        }
        #[inline(always)]
        fn splat(x: Real) -> Self::R {
            unsafe { [_mm256_set1_pd(x); 2] }
        }
        #[inline(always)]
        fn load(xs: &[Real], at: usize) -> Self::R {
            let xs = &xs[at..at + LANES];
            unsafe {
                [
                    _mm256_loadu_pd(xs.as_ptr()),
                    _mm256_loadu_pd(xs.as_ptr().add(4)),
                ]
            }
        }
        #[inline(always)]
        fn store(r: Self::R, xs: &mut [Real], at: usize) {
            let xs = &mut xs[at..at + LANES];
            unsafe {
                _mm256_storeu_pd(xs.as_mut_ptr(), r[0]);
                _mm256_storeu_pd(xs.as_mut_ptr().add(4), r[1]);
            }
        }
        #[inline(always)]
        fn add(a: Self::R, b: Self::R) -> Self::R {
            two!(_mm256_add_pd, a, b)
        }
        #[inline(always)]
        fn sub(a: Self::R, b: Self::R) -> Self::R {
            two!(_mm256_sub_pd, a, b)
        }
        #[inline(always)]
        fn mul(a: Self::R, b: Self::R) -> Self::R {
            two!(_mm256_mul_pd, a, b)
        }
        #[inline(always)]
        fn div(a: Self::R, b: Self::R) -> Self::R {
            two!(_mm256_div_pd, a, b)
        }
        #[inline(always)]
        fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
            unsafe {
                [
                    _mm256_fmadd_pd(a[0], b[0], c[0]),
                    _mm256_fmadd_pd(a[1], b[1], c[1]),
                ]
            }
        }
        #[inline(always)]
        fn sqrt(a: Self::R) -> Self::R {
            unsafe { [_mm256_sqrt_pd(a[0]), _mm256_sqrt_pd(a[1])] }
        }
        #[inline(always)]
        fn min(a: Self::R, b: Self::R) -> Self::R {
            two!(_mm256_min_pd, a, b)
        }
        #[inline(always)]
        fn max(a: Self::R, b: Self::R) -> Self::R {
            two!(_mm256_max_pd, a, b)
        }
        #[inline(always)]
        fn lt(a: Self::R, b: Self::R) -> Self::K {
            unsafe {
                [
                    _mm256_cmp_pd::<_CMP_LT_OQ>(a[0], b[0]),
                    _mm256_cmp_pd::<_CMP_LT_OQ>(a[1], b[1]),
                ]
            }
        }
        #[inline(always)]
        fn le(a: Self::R, b: Self::R) -> Self::K {
            unsafe {
                [
                    _mm256_cmp_pd::<_CMP_LE_OQ>(a[0], b[0]),
                    _mm256_cmp_pd::<_CMP_LE_OQ>(a[1], b[1]),
                ]
            }
        }
        #[inline(always)]
        fn gt(a: Self::R, b: Self::R) -> Self::K {
            unsafe {
                [
                    _mm256_cmp_pd::<_CMP_GT_OQ>(a[0], b[0]),
                    _mm256_cmp_pd::<_CMP_GT_OQ>(a[1], b[1]),
                ]
            }
        }
        #[inline(always)]
        fn ne(a: Self::R, b: Self::R) -> Self::K {
            unsafe {
                [
                    _mm256_cmp_pd::<_CMP_NEQ_UQ>(a[0], b[0]),
                    _mm256_cmp_pd::<_CMP_NEQ_UQ>(a[1], b[1]),
                ]
            }
        }
        #[inline(always)]
        fn and(a: Self::K, b: Self::K) -> Self::K {
            two!(_mm256_and_pd, a, b)
        }
        #[inline(always)]
        fn bits(k: Self::K) -> u32 {
            unsafe { (_mm256_movemask_pd(k[0]) | (_mm256_movemask_pd(k[1]) << 4)) as u32 }
        }
        #[inline(always)]
        fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R {
            unsafe {
                [
                    _mm256_blendv_pd(b[0], a[0], k[0]),
                    _mm256_blendv_pd(b[1], a[1], k[1]),
                ]
            }
        }
        #[inline(always)]
        fn sign_negative(a: Self::R) -> Self::K {
            unsafe {
                let zero = _mm256_setzero_si256();
                let neg = |x: __m256d| {
                    _mm256_castsi256_pd(_mm256_cmpgt_epi64(zero, _mm256_castpd_si256(x)))
                };
                [neg(a[0]), neg(a[1])]
            }
        }
        #[inline(always)]
        fn abs(a: Self::R) -> Self::R {
            unsafe {
                let m = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
                [_mm256_and_pd(a[0], m), _mm256_and_pd(a[1], m)]
            }
        }
        #[inline(always)]
        fn copysign(a: Self::R, b: Self::R) -> Self::R {
            unsafe {
                let m = _mm256_castsi256_pd(_mm256_set1_epi64x(i64::MAX));
                let one = |a: __m256d, b: __m256d| {
                    _mm256_or_pd(_mm256_and_pd(a, m), _mm256_andnot_pd(m, b))
                };
                [one(a[0], b[0]), one(a[1], b[1])]
            }
        }
        #[inline(always)]
        fn shl52(a: Self::R) -> Self::R {
            unsafe {
                let one = |x: __m256d| {
                    _mm256_castsi256_pd(_mm256_slli_epi64::<52>(_mm256_castpd_si256(x)))
                };
                [one(a[0]), one(a[1])]
            }
        }
        #[inline(always)]
        fn rsqrt_seed(a: Self::R) -> Self::R {
            unsafe {
                let magic = _mm256_set1_epi64x(super::RSQRT_MAGIC as i64);
                let one = |x: __m256d| {
                    let half = _mm256_srli_epi64::<1>(_mm256_castpd_si256(x));
                    _mm256_castsi256_pd(_mm256_sub_epi64(magic, half))
                };
                [one(a[0]), one(a[1])]
            }
        }
        #[inline(always)]
        fn gather(table: &[Real], idx: Self::R) -> Self::R {
            assert!(!table.is_empty() && table.len() < 1 << 31);
            // Clamped into the table (NaN converts to i32::MIN, then 0), so every address
            // read is inside `table`.
            unsafe {
                let last = _mm_set1_epi32(table.len() as i32 - 1);
                let one = |x: __m256d| {
                    let i = _mm_max_epi32(_mm256_cvttpd_epi32(x), _mm_setzero_si128());
                    _mm256_i32gather_pd::<8>(table.as_ptr(), _mm_min_epi32(i, last))
                };
                [one(idx[0]), one(idx[1])]
            }
        }
    }

    impl Simd for Avx512 {
        const N: usize = LANES;
        type R = __m512d;
        type K = __mmask8;
        #[inline(always)]
        fn splat(x: Real) -> Self::R {
            unsafe { _mm512_set1_pd(x) }
        }
        #[inline(always)]
        fn load(xs: &[Real], at: usize) -> Self::R {
            let xs = &xs[at..at + LANES];
            unsafe { _mm512_loadu_pd(xs.as_ptr()) }
        }
        #[inline(always)]
        fn store(r: Self::R, xs: &mut [Real], at: usize) {
            let xs = &mut xs[at..at + LANES];
            unsafe { _mm512_storeu_pd(xs.as_mut_ptr(), r) }
        }
        #[inline(always)]
        fn compress_store(r: Self::R, keep: u32, xs: &mut [Real], at: usize) {
            // The register form: the one storing to memory is microcoded on AMD's Zen 4.
            let xs = &mut xs[at..at + LANES];
            unsafe { _mm512_storeu_pd(xs.as_mut_ptr(), _mm512_maskz_compress_pd(keep as u8, r)) }
        }
        #[inline(always)]
        fn add(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_add_pd(a, b) }
        }
        #[inline(always)]
        fn sub(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_sub_pd(a, b) }
        }
        #[inline(always)]
        fn mul(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_mul_pd(a, b) }
        }
        #[inline(always)]
        fn div(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_div_pd(a, b) }
        }
        #[inline(always)]
        fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
            unsafe { _mm512_fmadd_pd(a, b, c) }
        }
        #[inline(always)]
        fn sqrt(a: Self::R) -> Self::R {
            unsafe { _mm512_sqrt_pd(a) }
        }
        #[inline(always)]
        fn min(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_min_pd(a, b) }
        }
        #[inline(always)]
        fn max(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_max_pd(a, b) }
        }
        #[inline(always)]
        fn lt(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_pd_mask::<_CMP_LT_OQ>(a, b) }
        }
        #[inline(always)]
        fn le(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_pd_mask::<_CMP_LE_OQ>(a, b) }
        }
        #[inline(always)]
        fn gt(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_pd_mask::<_CMP_GT_OQ>(a, b) }
        }
        #[inline(always)]
        fn ne(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_pd_mask::<_CMP_NEQ_UQ>(a, b) }
        }
        #[inline(always)]
        fn and(a: Self::K, b: Self::K) -> Self::K {
            a & b
        }
        #[inline(always)]
        fn bits(k: Self::K) -> u32 {
            k as u32
        }
        #[inline(always)]
        fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_mask_blend_pd(k, b, a) }
        }
        #[inline(always)]
        fn sign_negative(a: Self::R) -> Self::K {
            unsafe { _mm512_cmplt_epi64_mask(_mm512_castpd_si512(a), _mm512_setzero_si512()) }
        }
        #[inline(always)]
        fn abs(a: Self::R) -> Self::R {
            unsafe {
                _mm512_castsi512_pd(_mm512_and_si512(
                    _mm512_castpd_si512(a),
                    _mm512_set1_epi64(i64::MAX),
                ))
            }
        }
        #[inline(always)]
        fn copysign(a: Self::R, b: Self::R) -> Self::R {
            unsafe {
                let m = _mm512_set1_epi64(i64::MAX);
                _mm512_castsi512_pd(_mm512_or_si512(
                    _mm512_and_si512(_mm512_castpd_si512(a), m),
                    _mm512_andnot_si512(m, _mm512_castpd_si512(b)),
                ))
            }
        }
        #[inline(always)]
        fn shl52(a: Self::R) -> Self::R {
            unsafe { _mm512_castsi512_pd(_mm512_slli_epi64::<52>(_mm512_castpd_si512(a))) }
        }
        #[inline(always)]
        fn rsqrt_seed(a: Self::R) -> Self::R {
            unsafe {
                let half = _mm512_srli_epi64::<1>(_mm512_castpd_si512(a));
                _mm512_castsi512_pd(_mm512_sub_epi64(
                    _mm512_set1_epi64(super::RSQRT_MAGIC as i64),
                    half,
                ))
            }
        }
        #[inline(always)]
        fn ldexp(p: Self::R, k: Self::R) -> Self::R {
            unsafe { _mm512_scalef_pd(p, k) }
        }
        #[inline(always)]
        fn gather(table: &[Real], idx: Self::R) -> Self::R {
            assert!(!table.is_empty() && table.len() < 1 << 31);
            // Clamped into the table (NaN converts to i64::MIN, then 0), so every address
            // read is inside `table`.
            unsafe {
                let i = _mm512_cvttpd_epi64(idx);
                let i = _mm512_max_epi64(i, _mm512_setzero_si512());
                let i = _mm512_min_epi64(i, _mm512_set1_epi64(table.len() as i64 - 1));
                _mm512_i64gather_pd::<8>(i, table.as_ptr())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    use crate::forces::social::tests::ulps;

    type P = V<Portable>;

    #[test]
    fn rsqrt_is_within_two_ulp_from_tiny_to_huge() {
        // 1/√x by √ and ÷ is itself within an ulp of the exact value.
        let mut worst: Real = 0.0;
        for k in 0..400_000 {
            let x = (-690.0 + 1380.0 * (k as Real + 0.37) / 400_000.0).exp();
            let got = P::splat(x).rsqrt().to_array()[0];
            worst = worst.max(ulps(got, 1.0 / x.sqrt()));
        }
        for x in [1e-300, Real::MIN_POSITIVE * 2.0, 0.25, 1.0, 2.0, 4.0, 1e300] {
            worst = worst.max(ulps(P::splat(x).rsqrt().to_array()[0], 1.0 / x.sqrt()));
        }
        eprintln!("rsqrt: {worst:.2} ulp from 1/sqrt");
        assert!(worst <= 2.0, "rsqrt: {worst} ulp");
    }

    #[test]
    fn exp_is_within_a_few_ulp_of_libm() {
        let mut worst: Real = 0.0;
        for k in 0..200_000 {
            let x = -700.0 * (k as Real / 200_000.0).powi(3);
            let got = P::splat(x).exp_nonpositive().to_array()[0];
            worst = worst.max(ulps(got, x.exp()));
        }
        eprintln!("exp: {worst:.2} ulp from libm");
        assert!(worst <= 3.0, "exp: {worst} ulp");
        let edge = P::load(
            &[
                0.0,
                -0.0,
                -1e-300,
                -700.0,
                -700.5,
                -1e6,
                Real::NEG_INFINITY,
                -745.0,
            ],
            0,
        )
        .exp_nonpositive()
        .to_array();
        assert_eq!(&edge[..3], &[1.0, 1.0, 1.0]);
        assert!(ulps(edge[3], (-700f64).exp()) <= 3.0);
        assert_eq!(&edge[4..], &[0.0; 4]);
    }

    #[test]
    fn atan2_is_within_a_few_ulp_of_libm_everywhere() {
        let mut worst: Real = 0.0;
        for k in 0..400_000 {
            let theta =
                -std::f64::consts::PI + std::f64::consts::TAU * (k as Real + 0.5) / 400_000.0;
            let (s, c) = theta.sin_cos();
            for scale in [1e-3, 1.0, 37.0] {
                let got = P::splat(s * scale).atan2(P::splat(c * scale)).to_array()[0];
                worst = worst.max(ulps(got, (s * scale).atan2(c * scale)));
            }
        }
        eprintln!("atan2: {worst:.2} ulp from libm");
        assert!(worst <= 3.0, "atan2: {worst} ulp");
        // Axes and signed zeros as the C library gives them.
        let ys = [0.0, -0.0, 0.0, -0.0, 1.0, -1.0, 0.0, -0.0];
        let xs = [0.0, 0.0, -0.0, -0.0, 0.0, 0.0, 1.0, -1.0];
        let got = P::load(&ys, 0).atan2(P::load(&xs, 0)).to_array();
        for l in 0..LANES {
            let want = ys[l].atan2(xs[l]);
            assert_eq!(
                got[l].to_bits(),
                want.to_bits(),
                "atan2({}, {})",
                ys[l],
                xs[l]
            );
        }
    }

    /// Every mask of eight lanes, compressed on each instruction set this processor has:
    /// the kept lanes in order, as the portable loop through memory gives them.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn compress_store_keeps_the_set_lanes_in_order_on_every_level() {
        fn run<S: Simd>() -> Vec<Real> {
            let values: [Real; LANES] = std::array::from_fn(|l| l as Real + 0.25);
            let mut out = Vec::new();
            for keep in 0..(1u32 << LANES) {
                let mut xs = [-1.0; 2 * LANES];
                V::<S>::load(&values, 0).compress_store(keep, &mut xs, 3);
                out.extend_from_slice(&xs[3..3 + keep.count_ones() as usize]);
                // What lies before `at` is untouched.
                assert!(xs[..3].iter().all(|&x| x == -1.0));
            }
            out
        }
        #[target_feature(enable = "avx2,fma")]
        fn avx2() -> Vec<Real> {
            run::<Avx2>()
        }
        #[target_feature(enable = "avx512f,avx512dq")]
        fn avx512() -> Vec<Real> {
            run::<Avx512>()
        }
        let want = run::<Portable>();
        assert_eq!(want.len(), LANES << (LANES - 1));
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: detected above.
            assert_eq!(unsafe { avx2() }, want, "AVX2");
        }
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512dq") {
            // SAFETY: detected above.
            assert_eq!(unsafe { avx512() }, want, "AVX-512");
        }
    }
}
