//! The social force between pedestrians (Moussaïd et al. 2009, as PySocialForce implements
//! it): a push along the interaction direction and a sideways push whose side depends on the
//! angle between that direction and the line between the two.

use crate::config::SocialTermConfig;
use crate::forces::{normalize, np_sign};
use crate::{Real, Vec2};

/// Force on agent i from agent j, PySocialForce's way, without the factor.
///
/// The angle is the raw difference of two `atan2` values (not wrapped), the velocity
/// difference is `−1.0·(v_i − v_j)` so that signed zeros come out as in the package, and the
/// operation order is the package's.
/// The one departure: when the interaction vector is zero (two agents on one spot with equal
/// velocities) the package divides 0 by 0 and every agent turns NaN within two steps; here
/// that pair contributes nothing.
#[inline]
pub(crate) fn pair_pysocialforce(
    pi: Vec2,
    vi: Vec2,
    pj: Vec2,
    vj: Vec2,
    cfg: &SocialTermConfig,
) -> Vec2 {
    let (e, dist) = normalize(pi - pj);
    let u = Vec2::new(-1.0 * (vi.x - vj.x), -1.0 * (vi.y - vj.y));
    let w = Vec2::new(
        cfg.lambda_importance * u.x + e.x,
        cfg.lambda_importance * u.y + e.y,
    );
    let (t, length) = normalize(w);
    if length == 0.0 {
        return Vec2::ZERO;
    }
    let theta = t.y.atan2(t.x) - e.y.atan2(e.x);
    let b = cfg.gamma * length;
    let k_v = ((-1.0 * dist) / b - square(cfg.n_prime * b * theta)).exp();
    let k_a = -np_sign(theta) * ((-1.0 * dist) / b - square(cfg.n * b * theta)).exp();
    Vec2::new(
        k_v * t.x + k_a * (-1.0 * t.y),
        k_v * t.y + k_a * (1.0 * t.x),
    )
}

/// The social force on every agent, PySocialForce's way: for each i, the sum over all
/// j ≠ i in increasing j, times the factor.
pub(crate) fn social_pysocialforce(
    positions: &[Vec2],
    velocities: &[Vec2],
    cfg: &SocialTermConfig,
    out: &mut [Vec2],
) {
    for (i, f) in out.iter_mut().enumerate() {
        let mut acc = Vec2::ZERO;
        for j in 0..positions.len() {
            if j != i {
                let pair = pair_pysocialforce(
                    positions[i],
                    velocities[i],
                    positions[j],
                    velocities[j],
                    cfg,
                );
                acc.x += pair.x;
                acc.y += pair.y;
            }
        }
        *f = Vec2::new(acc.x * cfg.factor, acc.y * cfg.factor);
    }
}

/// Precomputed constants of the corrected social force.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CorrectedSocial {
    lambda: Real,
    gamma: Real,
    n: Real,
    n_prime: Real,
    factor: Real,
    /// A pair whose exponent exceeds this has |factor · f| < ε and is skipped.
    max_exponent: Real,
    /// `min(n, n′)`, for the lower bound of the exponent.
    n_min: Real,
}

impl CorrectedSocial {
    pub(crate) fn new(cfg: &SocialTermConfig) -> Self {
        let max_exponent = if cfg.pair_force_epsilon > 0.0 {
            (cfg.factor.abs() * std::f64::consts::SQRT_2 / cfg.pair_force_epsilon).ln()
        } else {
            Real::INFINITY
        };
        Self {
            lambda: cfg.lambda_importance,
            gamma: cfg.gamma,
            n: cfg.n,
            n_prime: cfg.n_prime,
            factor: cfg.factor,
            max_exponent,
            n_min: cfg.n.min(cfg.n_prime),
        }
    }

    /// Distance beyond which no pair can matter when no agent is faster than `max_speed`:
    /// the exponent is at least `ℓ/B` and `B ≤ γ(λ·2·max_speed + 1)`.
    pub(crate) fn interaction_range(&self, max_speed: Real) -> Real {
        self.gamma * (self.lambda * 2.0 * max_speed + 1.0) * self.max_exponent
    }

    /// Force on i from j (factor applied), or `None` when it is provably below ε.
    ///
    /// The angle is wrapped into (−π, π] by taking it as `atan2(ê × t̂, ê · t̂)`, which makes
    /// the force rotation invariant and antisymmetric: the force on j from i is the negative.
    /// The exponent is bounded below by `ℓ/B + (min(n, n′)·B·sin θ)²` (as |θ| ≥ |sin θ|)
    /// before any transcendental function is called.
    #[inline]
    pub(crate) fn pair(&self, pi: Vec2, vi: Vec2, pj: Vec2, vj: Vec2) -> Option<Vec2> {
        let d = pi - pj;
        let u = vj - vi;
        let dist_sq = d.length_squared();
        // ℓ/B ≥ ℓ/(γ(λ|u| + 1)) and (λ|u| + 1)² ≤ 2(λ²|u|² + 1): a test without square roots.
        let reach = self.gamma * self.max_exponent;
        if dist_sq > 2.0 * reach * reach * (self.lambda * self.lambda * u.length_squared() + 1.0) {
            return None;
        }
        let dist = dist_sq.sqrt();
        let e = if dist > 0.0 { d / dist } else { Vec2::ZERO };
        let w = self.lambda * u + e;
        let length = w.length();
        if length == 0.0 {
            return None;
        }
        let t = w / length;
        let b = self.gamma * length;
        let radial = dist / b;
        let sin = e.perp_dot(t);
        if radial + square(self.n_min * b * sin) > self.max_exponent {
            return None;
        }
        let theta = sin.atan2(e.dot(t));
        let k_v = (-radial - square(self.n_prime * b * theta)).exp();
        let k_a = -np_sign(theta) * (-radial - square(self.n * b * theta)).exp();
        Some(self.factor * (k_v * t + k_a * t.perp()))
    }
}

/// The corrected social force on every agent.
///
/// Agents are swept in order of x (`order` is scratch space of length n): once the x gap to
/// the next agent exceeds the interaction range no later agent can matter.
/// Each unordered pair is evaluated once and applied with opposite signs.
pub(crate) fn social_corrected(
    params: &CorrectedSocial,
    positions: &[Vec2],
    velocities: &[Vec2],
    order: &mut Vec<usize>,
    out: &mut [Vec2],
) {
    out.fill(Vec2::ZERO);
    let max_speed = velocities.iter().map(|v| v.length()).fold(0.0, Real::max);
    let range = params.interaction_range(max_speed);
    order.clear();
    order.extend(0..positions.len());
    order.sort_unstable_by(|&a, &b| positions[a].x.total_cmp(&positions[b].x).then(a.cmp(&b)));
    for (k, &i) in order.iter().enumerate() {
        let (pi, vi) = (positions[i], velocities[i]);
        for &j in &order[k + 1..] {
            let pj = positions[j];
            if pj.x - pi.x > range {
                break;
            }
            if let Some(f) = params.pair(pi, vi, pj, velocities[j]) {
                out[i] += f;
                out[j] -= f;
            }
        }
    }
}

#[inline]
fn square(x: Real) -> Real {
    x * x
}
