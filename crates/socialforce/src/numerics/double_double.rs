//! Scalar double-double arithmetic (a value as `hi + lo`, about 106 bits): what the tables
//! of [`crate::numerics::exact_lanes`] are computed with, once, at first use.
//!
//! Each operation's relative error is a few 2⁻¹⁰⁴; the products' errors come from fused
//! multiply-adds (the C library's `fma` where the processor has none: the same result).

use std::ops::{Add, Div, Mul, Neg, Sub};

use crate::Real;

/// `hi + lo` with `|lo| ≤ ½ ulp(hi)`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub(crate) struct Dd {
    pub(crate) hi: Real,
    pub(crate) lo: Real,
}

impl From<Real> for Dd {
    fn from(hi: Real) -> Dd {
        Dd { hi, lo: 0.0 }
    }
}

/// `a + b` as `(fl(a + b), rest)`, exactly.
fn two_sum(a: Real, b: Real) -> (Real, Real) {
    let s = a + b;
    let bb = s - a;
    (s, (a - (s - bb)) + (b - bb))
}

/// [`two_sum`] for `|a| ≥ |b|`: the normalised pair.
fn renormalise(a: Real, b: Real) -> Dd {
    let hi = a + b;
    Dd {
        hi,
        lo: b - (hi - a),
    }
}

impl Neg for Dd {
    type Output = Dd;
    fn neg(self) -> Dd {
        Dd {
            hi: -self.hi,
            lo: -self.lo,
        }
    }
}

impl Add for Dd {
    type Output = Dd;
    fn add(self, o: Dd) -> Dd {
        let (s, e) = two_sum(self.hi, o.hi);
        let (t, f) = two_sum(self.lo, o.lo);
        let x = renormalise(s, e + t);
        renormalise(x.hi, x.lo + f)
    }
}

impl Sub for Dd {
    type Output = Dd;
    fn sub(self, o: Dd) -> Dd {
        self + (-o)
    }
}

impl Mul for Dd {
    type Output = Dd;
    fn mul(self, o: Dd) -> Dd {
        let p = self.hi * o.hi;
        let e = self.hi.mul_add(o.hi, -p);
        renormalise(p, e + (self.hi * o.lo + self.lo * o.hi))
    }
}

impl Div for Dd {
    type Output = Dd;
    fn div(self, o: Dd) -> Dd {
        // Three quotient digits, each from the remainder of the last.
        let q1 = self.hi / o.hi;
        let r = self - o * Dd::from(q1);
        let q2 = r.hi / o.hi;
        let r = r - o * Dd::from(q2);
        let q3 = r.hi / o.hi;
        let q = renormalise(q1, q2);
        q + Dd::from(q3)
    }
}

impl Dd {
    /// √self for self > 0: the rounded root with one Newton correction.
    pub(crate) fn sqrt(self) -> Dd {
        let s = self.hi.sqrt();
        let r = self - Dd::from(s) * Dd::from(s);
        renormalise(s, r.hi / (2.0 * s))
    }
}

/// atan(x) for 0 ≤ x ≤ 1: the half-angle formula atan x = 2·atan(x / (1 + √(1 + x²)))
/// twice (|x| ≤ tan(π/16) after), then the Taylor series until its terms drop below 2⁻¹¹⁰.
pub(crate) fn atan(x: Real) -> Dd {
    atan_dd(Dd::from(x))
}

/// [`atan`] of a double-double argument in [0, 1].
pub(crate) fn atan_dd(x: Dd) -> Dd {
    let one = Dd::from(1.0);
    let mut y = x;
    for _ in 0..2 {
        y = y / (one + (one + y * y).sqrt());
    }
    let y2 = y * y;
    let mut power = y;
    let mut sum = y;
    for n in 1..60 {
        power = power * y2;
        if power.hi.abs() < 1e-34 {
            break;
        }
        let term = power / Dd::from((2 * n + 1) as Real);
        sum = if n % 2 == 1 { sum - term } else { sum + term };
    }
    sum * Dd::from(4.0)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn known_constants_come_out_to_both_parts() {
        // π/4 = FRAC_PI_4 + 3.0616…e-17; √2 = SQRT_2 − 9.6672…e-17.
        let a = atan(1.0);
        assert_eq!(a.hi, std::f64::consts::FRAC_PI_4);
        assert!(
            (a.lo - 1.224_646_799_147_353_2e-16 / 4.0).abs() < 1e-31,
            "{a:?}"
        );
        let r = Dd::from(2.0).sqrt();
        assert_eq!(r.hi, std::f64::consts::SQRT_2);
        assert!((r.lo + 9.667_293_313_452_913e-17).abs() < 1e-31, "{r:?}");
        // (1/3)·3 = 1 to about 2⁻¹⁰⁴.
        let third = Dd::from(1.0) / Dd::from(3.0);
        let back = third * Dd::from(3.0) - Dd::from(1.0);
        assert!(back.hi.abs() < 1e-30, "{back:?}");
    }

    #[test]
    fn atan_hi_is_the_libraries_atan_where_that_is_far_from_a_tie() {
        for k in 1..=64 {
            let x = k as Real / 64.0;
            let a = atan(x);
            let ulp = a.hi.abs() * Real::EPSILON;
            if a.lo.abs() < 0.4 * ulp {
                assert_eq!(a.hi, x.atan(), "atan({x})");
            }
        }
    }
}

#[cfg(test)]
mod c_library {
    use super::*;
    use crate::numerics::exact_lanes::KEEP_ATAN2;

    /// The C library's `atan2` against double-double values on 10⁵ arguments (unit vectors
    /// at every angle, and points in the unit square; 4·10⁶ for `docs/socialforce.md` with
    /// `SOCIALFORCE_CHECK_ARGUMENTS`): its errors stay inside what `exact_lanes` assumes,
    /// `0.5 + (1 − 1/KEEP_ATAN2)/2` ulp.
    #[test]
    fn the_c_librarys_errors_stay_inside_the_lanes_margins() {
        let mut u = crate::numerics::exact_lanes::uniform(1);
        let pi = Dd {
            hi: std::f64::consts::PI,
            lo: 1.224_646_799_147_353_2e-16,
        };
        let half_pi = pi * Dd::from(0.5);
        let (mut worst, mut hist): (Real, _) = (0.0, [0usize; 12]);
        for k in 0..crate::numerics::exact_lanes::tests::arguments_per_check(100_000) {
            let (y, x) = if k % 2 == 0 {
                let a = std::f64::consts::TAU * u();
                (a.sin(), a.cos())
            } else {
                (2.0 * u() - 1.0, 2.0 * u() - 1.0)
            };
            let (ax, ay) = (x.abs(), y.abs());
            let mut r = atan_dd(Dd::from(ax.min(ay)) / Dd::from(ax.max(ay)));
            if ay > ax {
                r = half_pi - r;
            }
            if x < 0.0 {
                r = pi - r;
            }
            if y < 0.0 {
                r = -r;
            }
            let g = y.atan2(x);
            let e = Real::from_bits(r.hi.to_bits() & 0x7ff0_0000_0000_0000) * Real::EPSILON;
            let err = ((Dd::from(g) - r).hi / e).abs();
            worst = worst.max(err);
            if err > 0.5 {
                hist[(((err - 0.5) * 100.0) as usize).min(11)] += 1;
            }
        }
        eprintln!("worst atan2 error {worst:.4} ulp; beyond 0.5 by 0.01 steps {hist:?}");
        assert!(
            worst < 0.5 + (1.0 - 1.0 / KEEP_ATAN2) / 2.0,
            "atan2 {worst}"
        );
    }
}
