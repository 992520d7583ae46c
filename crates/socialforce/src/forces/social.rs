//! The social force between pedestrians (Moussaïd et al. 2009, as PySocialForce implements
//! it): a push along the interaction direction and a sideways push whose side depends on the
//! angle between that direction and the line between the two.

use wide::f64x4;

use crate::config::{NeighbourSearch, SocialTermConfig};
use crate::forces::cells::CellSearch;
use crate::forces::{normalize, np_sign};
use crate::numerics::social_lanes::{self, Run, Sorted};
use crate::{Real, Vec2};

/// Force on agent i from agent j, PySocialForce's way, without the factor.
///
/// The angle is the raw difference of two `atan2` values (not wrapped), the velocity
/// difference is `−(v_i − v_j)` (the package's `−1.0·(v_i − v_j)`, bit for bit) so that signed zeros come out as in the package, and the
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
    let u = Vec2::new(-(vi.x - vj.x), -(vi.y - vj.y));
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
    let k_v = ((-dist) / b - square(cfg.n_prime * b * theta)).exp();
    let k_a = -np_sign(theta) * ((-dist) / b - square(cfg.n * b * theta)).exp();
    Vec2::new(k_v * t.x + k_a * (-t.y), k_v * t.y + k_a * t.x)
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

/// [`social_pysocialforce`] with vector math: every unordered pair once, four at a time,
/// with `wide`'s `atan2` and `exp` and plain square roots (a few ulp from the C library);
/// the forces are then summed for each i over j ≠ i in increasing j, the package's order.
///
/// The package's pair (j, i) mirrors (i, j) exactly: ê, t̂ and the relative velocity change
/// sign, so its angles are those of (i, j) turned by π (unwrapped θ may shift by 2π).
/// A pair whose angle θ is within 1e-12 of zero is evaluated by the scalar code instead:
/// there the sideways push switches sides on the sign of θ, i.e. on the last bit of
/// `atan2` (pedestrians walking straight at each other, as everyone starting on the
/// crossing circle does). `matrix` is scratch space, at least n² long.
pub(crate) fn social_pysocialforce_x4(
    positions: &[Vec2],
    velocities: &[Vec2],
    cfg: &SocialTermConfig,
    matrix: &mut [Vec2],
    out: &mut [Vec2],
) {
    let n = positions.len();
    let mut lanes = [(0usize, 0usize); 4];
    let mut filled = 0;
    let run = |lanes: &[(usize, usize); 4], used: usize, matrix: &mut [Vec2]| {
        let forces = pairs4_pysocialforce(positions, velocities, lanes, cfg);
        for (&(i, j), (fij, fji)) in lanes[..used].iter().zip(forces) {
            matrix[i * n + j] = fij;
            matrix[j * n + i] = fji;
        }
    };
    for i in 0..n {
        for j in i + 1..n {
            lanes[filled] = (i, j);
            filled += 1;
            if filled == 4 {
                run(&lanes, 4, matrix);
                filled = 0;
            }
        }
    }
    if filled > 0 {
        let last = lanes[filled - 1];
        lanes[filled..].fill(last);
        run(&lanes, filled, matrix);
    }
    for (i, f) in out.iter_mut().enumerate() {
        let mut acc = Vec2::ZERO;
        for (j, pair) in matrix[i * n..(i + 1) * n].iter().enumerate() {
            if j != i {
                acc.x += pair.x;
                acc.y += pair.y;
            }
        }
        *f = Vec2::new(acc.x * cfg.factor, acc.y * cfg.factor);
    }
}

/// Angles within this of zero are left to the scalar code (see [`social_pysocialforce_x4`]).
const DEGENERATE_ANGLE: Real = 1e-12;

/// The pair forces (on i from j, on j from i) of four unordered pairs, PySocialForce's
/// formula lane by lane.
#[inline]
fn pairs4_pysocialforce(
    positions: &[Vec2],
    velocities: &[Vec2],
    pairs: &[(usize, usize); 4],
    cfg: &SocialTermConfig,
) -> [(Vec2, Vec2); 4] {
    let zero = f64x4::ZERO;
    let pi_ = f64x4::splat(std::f64::consts::PI);
    let (mut dx, mut dy, mut ux, mut uy) = ([0.0; 4], [0.0; 4], [0.0; 4], [0.0; 4]);
    for (l, &(i, j)) in pairs.iter().enumerate() {
        dx[l] = positions[i].x - positions[j].x;
        dy[l] = positions[i].y - positions[j].y;
        ux[l] = -(velocities[i].x - velocities[j].x);
        uy[l] = -(velocities[i].y - velocities[j].y);
    }
    let (dx, dy, ux, uy) = (
        f64x4::from(dx),
        f64x4::from(dy),
        f64x4::from(ux),
        f64x4::from(uy),
    );
    let dist = (dx * dx + dy * dy).sqrt();
    let at_zero = dist.simd_eq(zero);
    let ex = at_zero.select(zero, dx / dist);
    let ey = at_zero.select(zero, dy / dist);
    let lambda = f64x4::splat(cfg.lambda_importance);
    let wx = lambda * ux + ex;
    let wy = lambda * uy + ey;
    let length = (wx * wx + wy * wy).sqrt();
    let dead = length.simd_eq(zero);
    let tx = dead.select(zero, wx / length);
    let ty = dead.select(zero, wy / length);
    // atan2 of the pair (i, j), and of the mirrored (j, i): turned by π towards the other
    // half plane (by the sign bit of y, as atan2 of the negated vector); ê of a pair on one
    // spot is (0, 0) both ways.
    let alpha = ty.atan2(tx);
    let beta = at_zero.select(zero, ey.atan2(ex));
    let turn = |angle: f64x4, y: f64x4| y.is_sign_negative().select(angle + pi_, angle - pi_);
    let alpha_m = turn(alpha, ty);
    let beta_m = at_zero.select(zero, turn(beta, ey));
    let theta = alpha - beta;
    let theta_m = alpha_m - beta_m;
    let b = f64x4::splat(cfg.gamma) * length;
    let radial = (-dist) / b;
    let (np, nn) = (f64x4::splat(cfg.n_prime), f64x4::splat(cfg.n));
    let ks = |theta: f64x4| {
        let x = np * b * theta;
        let k_v = exp_or_zero(radial - x * x);
        let x = nn * b * theta;
        (k_v, exp_or_zero(radial - x * x))
    };
    let (k_v, k_a) = ks(theta);
    let (k_vm, k_am) = if theta_m.simd_eq(theta).all() {
        (k_v, k_a)
    } else {
        ks(theta_m)
    };
    let arr = |x: f64x4| x.to_array();
    let (theta, theta_m, tx, ty) = (arr(theta), arr(theta_m), arr(tx), arr(ty));
    let (k_v, k_a, k_vm, k_am) = (arr(k_v), arr(k_a), arr(k_vm), arr(k_am));
    let dead = dead.to_bitmask();
    let mut out = [(Vec2::ZERO, Vec2::ZERO); 4];
    for (l, (o, &(i, j))) in out.iter_mut().zip(pairs).enumerate() {
        if dead & (1 << l) != 0 {
            continue;
        }
        if theta[l].abs() < DEGENERATE_ANGLE || theta_m[l].abs() < DEGENERATE_ANGLE {
            let (pi, vi, pj, vj) = (positions[i], velocities[i], positions[j], velocities[j]);
            *o = (
                pair_pysocialforce(pi, vi, pj, vj, cfg),
                pair_pysocialforce(pj, vj, pi, vi, cfg),
            );
            continue;
        }
        let t = Vec2::new(tx[l], ty[l]);
        *o = (
            side_pysocialforce(k_v[l], k_a[l], theta[l], t),
            side_pysocialforce(k_vm[l], k_am[l], theta_m[l], -t),
        );
    }
    out
}

/// `K_v·t̂ + K_a·left(t̂)` with the sideways sign of θ, the package's last line.
#[inline]
fn side_pysocialforce(k_v: Real, k_a: Real, theta: Real, t: Vec2) -> Vec2 {
    let k_a = -np_sign(theta) * k_a;
    Vec2::new(k_v * t.x + k_a * (-t.y), k_v * t.y + k_a * t.x)
}

/// `exp`, with arguments below −700 (results under 1e-304, where `wide`'s range reduction
/// leaves the normal range) flushed to zero.
#[inline]
fn exp_or_zero(x: f64x4) -> f64x4 {
    let tiny = x.simd_lt(f64x4::splat(-700.0));
    tiny.select(f64x4::ZERO, x.max(f64x4::splat(-700.0)).exp())
}

/// Precomputed constants of the corrected social force.
#[derive(Debug, Clone, Copy)]
pub(crate) struct CorrectedSocial {
    pub(crate) lambda: Real,
    pub(crate) gamma: Real,
    pub(crate) n: Real,
    pub(crate) n_prime: Real,
    pub(crate) factor: Real,
    /// A pair whose exponent exceeds this has |factor · f| < ε and is skipped.
    pub(crate) max_exponent: Real,
    /// `min(n, n′)`, for the lower bound of the exponent.
    pub(crate) n_min: Real,
    /// Pairs farther apart than this are ignored (infinite: none).
    pub(crate) cutoff: Real,
    /// The search without a cut-off.
    pub(crate) search: NeighbourSearch,
    /// The cell list's pairs in `f32` (`single_precision`).
    pub(crate) single: bool,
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
            cutoff: cfg.cutoff_distance,
            search: cfg.search,
            single: cfg.single_precision,
        }
    }

    /// Distance beyond which no pair can matter when no agent is faster than `max_speed`:
    /// the exponent is at least `ℓ/B` and `B ≤ γ(λ·2·max_speed + 1)`.
    pub(crate) fn interaction_range(&self, max_speed: Real) -> Real {
        (self.gamma * (self.lambda * 2.0 * max_speed + 1.0) * self.max_exponent).min(self.cutoff)
    }

    /// Force on i from j (factor applied), or `None` when it is provably below ε
    /// ([`social_lanes::pair`]: the simulator's arithmetic, bit for bit).
    ///
    /// The angle is wrapped into (−π, π] by taking it as `atan2(ê × t̂, ê · t̂)`, which makes
    /// the force rotation invariant and antisymmetric: the force on j from i is the negative.
    #[inline]
    pub(crate) fn pair(&self, pi: Vec2, vi: Vec2, pj: Vec2, vj: Vec2) -> Option<Vec2> {
        social_lanes::pair(self, pi, vi, pj, vj)
    }
}

/// Scratch space of the corrected pair search, kept between steps.
#[derive(Debug, Clone, Default)]
pub(crate) struct PairSearch {
    /// Agent indices in sweep order (x-sorted), or grid entries `(cell y, cell x, agent)`.
    order: Vec<usize>,
    cells: Vec<(i64, i64, usize)>,
    sorted: Sorted,
    runs: Vec<Run>,
    cells_search: CellSearch,
}

impl PairSearch {
    /// The candidate pairs of the last evaluation: each went through the per-pair bound,
    /// those that passed through the force.
    pub(crate) fn candidates(&self) -> u64 {
        self.runs.iter().map(|r| u64::from(r.to - r.from)).sum()
    }

    /// The search order and runs of the last step.
    #[cfg(test)]
    pub(crate) fn runs_for_tests(&self) -> (Sorted, Vec<Run>) {
        (self.sorted.clone(), self.runs.clone())
    }
}

/// The corrected social force on every agent.
///
/// Each unordered pair is evaluated once and applied with opposite signs.
/// Without a cut-off distance the agents are swept in order of x: once the x gap to the next
/// agent exceeds the interaction range no later agent can matter.
/// With one, agents are sorted into square cells of that size and each cell is paired with
/// itself and its four forward neighbours.
/// With `search = "cells"` and no cut-off, the cell list of [`CellSearch`] finds the same
/// pairs as the sweep in linear time.
/// Either way an agent's candidates are a few contiguous runs of the search order, which
/// [`social_lanes::apply_runs`] evaluates eight at a time.
/// Both orders depend only on the state, so results are deterministic.
pub(crate) fn social_corrected(
    params: &CorrectedSocial,
    positions: &[Vec2],
    velocities: &[Vec2],
    search: &mut PairSearch,
    out: &mut [Vec2],
) {
    let n = positions.len();
    let runs = &mut search.runs;
    runs.clear();
    search.sorted.packed = false;
    let run = |i: usize, from: usize, to: usize| Run {
        i: i as u32,
        from: from as u32,
        to: to as u32,
    };
    if params.cutoff.is_finite() {
        let cell = params.cutoff;
        let cells = &mut search.cells;
        cells.clear();
        cells.extend(
            positions
                .iter()
                .enumerate()
                .map(|(i, p)| ((p.y / cell).floor() as i64, (p.x / cell).floor() as i64, i)),
        );
        cells.sort_unstable();
        search
            .sorted
            .fill(cells.iter().map(|c| c.2), positions, velocities);
        let first_at = |cy: i64, cx: i64| cells.partition_point(|&(y, x, _)| (y, x) < (cy, cx));
        for (k, &(cy, cx, _)) in cells.iter().enumerate() {
            // Rest of the own cell and the cell to the right: contiguous in sorted order.
            let end = first_at(cy, cx.saturating_add(2));
            if k + 1 < end {
                runs.push(run(k, k + 1, end));
            }
            // The three cells of the next row.
            let next = cy.saturating_add(1);
            let (from, to) = (
                first_at(next, cx.saturating_sub(1)),
                first_at(next, cx.saturating_add(2)),
            );
            if from < to {
                runs.push(run(k, from, to));
            }
        }
    } else if params.search == NeighbourSearch::Cells && params.max_exponent.is_finite() {
        let cells_search = &mut search.cells_search;
        cells_search.runs(params, positions, velocities, runs);
        search
            .sorted
            .fill(cells_search.order.iter().copied(), positions, velocities);
        search.sorted.packed = true;
    } else {
        let max_speed = velocities
            .iter()
            .map(|v| v.length_squared())
            .fold(0.0, Real::max)
            .sqrt();
        let range = params.interaction_range(max_speed);
        let (lo, hi) = positions
            .iter()
            .fold((Real::INFINITY, Real::NEG_INFINITY), |(lo, hi), p| {
                (lo.min(p.x), hi.max(p.x))
            });
        let order = &mut search.order;
        order.clear();
        order.extend(0..n);
        if hi - lo > range {
            order.sort_unstable_by(|&a, &b| {
                positions[a].x.total_cmp(&positions[b].x).then(a.cmp(&b))
            });
        } // else every pair is within range along x: index order, no sort.
        search
            .sorted
            .fill(order.iter().copied(), positions, velocities);
        let mut end = 0;
        for (k, &i) in order.iter().enumerate() {
            // The first agent out of range along x: it only moves forward.
            end = end.max(k + 1);
            while end < n && positions[order[end]].x - positions[i].x <= range {
                end += 1;
            }
            if k + 1 < end {
                runs.push(run(k, k + 1, end));
            }
        }
    }
    social_lanes::apply_runs(params, &mut search.sorted, runs, out);
}

#[inline]
fn square(x: Real) -> Real {
    x * x
}

#[cfg(test)]
pub(crate) mod tests {
    use super::*;

    /// Every unordered pair, no search structure: what the grid and the sweep must equal.
    fn brute_force(params: &CorrectedSocial, p: &[Vec2], v: &[Vec2]) -> Vec<Vec2> {
        let mut out = vec![Vec2::ZERO; p.len()];
        for i in 0..p.len() {
            for j in i + 1..p.len() {
                if let Some(f) = params.pair(p[i], v[i], p[j], v[j]) {
                    out[i] += f;
                    out[j] -= f;
                }
            }
        }
        out
    }

    fn scene(n: usize) -> (Vec<Vec2>, Vec<Vec2>) {
        crowd(n, 40.0)
    }

    /// A deterministic crowd: positions over ±`spread` m, velocities up to 1.5 m/s.
    pub(crate) fn crowd(n: usize, spread: Real) -> (Vec<Vec2>, Vec<Vec2>) {
        let mut state = 0x2545_f491_4f6c_dd1d_u64;
        let mut next = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as Real / (1u64 << 53) as Real
        };
        let p = (0..n)
            .map(|_| Vec2::new(spread * (2.0 * next() - 1.0), spread * (2.0 * next() - 1.0)))
            .collect();
        let v = (0..n)
            .map(|_| Vec2::new(3.0 * next() - 1.5, 3.0 * next() - 1.5))
            .collect();
        (p, v)
    }

    /// `|got − want|` in units of the last place of `want`.
    pub(crate) fn ulps(got: Real, want: Real) -> Real {
        if got == want {
            return 0.0;
        }
        (got - want).abs() / (want.abs().max(Real::MIN_POSITIVE) * Real::EPSILON)
    }

    /// `vector_math` (pysocialforce profile) uses `wide`'s vector `exp` and `atan2`: within a few ulp of the C library
    /// over the arguments the force takes (exponents in [−40, 0], every angle).
    #[test]
    fn vector_kernels_match_libm() {
        let (mut worst_exp, mut worst_atan): (Real, Real) = (0.0, 0.0);
        for k in 0..100_000 {
            let x = -40.0 * k as Real / 100_000.0;
            let xs = f64x4::from([x, x - 1e-3, x - 2e-3, x - 3e-3])
                .exp()
                .to_array();
            for (l, v) in xs.iter().enumerate() {
                worst_exp = worst_exp.max(ulps(*v, (x - 1e-3 * l as Real).exp()));
            }
            let theta =
                -std::f64::consts::PI + std::f64::consts::TAU * (k as Real + 0.5) / 100_000.0;
            let (sin, cos) = theta.sin_cos();
            let a = f64x4::splat(sin).atan2(f64x4::splat(cos)).to_array()[0];
            worst_atan = worst_atan.max(ulps(a, sin.atan2(cos)));
        }
        eprintln!("wide vs libm: exp {worst_exp:.2} ulp, atan2 {worst_atan:.2} ulp");
        assert!(
            worst_exp <= 4.0 && worst_atan <= 4.0,
            "exp {worst_exp}, atan2 {worst_atan}"
        );
    }

    #[test]
    fn vector_pysocialforce_equals_scalar_within_ulps() {
        for (n, spread) in [
            (1, 1.0),
            (2, 0.05),
            (3, 0.05),
            (5, 0.05),
            (11, 0.1),
            (40, 1.0),
        ] {
            // Scenes within a few metres (spread × ±40 m), where every pair matters.
            let (p, v) = scene(n);
            let p: Vec<Vec2> = p.iter().map(|p| *p * spread).collect();
            let cfg = SocialTermConfig::default();
            let mut want = vec![Vec2::ZERO; n];
            let mut got = vec![Vec2::ZERO; n];
            social_pysocialforce(&p, &v, &cfg, &mut want);
            social_pysocialforce_x4(&p, &v, &cfg, &mut vec![Vec2::ZERO; n * n], &mut got);
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (*g - *w).length() <= 1e-13 * w.length().max(1e-3),
                    "n {n}: {g:?} vs {w:?}"
                );
            }
        }
        // Two agents on one spot, with and without relative motion: no NaN, as the scalar.
        let p = [Vec2::ZERO, Vec2::ZERO, Vec2::new(1.0, 0.0)];
        let v = [
            Vec2::new(1.0, 0.0),
            Vec2::new(0.0, 1.0),
            Vec2::new(1.0, 0.0),
        ];
        let cfg = SocialTermConfig::default();
        let (mut want, mut got) = ([Vec2::ZERO; 3], [Vec2::ZERO; 3]);
        social_pysocialforce(&p, &v, &cfg, &mut want);
        social_pysocialforce_x4(&p, &v, &cfg, &mut [Vec2::ZERO; 9], &mut got);
        for (g, w) in got.iter().zip(&want) {
            assert!(
                g.is_finite() && (*g - *w).length() <= 1e-12,
                "{g:?} vs {w:?}"
            );
        }
    }

    /// The cell list over `p`, `v` against every pair: the same pairs (forces within
    /// summation rounding).
    fn cells_match_brute_force(p: &[Vec2], v: &[Vec2], epsilon: Real) {
        let cfg = SocialTermConfig {
            pair_force_epsilon: epsilon,
            search: NeighbourSearch::Cells,
            ..SocialTermConfig::default()
        };
        let params = CorrectedSocial::new(&cfg);
        let want = brute_force(&params, p, v);
        let mut got = vec![Vec2::ZERO; p.len()];
        social_corrected(&params, p, v, &mut PairSearch::default(), &mut got);
        for (i, (g, w)) in got.iter().zip(&want).enumerate() {
            assert!(
                (*g - *w).length() <= 1e-12 * w.length().max(1.0),
                "ε {epsilon}, agent {i}: {g:?} vs {w:?}"
            );
        }
    }

    #[test]
    fn cells_equal_brute_force() {
        for epsilon in [1e-9, 1e-3, 1e-1] {
            // Fast and slow crowds, spread out and packed.
            let (p, v) = crowd(600, 40.0);
            cells_match_brute_force(&p, &v, epsilon);
            let (p, v) = crowd(600, 8.0);
            let slow: Vec<Vec2> = v.iter().map(|v| *v * 0.1).collect();
            cells_match_brute_force(&p, &slow, epsilon);
            // One row of cells, one agent, everyone on one spot, an outlier far away.
            let line: Vec<Vec2> = (0..300).map(|i| Vec2::new(0.37 * i as Real, 0.0)).collect();
            cells_match_brute_force(&line, &v[..300], epsilon);
            cells_match_brute_force(&p[..1], &v[..1], epsilon);
            cells_match_brute_force(&[Vec2::ZERO; 5], &v[..5], epsilon);
            let mut far = p[..50].to_vec();
            far.push(Vec2::new(1e7, -3e6));
            cells_match_brute_force(&far, &v[..51], epsilon);
        }
    }

    #[test]
    fn cells_skip_what_cannot_matter() {
        // 2,000 slow agents over 160 m × 160 m at ε = 10⁻³: candidates are a small share of
        // all pairs, while they still equal every pair's sum (above).
        let (p, v) = crowd(2000, 80.0);
        let slow: Vec<Vec2> = v.iter().map(|v| *v * 0.2).collect();
        let cfg = SocialTermConfig {
            pair_force_epsilon: 1e-3,
            search: NeighbourSearch::Cells,
            ..SocialTermConfig::default()
        };
        let params = CorrectedSocial::new(&cfg);
        let mut search = PairSearch::default();
        let mut out = vec![Vec2::ZERO; p.len()];
        social_corrected(&params, &p, &slow, &mut search, &mut out);
        let (_, runs) = search.runs_for_tests();
        let candidates: u64 = runs.iter().map(|r| u64::from(r.to - r.from)).sum();
        let all = 2000 * 1999 / 2;
        assert!(candidates * 20 < all, "{candidates} of {all}");
        cells_match_brute_force(&p, &slow, 1e-3);
    }

    proptest::proptest! {
        #[test]
        fn cells_find_the_pairs_of_every_scene(
            agents in proptest::collection::vec(
                ((-30.0..30.0f64, -30.0..30.0f64), (-2.0..2.0f64, -2.0..2.0f64)), 0..120),
            epsilon in 1e-9..0.5f64,
        ) {
            let p: Vec<Vec2> = agents.iter().map(|a| Vec2::new(a.0.0, a.0.1)).collect();
            let v: Vec<Vec2> = agents.iter().map(|a| Vec2::new(a.1.0, a.1.1)).collect();
            cells_match_brute_force(&p, &v, epsilon);
        }
    }

    #[test]
    fn grid_and_sweep_equal_brute_force() {
        let (p, v) = scene(400);
        for cutoff in [Real::INFINITY, 10.0, 3.0, 0.7] {
            let cfg = SocialTermConfig {
                cutoff_distance: cutoff,
                ..SocialTermConfig::default()
            };
            let params = CorrectedSocial::new(&cfg);
            let want = brute_force(&params, &p, &v);
            let mut got = vec![Vec2::ZERO; p.len()];
            social_corrected(&params, &p, &v, &mut PairSearch::default(), &mut got);
            for (g, w) in got.iter().zip(&want) {
                assert!(
                    (*g - *w).length() <= 1e-12 * w.length().max(1.0),
                    "cutoff {cutoff}: {g:?} vs {w:?}"
                );
            }
        }
    }
}
