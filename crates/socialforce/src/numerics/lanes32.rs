//! `f32` lanes on three instruction sets (a plain array of eight, AVX2's eight, AVX-512's
//! sixteen), with the arithmetic, `exp` and `atan2` of the corrected social force's
//! single-precision pair loop ([`crate::numerics::social_lanes32`]).
//!
//! As in [`crate::numerics::lanes`]: the math is written once over [`F`], generic in the
//! instruction set [`Simd32`]; only correctly rounded `+ − × ÷`, fused multiply-adds,
//! comparisons and bit operations are used, and lanes never mix, so every instruction set
//! gives the same bits (tested) whatever its width. Values come in as `f64` and are rounded
//! to nearest once ([`Simd32::pair_diffs`]).
//!
//! `exp` is Cody–Waite reduction and a degree-7 Taylor polynomial (truncation below 6e-9);
//! `atan2` octant reduction and the Taylor series of atan(z)/z to z¹⁶ on |z| ≤ tan(π/8)
//! (truncation below 6e-9): within a few ulp of `f64`'s results rounded to `f32` (tested).

#![allow(unsafe_code)]

use std::marker::PhantomData;
use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::Real;

/// The most lanes of any instruction set here (AVX-512's sixteen).
pub(crate) const MAX_LANES32: usize = 16;

/// Lomont's constant for `f32`: the guess `MAGIC − (bits(a) >> 1)` of `1/√a` is within
/// 3.5 % for every positive normal `a`.
const RSQRT_MAGIC32: u32 = 0x5f37_5a86;

/// One instruction set: a register of `N` `f32` lanes (`R`) and a mask of them (`K`).
///
/// Every function is `#[inline(always)]` and meant to run inside a function compiled for
/// the instruction set (the caller's obligation, as for [`crate::numerics::lanes::Simd`]).
pub(crate) trait Simd32: Copy {
    /// Lanes per register.
    const N: usize;
    type R: Copy;
    type K: Copy;
    fn splat(x: f32) -> Self::R;
    /// `xs[at..at + N]`.
    fn load(xs: &[f32], at: usize) -> Self::R;
    /// For partners j at `at..at + N` of the `f64` columns `[px, py, vx, vy]` and agent i
    /// at `own`: `p_i − p_j` (x, y), `v_j − v_i` (x, y) and their cross product, each taken
    /// in `f64` (the cross product fused: `dx·uy − fl(dy·ux)` rounded once) and rounded to
    /// `f32` once. By default lane by lane.
    #[inline(always)]
    fn pair_diffs(columns: [&[Real]; 4], at: usize, own: [Real; 4]) -> [Self::R; 5] {
        let mut out = [[0.0f32; MAX_LANES32]; 5];
        for l in 0..Self::N {
            let dx = own[0] - columns[0][at + l];
            let dy = own[1] - columns[1][at + l];
            let ux = columns[2][at + l] - own[2];
            let uy = columns[3][at + l] - own[3];
            let cross = dx.mul_add(uy, -(dy * ux));
            for (o, x) in out.iter_mut().zip([dx, dy, ux, uy, cross]) {
                o[l] = x as f32;
            }
        }
        out.map(|o| Self::load(&o, 0))
    }
    /// Lanes holding the bit patterns of `first, first + 1, …` (whole numbers carried
    /// through loads, stores and compresses, never through arithmetic). By default lane by
    /// lane.
    #[inline(always)]
    fn iota_bits(first: u32) -> Self::R {
        let mut out = [0.0f32; MAX_LANES32];
        for (l, o) in out.iter_mut().enumerate().take(Self::N) {
            *o = f32::from_bits(first + l as u32);
        }
        Self::load(&out, 0)
    }
    /// Writes the lanes to `xs[at..at + N]`.
    fn store(r: Self::R, xs: &mut [f32], at: usize);
    /// Writes the lanes whose bit is set in `keep`, in lane order, to `xs[at..]`, one
    /// after another; may write up to `N` entries from `at` (those past the kept lanes
    /// arbitrary). By default lane by lane through memory; AVX-512 has one instruction
    /// for it (`vcompressps`), with the same result.
    #[inline(always)]
    fn compress_store(r: Self::R, keep: u32, xs: &mut [f32], at: usize) {
        let mut buf = [0.0; MAX_LANES32];
        Self::store(r, &mut buf, 0);
        crate::numerics::lanes::compress_lanes(&buf, keep, xs, at);
    }
    /// [`Simd32::compress_store`] of each of `rs` (into the matching `xs`) with one mask,
    /// and of the lanes' places `first + k` as integer bits ([`Simd32::iota_bits`]) into
    /// `places`. By default one after another; AVX-512 compresses the places once and moves
    /// every register's lanes by them (one `vpcompressd` and a `vpermps` each, where six
    /// `vcompressps` took 1–2 % longer a step at 10,000 agents), with the same result.
    #[inline(always)]
    fn compress_with_places<const M: usize>(
        rs: [Self::R; M],
        keep: u32,
        xs: [&mut [f32]; M],
        first: u32,
        places: &mut [f32],
        at: usize,
    ) {
        for (r, x) in rs.into_iter().zip(xs) {
            Self::compress_store(r, keep, x, at);
        }
        Self::compress_store(Self::iota_bits(first), keep, places, at);
    }
    fn sqrt(a: Self::R) -> Self::R;
    fn add(a: Self::R, b: Self::R) -> Self::R;
    fn sub(a: Self::R, b: Self::R) -> Self::R;
    fn mul(a: Self::R, b: Self::R) -> Self::R;
    fn div(a: Self::R, b: Self::R) -> Self::R;
    /// `a·b + c`, rounded once.
    fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R;
    /// `a < b ? a : b` (x86's `minps`: `b` when either is NaN).
    fn min(a: Self::R, b: Self::R) -> Self::R;
    /// `a > b ? a : b` (x86's `maxps`).
    fn max(a: Self::R, b: Self::R) -> Self::R;
    fn lt(a: Self::R, b: Self::R) -> Self::K;
    fn le(a: Self::R, b: Self::R) -> Self::K;
    fn gt(a: Self::R, b: Self::R) -> Self::K;
    /// Not equal, or unordered.
    fn ne(a: Self::R, b: Self::R) -> Self::K;
    fn and(a: Self::K, b: Self::K) -> Self::K;
    /// Lane k's bit at position k.
    fn bits(k: Self::K) -> u32;
    /// `a` where `k`, else `b`.
    fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R;
    /// Lanes whose sign bit is set (−0 included).
    fn sign_negative(a: Self::R) -> Self::K;
    fn abs(a: Self::R) -> Self::R;
    /// `a` with its sign bit flipped (as `0 − a` would not for +0).
    fn neg(a: Self::R) -> Self::R;
    /// `a` with the sign bit of `b`.
    fn copysign(a: Self::R, b: Self::R) -> Self::R;
    /// The bits of `a` shifted left by 23, as `f32`: `2^(m − 127)` for `a = 1.5·2²³ + m`.
    fn shl23(a: Self::R) -> Self::R;
    /// The bits `RSQRT_MAGIC32 − (bits(a) >> 1)`: integer arithmetic, the same everywhere.
    fn rsqrt_seed(a: Self::R) -> Self::R;
}

/// `N` lanes of instruction set `S`, with operators.
#[derive(Clone, Copy)]
pub(crate) struct F<S: Simd32>(pub(crate) S::R, PhantomData<S>);

/// A mask of `N` lanes.
#[derive(Clone, Copy)]
pub(crate) struct K32<S: Simd32>(pub(crate) S::K, PhantomData<S>);

macro_rules! op {
    ($trait:ident, $fn:ident) => {
        impl<S: Simd32> $trait for F<S> {
            type Output = F<S>;
            #[inline(always)]
            fn $fn(self, rhs: F<S>) -> F<S> {
                F::new(S::$fn(self.0, rhs.0))
            }
        }
    };
}
op!(Add, add);
op!(Sub, sub);
op!(Mul, mul);
op!(Div, div);

impl<S: Simd32> Neg for F<S> {
    type Output = F<S>;
    #[inline(always)]
    fn neg(self) -> F<S> {
        F::new(S::neg(self.0))
    }
}

/// 1/k! for k = 0..8: Taylor coefficients of eˣ.
const INV_FACTORIALS32: [f32; 8] = [
    1.0,
    1.0,
    0.5,
    1.0 / 6.0,
    1.0 / 24.0,
    1.0 / 120.0,
    1.0 / 720.0,
    1.0 / 5_040.0,
];

impl<S: Simd32> F<S> {
    #[inline(always)]
    pub(crate) fn new(r: S::R) -> Self {
        Self(r, PhantomData)
    }
    #[inline(always)]
    pub(crate) fn splat(x: f32) -> Self {
        Self::new(S::splat(x))
    }
    #[inline(always)]
    pub(crate) fn load(xs: &[f32], at: usize) -> Self {
        Self::new(S::load(xs, at))
    }
    /// [`Simd32::pair_diffs`].
    #[inline(always)]
    pub(crate) fn pair_diffs(columns: [&[Real]; 4], at: usize, own: [Real; 4]) -> [Self; 5] {
        S::pair_diffs(columns, at, own).map(Self::new)
    }
    #[inline(always)]
    pub(crate) fn store(self, xs: &mut [f32], at: usize) {
        S::store(self.0, xs, at)
    }
    /// [`Simd32::compress_with_places`].
    #[inline(always)]
    pub(crate) fn compress_with_places<const M: usize>(
        rs: [Self; M],
        keep: u32,
        xs: [&mut [f32]; M],
        first: u32,
        places: &mut [f32],
        at: usize,
    ) {
        S::compress_with_places(rs.map(|r| r.0), keep, xs, first, places, at)
    }
    #[inline(always)]
    pub(crate) fn sqrt(self) -> Self {
        Self::new(S::sqrt(self.0))
    }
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
    pub(crate) fn lt(self, o: Self) -> K32<S> {
        K32(S::lt(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn le(self, o: Self) -> K32<S> {
        K32(S::le(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn gt(self, o: Self) -> K32<S> {
        K32(S::gt(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn ne(self, o: Self) -> K32<S> {
        K32(S::ne(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn sign_negative(self) -> K32<S> {
        K32(S::sign_negative(self.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn copysign(self, sign: Self) -> Self {
        Self::new(S::copysign(self.0, sign.0))
    }

    /// `1/√self` for a positive normal `self`, within a few ulp: [`Simd32::rsqrt_seed`]'s
    /// guess and three Newton steps (relative error 3.5 % → 1.8·10⁻³ → 4.9·10⁻⁶ →
    /// rounding).
    #[inline(always)]
    pub(crate) fn rsqrt(self) -> Self {
        let s = Self::splat;
        let half = self * s(0.5);
        let mut y = Self::new(S::rsqrt_seed(self.0));
        for _ in 0..3 {
            y = y * (-(half * y)).mul_add(y, s(1.5));
        }
        y
    }

    /// `Σ c[k]·selfᵏ` (lowest power first, at most 16 terms) by Estrin's scheme, as
    /// [`crate::numerics::lanes::V::poly`].
    #[inline(always)]
    pub(crate) fn poly(self, c: &[f32]) -> Self {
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

    /// −1, 0 or 1 (0 for ±0), as `numpy.sign`.
    #[inline(always)]
    pub(crate) fn signum0(self) -> Self {
        let zero = Self::splat(0.0);
        let one = Self::splat(1.0);
        self.gt(zero)
            .select(one, self.lt(zero).select(Self::splat(-1.0), zero))
    }

    /// `eˣ` for `x ≤ 0`; lanes below −87 (results under 2⁻¹²⁵, near the subnormals) give 0.
    ///
    /// `x = k·ln 2 + r` with `k` rounded to nearest and |r| ≤ ln 2 / 2 (ln 2 split in two
    /// so that `k·ln2_hi` is exact), `eʳ` by its Taylor polynomial to degree 7, then
    /// scaled by `2ᵏ` put into the exponent bits.
    #[inline(always)]
    pub(crate) fn exp_nonpositive(self) -> Self {
        const LOG2_E: f32 = std::f32::consts::LOG2_E;
        // ln 2 to 12 bits (so that k·LN2_HI is exact for |k| < 2¹²) and the rest.
        const LN2_HI: f32 = f32::from_bits(0x3f31_7000); // 2839/4096
        const LN2_LO: f32 = 3.194_618_2e-5;
        // Adding 1.5·2²³ rounds to an integer held in the low mantissa bits.
        const ROUND: f32 = 12_582_912.0;
        let s = Self::splat;
        let tiny = self.lt(s(-87.0));
        let x = self.max(s(-87.0)).min(s(0.0));
        let k = x.mul_add(s(LOG2_E), s(ROUND)) - s(ROUND);
        let r = k.mul_add(s(-LN2_LO), k.mul_add(s(-LN2_HI), x));
        let p = r.poly(&INV_FACTORIALS32);
        let scale = Self::new(S::shl23((k + s(ROUND + 127.0)).0));
        tiny.select(s(0.0), p * scale)
    }

    /// `atan2(self, x)`: the angle of `(x, self)` in [−π, π], with `atan2(±0, +0) = ±0` and
    /// `atan2(±0, −0) = ±π`.
    ///
    /// With `a = min(|x|, |y|)` and `b = max(|x|, |y|)`, atan(a/b) comes from one division:
    /// `z = a/b` when `a ≤ tan(π/8)·b`, else `z = (a − b)/(a + b)` and π/4 is added; then
    /// `atan z = z·P(z²)` with P the Taylor series of atan(z)/z; the octant is restored by
    /// `π/2 −`, `π −` and the sign of y.
    #[inline(always)]
    pub(crate) fn atan2(self, x: Self) -> Self {
        const TAN_PI_8: f32 = 0.414_213_57;
        const P: [f32; 9] = [
            1.0,
            -1.0 / 3.0,
            1.0 / 5.0,
            -1.0 / 7.0,
            1.0 / 9.0,
            -1.0 / 11.0,
            1.0 / 13.0,
            -1.0 / 15.0,
            1.0 / 17.0,
        ];
        use std::f32::consts::{FRAC_PI_2, FRAC_PI_4, PI};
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
        let p = (z * z).poly(&P);
        let mut angle = far.select(s(FRAC_PI_4), s(0.0)) + z * p;
        angle = swap.select(s(FRAC_PI_2) - angle, angle);
        angle = x.sign_negative().select(s(PI) - angle, angle);
        angle.copysign(y)
    }
}

impl<S: Simd32> K32<S> {
    /// `a` where the condition holds, else `b`.
    #[inline(always)]
    pub(crate) fn select(self, a: F<S>, b: F<S>) -> F<S> {
        F::new(S::select(self.0, a.0, b.0))
    }
    #[inline(always)]
    pub(crate) fn and(self, o: K32<S>) -> K32<S> {
        K32(S::and(self.0, o.0), PhantomData)
    }
    #[inline(always)]
    pub(crate) fn bits(self) -> u32 {
        S::bits(self.0)
    }
}

/// Eight lanes, a plain array: each lane by the scalar operation (LLVM vectorises what it
/// can); `mul_add` is the C library's `fmaf` where the processor has no FMA unit (the same
/// result, slowly).
#[derive(Debug, Clone, Copy)]
pub(crate) struct Portable32;

const P32: usize = 8;

/// Two registers of `S` side by side, as one of `2·S::N` lanes: each operation is issued
/// on both halves in turn, so that two vectors' long dependency chains (the pair force's
/// square roots, `atan2` and `exp`) are in flight together. Lane by lane the same
/// arithmetic, hence the same bits, as `S` on each half.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Two32<S>(PhantomData<S>);

impl<S: Simd32> Simd32 for Two32<S> {
    const N: usize = 2 * S::N;
    type R = (S::R, S::R);
    type K = (S::K, S::K);
    #[inline(always)]
    fn splat(x: f32) -> Self::R {
        (S::splat(x), S::splat(x))
    }
    #[inline(always)]
    fn load(xs: &[f32], at: usize) -> Self::R {
        (S::load(xs, at), S::load(xs, at + S::N))
    }
    #[inline(always)]
    fn pair_diffs(columns: [&[Real]; 4], at: usize, own: [Real; 4]) -> [Self::R; 5] {
        let (a, b) = (
            S::pair_diffs(columns, at, own),
            S::pair_diffs(columns, at + S::N, own),
        );
        std::array::from_fn(|k| (a[k], b[k]))
    }
    #[inline(always)]
    fn iota_bits(first: u32) -> Self::R {
        (S::iota_bits(first), S::iota_bits(first + S::N as u32))
    }
    #[inline(always)]
    fn store(r: Self::R, xs: &mut [f32], at: usize) {
        S::store(r.0, xs, at);
        S::store(r.1, xs, at + S::N);
    }
    #[inline(always)]
    fn compress_store(r: Self::R, keep: u32, xs: &mut [f32], at: usize) {
        let low = keep & ((1u32 << S::N) - 1);
        S::compress_store(r.0, low, xs, at);
        S::compress_store(r.1, keep >> S::N, xs, at + low.count_ones() as usize);
    }
    #[inline(always)]
    fn sqrt(a: Self::R) -> Self::R {
        (S::sqrt(a.0), S::sqrt(a.1))
    }
    #[inline(always)]
    fn add(a: Self::R, b: Self::R) -> Self::R {
        (S::add(a.0, b.0), S::add(a.1, b.1))
    }
    #[inline(always)]
    fn sub(a: Self::R, b: Self::R) -> Self::R {
        (S::sub(a.0, b.0), S::sub(a.1, b.1))
    }
    #[inline(always)]
    fn mul(a: Self::R, b: Self::R) -> Self::R {
        (S::mul(a.0, b.0), S::mul(a.1, b.1))
    }
    #[inline(always)]
    fn div(a: Self::R, b: Self::R) -> Self::R {
        (S::div(a.0, b.0), S::div(a.1, b.1))
    }
    #[inline(always)]
    fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
        (S::mul_add(a.0, b.0, c.0), S::mul_add(a.1, b.1, c.1))
    }
    #[inline(always)]
    fn min(a: Self::R, b: Self::R) -> Self::R {
        (S::min(a.0, b.0), S::min(a.1, b.1))
    }
    #[inline(always)]
    fn max(a: Self::R, b: Self::R) -> Self::R {
        (S::max(a.0, b.0), S::max(a.1, b.1))
    }
    #[inline(always)]
    fn lt(a: Self::R, b: Self::R) -> Self::K {
        (S::lt(a.0, b.0), S::lt(a.1, b.1))
    }
    #[inline(always)]
    fn le(a: Self::R, b: Self::R) -> Self::K {
        (S::le(a.0, b.0), S::le(a.1, b.1))
    }
    #[inline(always)]
    fn gt(a: Self::R, b: Self::R) -> Self::K {
        (S::gt(a.0, b.0), S::gt(a.1, b.1))
    }
    #[inline(always)]
    fn ne(a: Self::R, b: Self::R) -> Self::K {
        (S::ne(a.0, b.0), S::ne(a.1, b.1))
    }
    #[inline(always)]
    fn and(a: Self::K, b: Self::K) -> Self::K {
        (S::and(a.0, b.0), S::and(a.1, b.1))
    }
    #[inline(always)]
    fn bits(k: Self::K) -> u32 {
        S::bits(k.0) | (S::bits(k.1) << S::N)
    }
    #[inline(always)]
    fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R {
        (S::select(k.0, a.0, b.0), S::select(k.1, a.1, b.1))
    }
    #[inline(always)]
    fn sign_negative(a: Self::R) -> Self::K {
        (S::sign_negative(a.0), S::sign_negative(a.1))
    }
    #[inline(always)]
    fn abs(a: Self::R) -> Self::R {
        (S::abs(a.0), S::abs(a.1))
    }
    #[inline(always)]
    fn neg(a: Self::R) -> Self::R {
        (S::neg(a.0), S::neg(a.1))
    }
    #[inline(always)]
    fn copysign(a: Self::R, b: Self::R) -> Self::R {
        (S::copysign(a.0, b.0), S::copysign(a.1, b.1))
    }
    #[inline(always)]
    fn shl23(a: Self::R) -> Self::R {
        (S::shl23(a.0), S::shl23(a.1))
    }
    #[inline(always)]
    fn rsqrt_seed(a: Self::R) -> Self::R {
        (S::rsqrt_seed(a.0), S::rsqrt_seed(a.1))
    }
}

#[inline(always)]
fn each2(a: [f32; P32], b: [f32; P32], f: impl Fn(f32, f32) -> f32) -> [f32; P32] {
    std::array::from_fn(|l| f(a[l], b[l]))
}

#[inline(always)]
fn test2(a: [f32; P32], b: [f32; P32], f: impl Fn(f32, f32) -> bool) -> u32 {
    let mut out = 0;
    for l in 0..P32 {
        out |= (f(a[l], b[l]) as u32) << l;
    }
    out
}

impl Simd32 for Portable32 {
    const N: usize = P32;
    type R = [f32; P32];
    type K = u32;
    #[inline(always)]
    fn splat(x: f32) -> Self::R {
        [x; P32]
    }
    #[inline(always)]
    fn load(xs: &[f32], at: usize) -> Self::R {
        xs[at..at + P32].try_into().expect("eight lanes")
    }
    #[inline(always)]
    fn store(r: Self::R, xs: &mut [f32], at: usize) {
        xs[at..at + P32].copy_from_slice(&r);
    }
    #[inline(always)]
    fn sqrt(a: Self::R) -> Self::R {
        a.map(f32::sqrt)
    }
    #[inline(always)]
    fn add(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, |a, b| a + b)
    }
    #[inline(always)]
    fn sub(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, |a, b| a - b)
    }
    #[inline(always)]
    fn mul(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, |a, b| a * b)
    }
    #[inline(always)]
    fn div(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, |a, b| a / b)
    }
    #[inline(always)]
    fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
        std::array::from_fn(|l| a[l].mul_add(b[l], c[l]))
    }
    #[inline(always)]
    fn min(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, |a, b| if a < b { a } else { b })
    }
    #[inline(always)]
    fn max(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, |a, b| if a > b { a } else { b })
    }
    #[inline(always)]
    fn lt(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, |a, b| a < b)
    }
    #[inline(always)]
    fn le(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, |a, b| a <= b)
    }
    #[inline(always)]
    fn gt(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, |a, b| a > b)
    }
    #[inline(always)]
    fn ne(a: Self::R, b: Self::R) -> Self::K {
        test2(a, b, |a, b| a != b)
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
        std::array::from_fn(|l| if k >> l & 1 == 1 { a[l] } else { b[l] })
    }
    #[inline(always)]
    fn sign_negative(a: Self::R) -> Self::K {
        let mut out = 0;
        for (l, x) in a.iter().enumerate() {
            out |= (x.is_sign_negative() as u32) << l;
        }
        out
    }
    #[inline(always)]
    fn abs(a: Self::R) -> Self::R {
        a.map(f32::abs)
    }
    #[inline(always)]
    fn neg(a: Self::R) -> Self::R {
        a.map(|x| -x)
    }
    #[inline(always)]
    fn copysign(a: Self::R, b: Self::R) -> Self::R {
        each2(a, b, f32::copysign)
    }
    #[inline(always)]
    fn shl23(a: Self::R) -> Self::R {
        a.map(|x| f32::from_bits(x.to_bits() << 23))
    }
    #[inline(always)]
    fn rsqrt_seed(a: Self::R) -> Self::R {
        a.map(|x| f32::from_bits(RSQRT_MAGIC32.wrapping_sub(x.to_bits() >> 1)))
    }
}

#[cfg(target_arch = "x86_64")]
pub(crate) use x86::{Avx2x8, Avx512x16};

#[cfg(target_arch = "x86_64")]
mod x86 {
    //! The intrinsics behind [`Avx2x8`] and [`Avx512x16`]. SAFETY (every `unsafe` block):
    //! the functions run inside `#[target_feature]` functions of the instruction set
    //! (see [`super::Simd32`]), and every load and store goes through a bounds-checked
    //! slice of exactly the register's lanes.

    use super::{RSQRT_MAGIC32, Simd32};
    use crate::Real;
    use std::arch::x86_64::*;

    /// AVX2 with FMA: eight lanes in one register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Avx2x8;

    /// For each 8-bit mask, the indices of its set bits in order, a byte each (lane k of
    /// the compressed vector takes the k-th set bit; lanes past them take lane 0).
    static COMPRESS8: [[u8; 8]; 256] = {
        let mut out = [[0u8; 8]; 256];
        let mut mask = 0;
        while mask < 256 {
            let (mut bit, mut k) = (0, 0);
            while bit < 8 {
                if mask & (1 << bit) != 0 {
                    out[mask][k] = bit as u8;
                    k += 1;
                }
                bit += 1;
            }
            mask += 1;
        }
        out
    };

    /// AVX-512 (F and DQ): sixteen lanes in one register.
    #[derive(Debug, Clone, Copy)]
    pub(crate) struct Avx512x16;

    impl Simd32 for Avx2x8 {
        const N: usize = 8;
        type R = __m256;
        type K = __m256;
        #[inline(always)]
        fn splat(x: f32) -> Self::R {
            unsafe { _mm256_set1_ps(x) }
        }
        #[inline(always)]
        fn load(xs: &[f32], at: usize) -> Self::R {
            let xs = &xs[at..at + 8];
            unsafe { _mm256_loadu_ps(xs.as_ptr()) }
        }
        #[inline(always)]
        fn store(r: Self::R, xs: &mut [f32], at: usize) {
            let xs = &mut xs[at..at + 8];
            unsafe { _mm256_storeu_ps(xs.as_mut_ptr(), r) }
        }
        #[inline(always)]
        fn pair_diffs(columns: [&[Real]; 4], at: usize, own: [Real; 4]) -> [Self::R; 5] {
            // Two halves of four f64 lanes, each rounded to four f32 (`vcvtpd2ps` rounds to
            // nearest, as `as f32` does). Written out without closures (see AVX-512's).
            let [px, py, vx, vy] = columns;
            let (px, py) = (&px[at..at + 8], &py[at..at + 8]);
            let (vx, vy) = (&vx[at..at + 8], &vy[at..at + 8]);
            unsafe {
                let (ox, oy) = (_mm256_set1_pd(own[0]), _mm256_set1_pd(own[1]));
                let (wx, wy) = (_mm256_set1_pd(own[2]), _mm256_set1_pd(own[3]));
                let mut halves = [[_mm_setzero_ps(); 5]; 2];
                for (h, half) in halves.iter_mut().enumerate() {
                    let k = 4 * h;
                    let dx = _mm256_sub_pd(ox, _mm256_loadu_pd(px[k..k + 4].as_ptr()));
                    let dy = _mm256_sub_pd(oy, _mm256_loadu_pd(py[k..k + 4].as_ptr()));
                    let ux = _mm256_sub_pd(_mm256_loadu_pd(vx[k..k + 4].as_ptr()), wx);
                    let uy = _mm256_sub_pd(_mm256_loadu_pd(vy[k..k + 4].as_ptr()), wy);
                    let cross = _mm256_fmsub_pd(dx, uy, _mm256_mul_pd(dy, ux));
                    half[0] = _mm256_cvtpd_ps(dx);
                    half[1] = _mm256_cvtpd_ps(dy);
                    half[2] = _mm256_cvtpd_ps(ux);
                    half[3] = _mm256_cvtpd_ps(uy);
                    half[4] = _mm256_cvtpd_ps(cross);
                }
                let mut out = [_mm256_setzero_ps(); 5];
                for (k, o) in out.iter_mut().enumerate() {
                    *o = _mm256_set_m128(halves[1][k], halves[0][k]);
                }
                out
            }
        }
        #[inline(always)]
        fn iota_bits(first: u32) -> Self::R {
            unsafe {
                let iota = _mm256_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7);
                _mm256_castsi256_ps(_mm256_add_epi32(_mm256_set1_epi32(first as i32), iota))
            }
        }
        #[inline(always)]
        fn compress_store(r: Self::R, keep: u32, xs: &mut [f32], at: usize) {
            // AVX2 has no compress: the kept lanes' indices come from a table indexed by
            // the mask, and one permutation moves them to the front.
            let xs = &mut xs[at..at + 8];
            unsafe {
                let bytes = &COMPRESS8[(keep & 0xff) as usize];
                let idx = _mm256_cvtepu8_epi32(_mm_loadl_epi64(bytes.as_ptr().cast()));
                _mm256_storeu_ps(xs.as_mut_ptr(), _mm256_permutevar8x32_ps(r, idx));
            }
        }
        #[inline(always)]
        fn sqrt(a: Self::R) -> Self::R {
            unsafe { _mm256_sqrt_ps(a) }
        }
        #[inline(always)]
        fn add(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_add_ps(a, b) }
        }
        #[inline(always)]
        fn sub(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_sub_ps(a, b) }
        }
        #[inline(always)]
        fn mul(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_mul_ps(a, b) }
        }
        #[inline(always)]
        fn div(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_div_ps(a, b) }
        }
        #[inline(always)]
        fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
            unsafe { _mm256_fmadd_ps(a, b, c) }
        }
        #[inline(always)]
        fn min(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_min_ps(a, b) }
        }
        #[inline(always)]
        fn max(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_max_ps(a, b) }
        }
        #[inline(always)]
        fn lt(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm256_cmp_ps::<_CMP_LT_OQ>(a, b) }
        }
        #[inline(always)]
        fn le(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm256_cmp_ps::<_CMP_LE_OQ>(a, b) }
        }
        #[inline(always)]
        fn gt(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm256_cmp_ps::<_CMP_GT_OQ>(a, b) }
        }
        #[inline(always)]
        fn ne(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm256_cmp_ps::<_CMP_NEQ_UQ>(a, b) }
        }
        #[inline(always)]
        fn and(a: Self::K, b: Self::K) -> Self::K {
            unsafe { _mm256_and_ps(a, b) }
        }
        #[inline(always)]
        fn bits(k: Self::K) -> u32 {
            unsafe { _mm256_movemask_ps(k) as u32 }
        }
        #[inline(always)]
        fn select(k: Self::K, a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm256_blendv_ps(b, a, k) }
        }
        #[inline(always)]
        fn sign_negative(a: Self::R) -> Self::K {
            unsafe {
                _mm256_castsi256_ps(_mm256_cmpgt_epi32(
                    _mm256_setzero_si256(),
                    _mm256_castps_si256(a),
                ))
            }
        }
        #[inline(always)]
        fn abs(a: Self::R) -> Self::R {
            unsafe { _mm256_andnot_ps(_mm256_set1_ps(-0.0), a) }
        }
        #[inline(always)]
        fn neg(a: Self::R) -> Self::R {
            unsafe { _mm256_xor_ps(_mm256_set1_ps(-0.0), a) }
        }
        #[inline(always)]
        fn copysign(a: Self::R, b: Self::R) -> Self::R {
            unsafe {
                let sign = _mm256_set1_ps(-0.0);
                _mm256_or_ps(_mm256_andnot_ps(sign, a), _mm256_and_ps(sign, b))
            }
        }
        #[inline(always)]
        fn shl23(a: Self::R) -> Self::R {
            unsafe { _mm256_castsi256_ps(_mm256_slli_epi32::<23>(_mm256_castps_si256(a))) }
        }
        #[inline(always)]
        fn rsqrt_seed(a: Self::R) -> Self::R {
            unsafe {
                let half = _mm256_srli_epi32::<1>(_mm256_castps_si256(a));
                _mm256_castsi256_ps(_mm256_sub_epi32(
                    _mm256_set1_epi32(RSQRT_MAGIC32 as i32),
                    half,
                ))
            }
        }
    }

    impl Simd32 for Avx512x16 {
        const N: usize = 16;
        type R = __m512;
        type K = __mmask16;
        #[inline(always)]
        fn splat(x: f32) -> Self::R {
            unsafe { _mm512_set1_ps(x) }
        }
        #[inline(always)]
        fn load(xs: &[f32], at: usize) -> Self::R {
            let xs = &xs[at..at + 16];
            unsafe { _mm512_loadu_ps(xs.as_ptr()) }
        }
        #[inline(always)]
        fn store(r: Self::R, xs: &mut [f32], at: usize) {
            let xs = &mut xs[at..at + 16];
            unsafe { _mm512_storeu_ps(xs.as_mut_ptr(), r) }
        }
        #[inline(always)]
        fn pair_diffs(columns: [&[Real]; 4], at: usize, own: [Real; 4]) -> [Self::R; 5] {
            // Written out without closures: a closure's body would not be compiled for
            // AVX-512 and would call each intrinsic out of line.
            let [px, py, vx, vy] = columns;
            let (px, py) = (&px[at..at + 16], &py[at..at + 16]);
            let (vx, vy) = (&vx[at..at + 16], &vy[at..at + 16]);
            unsafe {
                let (ox, oy) = (_mm512_set1_pd(own[0]), _mm512_set1_pd(own[1]));
                let (wx, wy) = (_mm512_set1_pd(own[2]), _mm512_set1_pd(own[3]));
                let mut out = [_mm512_setzero_ps(); 5];
                let mut halves = [[_mm256_setzero_ps(); 5]; 2];
                for (h, half) in halves.iter_mut().enumerate() {
                    let k = 8 * h;
                    let dx = _mm512_sub_pd(ox, _mm512_loadu_pd(px[k..k + 8].as_ptr()));
                    let dy = _mm512_sub_pd(oy, _mm512_loadu_pd(py[k..k + 8].as_ptr()));
                    let ux = _mm512_sub_pd(_mm512_loadu_pd(vx[k..k + 8].as_ptr()), wx);
                    let uy = _mm512_sub_pd(_mm512_loadu_pd(vy[k..k + 8].as_ptr()), wy);
                    let cross = _mm512_fmsub_pd(dx, uy, _mm512_mul_pd(dy, ux));
                    half[0] = _mm512_cvtpd_ps(dx);
                    half[1] = _mm512_cvtpd_ps(dy);
                    half[2] = _mm512_cvtpd_ps(ux);
                    half[3] = _mm512_cvtpd_ps(uy);
                    half[4] = _mm512_cvtpd_ps(cross);
                }
                for (k, o) in out.iter_mut().enumerate() {
                    *o =
                        _mm512_insertf32x8::<1>(_mm512_castps256_ps512(halves[0][k]), halves[1][k]);
                }
                out
            }
        }
        #[inline(always)]
        fn compress_store(r: Self::R, keep: u32, xs: &mut [f32], at: usize) {
            // The register form: the one storing to memory is microcoded on AMD's Zen 4.
            let xs = &mut xs[at..at + 16];
            unsafe { _mm512_storeu_ps(xs.as_mut_ptr(), _mm512_maskz_compress_ps(keep as u16, r)) }
        }
        #[inline(always)]
        fn compress_with_places<const M: usize>(
            rs: [Self::R; M],
            keep: u32,
            xs: [&mut [f32]; M],
            first: u32,
            places: &mut [f32],
            at: usize,
        ) {
            // Lane k of each result takes the lane of the k-th set bit (lanes past them take
            // lane 0, as "arbitrary" allows); the places are those lanes plus `first`.
            let from = unsafe {
                let iota = _mm512_setr_epi32(0, 1, 2, 3, 4, 5, 6, 7, 8, 9, 10, 11, 12, 13, 14, 15);
                _mm512_maskz_compress_epi32(keep as u16, iota)
            };
            for (r, x) in rs.into_iter().zip(xs) {
                let x = &mut x[at..at + 16];
                unsafe { _mm512_storeu_ps(x.as_mut_ptr(), _mm512_permutexvar_ps(from, r)) }
            }
            let places = &mut places[at..at + 16];
            unsafe {
                let shifted = _mm512_add_epi32(from, _mm512_set1_epi32(first as i32));
                _mm512_storeu_ps(places.as_mut_ptr(), _mm512_castsi512_ps(shifted));
            }
        }
        #[inline(always)]
        fn sqrt(a: Self::R) -> Self::R {
            unsafe { _mm512_sqrt_ps(a) }
        }
        #[inline(always)]
        fn add(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_add_ps(a, b) }
        }
        #[inline(always)]
        fn sub(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_sub_ps(a, b) }
        }
        #[inline(always)]
        fn mul(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_mul_ps(a, b) }
        }
        #[inline(always)]
        fn div(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_div_ps(a, b) }
        }
        #[inline(always)]
        fn mul_add(a: Self::R, b: Self::R, c: Self::R) -> Self::R {
            unsafe { _mm512_fmadd_ps(a, b, c) }
        }
        #[inline(always)]
        fn min(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_min_ps(a, b) }
        }
        #[inline(always)]
        fn max(a: Self::R, b: Self::R) -> Self::R {
            unsafe { _mm512_max_ps(a, b) }
        }
        #[inline(always)]
        fn lt(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_ps_mask::<_CMP_LT_OQ>(a, b) }
        }
        #[inline(always)]
        fn le(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_ps_mask::<_CMP_LE_OQ>(a, b) }
        }
        #[inline(always)]
        fn gt(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_ps_mask::<_CMP_GT_OQ>(a, b) }
        }
        #[inline(always)]
        fn ne(a: Self::R, b: Self::R) -> Self::K {
            unsafe { _mm512_cmp_ps_mask::<_CMP_NEQ_UQ>(a, b) }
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
            unsafe { _mm512_mask_blend_ps(k, b, a) }
        }
        #[inline(always)]
        fn sign_negative(a: Self::R) -> Self::K {
            unsafe { _mm512_cmplt_epi32_mask(_mm512_castps_si512(a), _mm512_setzero_si512()) }
        }
        #[inline(always)]
        fn abs(a: Self::R) -> Self::R {
            unsafe {
                _mm512_castsi512_ps(_mm512_and_si512(
                    _mm512_castps_si512(a),
                    _mm512_set1_epi32(i32::MAX),
                ))
            }
        }
        #[inline(always)]
        fn neg(a: Self::R) -> Self::R {
            unsafe {
                _mm512_castsi512_ps(_mm512_xor_si512(
                    _mm512_castps_si512(a),
                    _mm512_set1_epi32(i32::MIN),
                ))
            }
        }
        #[inline(always)]
        fn copysign(a: Self::R, b: Self::R) -> Self::R {
            unsafe {
                let m = _mm512_set1_epi32(i32::MAX);
                _mm512_castsi512_ps(_mm512_or_si512(
                    _mm512_and_si512(_mm512_castps_si512(a), m),
                    _mm512_andnot_si512(m, _mm512_castps_si512(b)),
                ))
            }
        }
        #[inline(always)]
        fn shl23(a: Self::R) -> Self::R {
            unsafe { _mm512_castsi512_ps(_mm512_slli_epi32::<23>(_mm512_castps_si512(a))) }
        }
        #[inline(always)]
        fn rsqrt_seed(a: Self::R) -> Self::R {
            unsafe {
                let half = _mm512_srli_epi32::<1>(_mm512_castps_si512(a));
                _mm512_castsi512_ps(_mm512_sub_epi32(
                    _mm512_set1_epi32(RSQRT_MAGIC32 as i32),
                    half,
                ))
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    type P = F<Portable32>;

    /// Distance in units in the last place of `f32` between `a` and `b`.
    fn ulps32(a: f32, b: f32) -> u32 {
        if a == b {
            return 0;
        }
        let key = |x: f32| {
            let b = x.to_bits() as i64;
            if b < 0x8000_0000 { b } else { 0x8000_0000 - b }
        };
        (key(a) - key(b)).unsigned_abs() as u32
    }

    fn one(x: f32) -> P {
        P::splat(x)
    }

    fn first(v: P) -> f32 {
        let mut out = [0.0; P32];
        v.store(&mut out, 0);
        out[0]
    }

    #[test]
    fn exp_is_within_a_few_ulp_of_f64_rounded() {
        let mut worst = 0;
        for k in 0..=200_000 {
            let x = -(k as f32) * 86.9 / 200_000.0;
            let want = (x as Real).exp() as f32;
            worst = worst.max(ulps32(first(one(x).exp_nonpositive()), want));
        }
        assert!(worst <= 3, "{worst} ulp");
        assert_eq!(first(one(-90.0).exp_nonpositive()), 0.0);
        assert_eq!(first(one(0.0).exp_nonpositive()), 1.0);
    }

    #[test]
    fn atan2_is_within_a_few_ulp_of_f64_rounded() {
        let mut worst = 0;
        for k in 0..100_000 {
            let a = std::f64::consts::TAU * k as Real / 100_000.0 - std::f64::consts::PI;
            for r in [1e-3, 1.0, 7e4] {
                let (y, x) = ((r * a.sin()) as f32, (r * a.cos()) as f32);
                let want = (y as Real).atan2(x as Real) as f32;
                worst = worst.max(ulps32(first(one(y).atan2(one(x))), want));
            }
        }
        assert!(worst <= 4, "{worst} ulp");
        let at = |y: f32, x: f32| first(one(y).atan2(one(x)));
        assert_eq!(at(0.0, 0.0).to_bits(), 0.0f32.to_bits());
        assert_eq!(at(-0.0, 0.0).to_bits(), (-0.0f32).to_bits());
        assert_eq!(at(0.0, -0.0), std::f32::consts::PI);
        assert_eq!(at(-0.0, -1.0), -std::f32::consts::PI);
    }

    #[test]
    fn rsqrt_is_within_a_few_ulp() {
        let mut worst = 0;
        for k in 0..100_000 {
            let x = 1e-30f32 * 1.0007f32.powi(k);
            if !x.is_finite() || x > 1e30 {
                break;
            }
            let want = (1.0 / (x as Real).sqrt()) as f32;
            worst = worst.max(ulps32(first(one(x).rsqrt()), want));
        }
        assert!(worst <= 3, "{worst} ulp");
    }

    /// The same values through every instruction set this processor has, one vector at a
    /// time and two side by side ([`Two32`]): the same bits.
    #[cfg(target_arch = "x86_64")]
    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        let n = 4096;
        let mut state = 0x9e37_79b9_7f4a_7c15_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as Real / (1u64 << 53) as Real
        };
        let xs: Vec<Real> = (0..n).map(|_| (next() - 0.5) * 40.0).collect();
        let ys: Vec<Real> = (0..n).map(|_| (next() - 0.5) * 40.0).collect();
        fn run<S: Simd32>(xs: &[Real], ys: &[Real]) -> Vec<u32> {
            let n = xs.len();
            let mut out = vec![0.0f32; 6 * n];
            // Lanes kept by a mask of the values' signs, compressed one after another.
            let mut kept = vec![0.0f32; n + 2 * MAX_LANES32];
            // And the kept lanes' indices, as integer bits.
            let mut kept_at = vec![0.0f32; n + 2 * MAX_LANES32];
            let mut count = 0;
            let mut at = 0;
            while at < xs.len() {
                let own = [0.3, -1.7, 0.01, 2.5];
                let [x, y, ux, uy, cross] = F::<S>::pair_diffs([xs, ys, ys, xs], at, own);
                cross.store(&mut out, 3 * n + at);
                ux.store(&mut out, 4 * n + at);
                uy.store(&mut out, 5 * n + at);
                let keep = x.lt(y).bits();
                F::compress_with_places([cross], keep, [&mut kept], at as u32, &mut kept_at, count);
                count += keep.count_ones() as usize;
                y.atan2(x).store(&mut out, at);
                (-(x * x)).exp_nonpositive().store(&mut out, n + at);
                (x * x + y * y + F::splat(1e-3))
                    .rsqrt()
                    .store(&mut out, 2 * n + at);
                at += S::N;
            }
            out.extend_from_slice(&kept[..count]);
            let mut bits: Vec<u32> = out.iter().map(|v| v.to_bits()).collect();
            let at: Vec<u32> = kept_at[..count].iter().map(|v| v.to_bits()).collect();
            assert!(at.windows(2).all(|w| w[0] < w[1]) && at.iter().all(|&a| (a as usize) < n));
            bits.extend(at);
            bits
        }
        #[target_feature(enable = "avx2,fma")]
        fn avx2(xs: &[Real], ys: &[Real]) -> Vec<u32> {
            run::<Avx2x8>(xs, ys)
        }
        #[target_feature(enable = "avx512f,avx512dq")]
        fn avx512(xs: &[Real], ys: &[Real]) -> Vec<u32> {
            run::<Avx512x16>(xs, ys)
        }
        #[target_feature(enable = "avx512f,avx512dq")]
        fn avx512_two(xs: &[Real], ys: &[Real]) -> Vec<u32> {
            run::<Two32<Avx512x16>>(xs, ys)
        }
        let want = run::<Portable32>(&xs, &ys);
        assert!(
            run::<Two32<Portable32>>(&xs, &ys) == want,
            "two side by side"
        );
        if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
            // SAFETY: detected above.
            assert!(unsafe { avx2(&xs, &ys) } == want, "AVX2");
        }
        if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512dq") {
            // SAFETY: detected above.
            assert!(unsafe { avx512(&xs, &ys) } == want, "AVX-512");
            // SAFETY: as above.
            assert!(
                unsafe { avx512_two(&xs, &ys) } == want,
                "AVX-512, two side by side"
            );
        }
    }
}
