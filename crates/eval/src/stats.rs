//! Summary statistics and the two-tailed Welch t-test that Table I marks with asterisks.

use statrs::distribution::{ContinuousCDF, StudentsT};

use crate::{Error, Real, Result};

/// Mean of the finite values (NaN when there is none).
pub fn mean(xs: &[Real]) -> Real {
    let (sum, n) = xs
        .iter()
        .filter(|x| x.is_finite())
        .fold((0.0, 0usize), |(s, n), x| (s + x, n + 1));
    if n == 0 { Real::NAN } else { sum / n as Real }
}

/// Sample standard deviation (n − 1) of the finite values (NaN for fewer than two).
pub fn std_dev(xs: &[Real]) -> Real {
    let finite: Vec<Real> = xs.iter().copied().filter(|x| x.is_finite()).collect();
    if finite.len() < 2 {
        return Real::NAN;
    }
    let m = mean(&finite);
    (finite.iter().map(|x| (x - m) * (x - m)).sum::<Real>() / (finite.len() - 1) as Real).sqrt()
}

/// The half-width of the two-sided `confidence` (e.g. 0.95) Student-t interval of the mean
/// of the finite values of `xs`: `t(1 − (1 − confidence)/2, n − 1) · s / √n` (NaN for fewer
/// than two values).
pub fn t_half_width(xs: &[Real], confidence: Real) -> Real {
    let n = xs.iter().filter(|x| x.is_finite()).count();
    if n < 2 || !(0.0..1.0).contains(&confidence) {
        return Real::NAN;
    }
    let dist = StudentsT::new(0.0, 1.0, (n - 1) as Real).expect("n − 1 ≥ 1");
    let t = dist.inverse_cdf(1.0 - (1.0 - confidence) / 2.0);
    t * std_dev(xs) / (n as Real).sqrt()
}

/// Result of a Welch t-test.
#[derive(Debug, Clone, Copy, PartialEq, serde::Serialize)]
pub struct TTest {
    /// The t statistic (positive when the first sample's mean is larger).
    pub t: Real,
    /// Welch–Satterthwaite degrees of freedom.
    pub df: Real,
    /// Two-tailed p-value.
    pub p: Real,
}

/// Two-tailed Welch (unequal variances) t-test of `a` against `b`, on their finite values.
///
/// Two samples with zero variance give p = 1 when their means are equal and p = 0 when they
/// differ (the limit of the statistic), so constant metrics never produce a NaN.
pub fn welch_t_test(a: &[Real], b: &[Real]) -> Result<TTest> {
    let fa: Vec<Real> = a.iter().copied().filter(|x| x.is_finite()).collect();
    let fb: Vec<Real> = b.iter().copied().filter(|x| x.is_finite()).collect();
    if fa.len() < 2 || fb.len() < 2 {
        return Err(Error::TooFewValues {
            a: fa.len(),
            b: fb.len(),
        });
    }
    let (na, nb) = (fa.len() as Real, fb.len() as Real);
    let (ma, mb) = (mean(&fa), mean(&fb));
    let (va, vb) = (std_dev(&fa).powi(2) / na, std_dev(&fb).powi(2) / nb);
    let se2 = va + vb;
    if se2 == 0.0 {
        let p = if ma == mb { 1.0 } else { 0.0 };
        let t = if ma == mb {
            0.0
        } else {
            (ma - mb).signum() * Real::INFINITY
        };
        return Ok(TTest {
            t,
            df: na + nb - 2.0,
            p,
        });
    }
    let t = (ma - mb) / se2.sqrt();
    let df = se2 * se2 / (va * va / (na - 1.0) + vb * vb / (nb - 1.0));
    let dist = StudentsT::new(0.0, 1.0, df).expect("df > 0 for two samples of two or more");
    let p = (2.0 * (1.0 - dist.cdf(t.abs()))).clamp(0.0, 1.0);
    Ok(TTest { t, df, p })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn t_interval_matches_the_table() {
        // Five values with s = 1: t(0.975, 4) = 2.776 (any table), so 2.776 / √5.
        let xs = [-1.0, -0.5, 0.0, 0.5, 1.0];
        let s = std_dev(&xs);
        let want = 2.776_445_105 * s / 5f64.sqrt();
        assert!((t_half_width(&xs, 0.95) - want).abs() < 1e-8);
        assert!(t_half_width(&[1.0], 0.95).is_nan());
    }

    /// R's `t.test(extra ~ group, data = sleep)` (Student's sleep data, Welch by default):
    /// t = -1.8608, df = 17.776, p-value = 0.07939.
    #[test]
    fn matches_r_on_the_sleep_data() {
        let g1 = [0.7, -1.6, -0.2, -1.2, -0.1, 3.4, 3.7, 0.8, 0.0, 2.0];
        let g2 = [1.9, 0.8, 1.1, 0.1, -0.1, 4.4, 5.5, 1.6, 4.6, 3.4];
        let r = welch_t_test(&g1, &g2).unwrap();
        assert!((r.t - -1.8608).abs() < 5e-5, "{r:?}");
        assert!((r.df - 17.776).abs() < 5e-4, "{r:?}");
        assert!((r.p - 0.07939).abs() < 5e-6, "{r:?}");
    }

    #[test]
    fn degenerate_samples() {
        assert_eq!(welch_t_test(&[1.0, 1.0], &[1.0, 1.0]).unwrap().p, 1.0);
        assert_eq!(welch_t_test(&[1.0, 1.0], &[2.0, 2.0]).unwrap().p, 0.0);
        assert!(welch_t_test(&[1.0], &[1.0, 2.0]).is_err());
        assert_eq!(mean(&[1.0, Real::NAN, 3.0]), 2.0);
        assert!((std_dev(&[1.0, 2.0, 3.0, 4.0]) - 1.2909944487358056).abs() < 1e-15);
    }
}
