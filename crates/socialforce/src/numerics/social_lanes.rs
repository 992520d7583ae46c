//! The corrected social force's pair loop, eight pairs at a time.
//!
//! The agents are copied in search order (sorted by x, or by grid cell) into one array per
//! coordinate, so that the candidates j of an agent i are a few contiguous runs of that
//! order and load as whole vectors, without gathers. For eight candidates at once:
//! [`geometry`] and the bounds of [`CorrectedSocial`]; if any lane passes, [`force`] (the
//! angle, two exponentials and the force), kept where the lane passed and zero elsewhere;
//! then the force is added to i's running sum and subtracted from the eight j's
//! accumulators with one vector store each.
//!
//! The arithmetic is [`V`]'s and compiled three times (portable, AVX2 with FMA, AVX-512), chosen at
//! run time: every level gives the same bits (tested), so a result does not depend on the
//! processor.
//!
//! Why: the pair loop is almost all of a step at crowd scale, and one pair is a chain of
//! two square roots, three divisions, `atan2` and two `exp` (`docs/perf.md`).

#![allow(unsafe_code)]

use std::ops::Range;

use crate::forces::cells::{Band, CellSearch, Grid};
use crate::forces::social::CorrectedSocial;
use crate::numerics::lanes::{LANES, M, Portable, Scalar, Simd, Two, V};
use crate::numerics::lanes32::{F, MAX_LANES32, Portable32, Simd32, Two32};
use crate::numerics::social_lanes32::{Params32, force32, geometry32};
use crate::numerics::{CHUNK, chunked2, parallel};
use crate::{Real, Vec2};

/// The agents in search order, one array per coordinate, padded by four vectors of zeros;
/// and the force accumulators of the double-precision loops, in the same order.
#[derive(Debug, Clone, Default)]
pub(crate) struct Sorted {
    /// Original index of each entry.
    pub(crate) index: Vec<u32>,
    px: Vec<Real>,
    py: Vec<Real>,
    vx: Vec<Real>,
    vy: Vec<Real>,
    fx: Vec<Real>,
    fy: Vec<Real>,
    /// The runs are the cell list's, short: their pairs are packed into vectors
    /// ([`body_prefiltered`], [`body_single`]) rather than taken an agent at a time.
    pub(crate) packed: bool,
    /// The chunks' force sums of [`single_chunks`], kept between steps.
    chunks: Vec<Sums>,
}

/// Force sums of a range of the search order: entries `base..base + f.len()` (one chunk's
/// in [`single_chunks`], else the whole order's), `x` and `y` side by side (so that one
/// pair's update of an agent is one load and one store of both).
#[derive(Debug, Clone, Default)]
struct Sums {
    base: usize,
    f: Vec<[Real; 2]>,
}

impl Sorted {
    /// Fills the arrays with the agents in `order`.
    pub(crate) fn fill(&mut self, order: impl Iterator<Item = usize>, p: &[Vec2], v: &[Vec2]) {
        self.index.clear();
        self.index.extend(order.map(|i| i as u32));
        let n = self.index.len();
        for xs in [&mut self.px, &mut self.py, &mut self.vx, &mut self.vy] {
            // The first n entries are all written below; the padding stays zero from the
            // last resize, so a step of the same crowd writes no memory twice.
            if xs.len() != n + 4 * LANES {
                xs.clear();
                xs.resize(n + 4 * LANES, 0.0);
            }
        }
        let index = &self.index;
        for (xs, ys, of) in [
            (&mut self.px, &mut self.py, p),
            (&mut self.vx, &mut self.vy, v),
        ] {
            chunked2(&mut xs[..n], &mut ys[..n], |first, xs, ys| {
                for (k, (x, y)) in xs.iter_mut().zip(ys).enumerate() {
                    let q = of[index[first + k] as usize];
                    (*x, *y) = (q.x, q.y);
                }
            });
        }
    }
}

/// A run of candidates: entry `i` of [`Sorted`] against entries `from..to`.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) struct Run {
    pub(crate) i: u32,
    pub(crate) from: u32,
    pub(crate) to: u32,
}

/// The instruction set the pair loop runs on.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Level {
    /// The build's baseline (SSE2 on x86-64).
    Portable,
    /// AVX2 and FMA (x86-64).
    Avx2,
    /// AVX-512F and DQ (x86-64).
    Avx512,
}

impl Level {
    /// The widest this processor has, or the one `SOCIALFORCE_SIMD` names (`portable`,
    /// `avx2`, `avx512`; a level the processor lacks falls back to the widest it has). Read
    /// once. Every level gives the same results: the variable exists to time them.
    pub(crate) fn detect() -> Level {
        static LEVEL: std::sync::OnceLock<Level> = std::sync::OnceLock::new();
        *LEVEL.get_or_init(|| {
            let widest = Level::widest();
            match std::env::var("SOCIALFORCE_SIMD").as_deref() {
                Ok("portable") => Level::Portable,
                Ok("avx2") if widest != Level::Portable => Level::Avx2,
                Ok("avx512") if widest == Level::Avx512 => Level::Avx512,
                _ => widest,
            }
        })
    }

    /// The widest this processor has.
    fn widest() -> Level {
        #[cfg(target_arch = "x86_64")]
        {
            // Every processor with AVX2 has `popcnt` (the pair loop counts kept lanes).
            if !std::is_x86_feature_detected!("popcnt") {
                return Level::Portable;
            }
            if std::is_x86_feature_detected!("avx512f") && std::is_x86_feature_detected!("avx512dq")
            {
                return Level::Avx512;
            }
            if std::is_x86_feature_detected!("avx2") && std::is_x86_feature_detected!("fma") {
                return Level::Avx2;
            }
        }
        Level::Portable
    }

    /// Every level this processor can run, narrowest first.
    #[cfg(test)]
    pub(crate) fn available() -> Vec<Level> {
        let mut out = vec![Level::Portable];
        if Level::widest() != Level::Portable {
            out.push(Level::Avx2);
        }
        if Level::widest() == Level::Avx512 {
            out.push(Level::Avx512);
        }
        out
    }
}

/// Writes the corrected social force of every pair in `runs` into `out` (indexed by
/// original agent), on the widest instruction set available.
pub(crate) fn apply_runs(
    params: &CorrectedSocial,
    sorted: &mut Sorted,
    runs: &[Run],
    out: &mut [Vec2],
) {
    apply_runs_on(Level::detect(), params, sorted, runs, out);
}

/// [`apply_runs`] on a chosen instruction set (one the processor has).
pub(crate) fn apply_runs_on(
    level: Level,
    params: &CorrectedSocial,
    sorted: &mut Sorted,
    runs: &[Run],
    out: &mut [Vec2],
) {
    let n = sorted.index.len();
    // The cell list's runs in single precision (candidates' places are compared with their
    // run's end as f32: exact below 2²⁴);
    // crowds of at most SMALL go eight pairs at a time in double precision.
    if sorted.packed && params.single && SMALL < n && n < 1 << 24 {
        return single_chunks(level, params, sorted, runs, out);
    }
    let padded = sorted.px.len();
    for xs in [&mut sorted.fx, &mut sorted.fy] {
        xs.resize(padded, 0.0);
    }
    chunked2(&mut sorted.fx, &mut sorted.fy, |_, fx, fy| {
        fx.fill(0.0);
        fy.fill(0.0);
    });
    body_on(level, params, sorted, runs);
    for (k, &i) in sorted.index.iter().enumerate() {
        out[i as usize] = Vec2::new(sorted.fx[k], sorted.fy[k]);
    }
}

/// The pair loop ([`body`]) on instruction set `level`.
fn body_on(level: Level, params: &CorrectedSocial, sorted: &mut Sorted, runs: &[Run]) {
    match level {
        Level::Portable => body::<Portable, true>(params, sorted, runs),
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::detect` found the instruction set on this processor.
        Level::Avx2 => unsafe { body_avx2(params, sorted, runs) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx512 => unsafe { body_avx512(params, sorted, runs) },
        #[cfg(not(target_arch = "x86_64"))]
        _ => body::<Portable, true>(params, sorted, runs),
    }
}

/// [`body_single`] over chunks of [`CHUNK`] agents of the search order on rayon's pool,
/// each into its own sums, which are then added in chunk order, a block of [`CHUNK`]
/// entries at a time, and written to `out` (indexed by original agent; a crowd of at most
/// [`CHUNK`] is one chunk, whose sums are the loop's). `s`'s accumulators are not used.
/// The runs are the cell list's: by agent in search order, each agent's partners later in
/// that order, so a chunk's pairs touch its own agents and later ones only. The chunks are
/// fixed ranges, so the sums are the same on any number of threads; they differ from one
/// loop's only where an agent's pairs fall in two chunks and their `f32` forces do not add
/// exactly in `f64` (a few such sums exist only when forces differ by more than 2²⁹: none
/// changed a bit of the crowd example's 10,000 agents over 50 steps).
fn single_chunks(
    level: Level,
    params: &CorrectedSocial,
    s: &mut Sorted,
    runs: &[Run],
    out: &mut [Vec2],
) {
    use rayon::prelude::*;
    debug_assert!(runs.windows(2).all(|w| w[0].i <= w[1].i));
    let n = s.index.len();
    let mut chunks = std::mem::take(&mut s.chunks);
    chunks.resize_with(n.div_ceil(CHUNK), Sums::default);
    let coords = &*s;
    let work = |(c, sums): (usize, &mut Sums)| {
        let base = c * CHUNK;
        let first = runs.partition_point(|r| (r.i as usize) < base);
        let end = runs.partition_point(|r| (r.i as usize) < base + CHUNK);
        let runs = &runs[first..end];
        let last = runs
            .iter()
            .map(|r| r.to as usize)
            .fold((base + CHUNK).min(n), usize::max);
        sums.base = base;
        sums.f.clear();
        sums.f.resize(last - base, [0.0; 2]);
        single_on(level, params, coords, runs, sums);
    };
    if parallel(n) {
        chunks.par_iter_mut().enumerate().for_each(work);
    } else {
        chunks.iter_mut().enumerate().for_each(work);
    }
    // Each block of CHUNK entries of the search order: zero, plus every chunk's sums that
    // reach it in chunk order (its own, and the tails of earlier chunks whose partners
    // reach into it), written straight to the agents' places.
    let mut block = [[0.0 as Real; 2]; CHUNK];
    for d in 0..chunks.len() {
        let base = d * CHUNK;
        let len = CHUNK.min(n - base);
        let block = &mut block[..len];
        block.fill([0.0; 2]);
        for sums in &chunks[..=d] {
            let (from, to) = (
                sums.base.max(base),
                (sums.base + sums.f.len()).min(base + len),
            );
            if from >= to {
                continue;
            }
            for (b, f) in block[from - base..to - base]
                .iter_mut()
                .zip(&sums.f[from - sums.base..to - sums.base])
            {
                *b = [b[0] + f[0], b[1] + f[1]];
            }
        }
        for (f, &i) in block.iter().zip(&s.index[base..base + len]) {
            out[i as usize] = Vec2::new(f[0], f[1]);
        }
    }
    s.chunks = chunks;
}

/// [`body_single`] on instruction set `level`.
fn single_on(level: Level, params: &CorrectedSocial, s: &Sorted, runs: &[Run], sums: &mut Sums) {
    match level {
        #[cfg(target_arch = "x86_64")]
        // SAFETY: `Level::detect` found the instruction set on this processor.
        Level::Avx2 => unsafe { single_avx2(params, s, runs, sums) },
        #[cfg(target_arch = "x86_64")]
        // SAFETY: as above.
        Level::Avx512 => unsafe { single_avx512(params, s, runs, sums) },
        _ => body_single::<Portable32>(params, s, runs, sums),
    }
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,popcnt")]
fn single_avx2(params: &CorrectedSocial, s: &Sorted, runs: &[Run], sums: &mut Sums) {
    body_single::<crate::numerics::lanes32::Avx2x8>(params, s, runs, sums)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,popcnt")]
fn single_avx512(params: &CorrectedSocial, s: &Sorted, runs: &[Run], sums: &mut Sums) {
    body_single::<crate::numerics::lanes32::Avx512x16>(params, s, runs, sums)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,popcnt")]
fn body_avx2(params: &CorrectedSocial, sorted: &mut Sorted, runs: &[Run]) {
    body::<crate::numerics::lanes::Avx2, false>(params, sorted, runs)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,popcnt")]
fn body_avx512(params: &CorrectedSocial, sorted: &mut Sorted, runs: &[Run]) {
    body::<crate::numerics::lanes::Avx512, true>(params, sorted, runs)
}

/// The cell list's runs of every cell ([`CellSearch::band_runs`]) on the widest
/// instruction set available: the cells' box tests a vector at a time. The same runs on
/// every level (the tests are lane by lane). A crowd of more than [`CHUNK`] agents is
/// searched in bands of rows on rayon's pool, their runs then appended in row order: a
/// cell's runs depend on the cells only, so the runs are the same on any number of threads.
pub(crate) fn cell_runs_all(
    search: &mut CellSearch,
    params: &CorrectedSocial,
    grid: Grid,
    runs: &mut Vec<Run>,
) {
    use rayon::prelude::*;
    let level = Level::detect();
    let bands = if parallel(search.order.len()) { 16 } else { 1 };
    let per_band = grid.rows.div_ceil(bands).max(1);
    let mut scratch = std::mem::take(&mut search.bands);
    scratch.resize_with(grid.rows.div_ceil(per_band), Band::default);
    let shared = &*search;
    let work = |(b, band): (usize, &mut Band)| {
        band.runs.clear();
        let rows = b * per_band..((b + 1) * per_band).min(grid.rows);
        match level {
            #[cfg(target_arch = "x86_64")]
            // SAFETY: `Level::detect` found the instruction set on this processor.
            Level::Avx2 => unsafe { band_runs_avx2(shared, params, grid, rows, band) },
            #[cfg(target_arch = "x86_64")]
            // SAFETY: as above.
            Level::Avx512 => unsafe { band_runs_avx512(shared, params, grid, rows, band) },
            _ => shared.band_runs::<Portable>(params, grid, rows, band),
        }
    };
    if bands > 1 {
        scratch.par_iter_mut().enumerate().for_each(work);
    } else {
        scratch.iter_mut().enumerate().for_each(work);
    }
    for band in &scratch {
        runs.extend_from_slice(&band.runs);
    }
    search.bands = scratch;
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx2,fma,popcnt")]
fn band_runs_avx2(s: &CellSearch, p: &CorrectedSocial, g: Grid, rows: Range<usize>, b: &mut Band) {
    s.band_runs::<crate::numerics::lanes::Avx2>(p, g, rows, b)
}

#[cfg(target_arch = "x86_64")]
#[target_feature(enable = "avx512f,avx512dq,popcnt")]
fn band_runs_avx512(
    s: &CellSearch,
    p: &CorrectedSocial,
    g: Grid,
    rows: Range<usize>,
    b: &mut Band,
) {
    s.band_runs::<crate::numerics::lanes::Avx512>(p, g, rows, b)
}

/// 0, 1, 2, …: each lane's offset from a vector's first candidate.
const IOTA: [Real; 4 * LANES] = {
    let mut out = [0.0; 4 * LANES];
    let mut k = 0;
    while k < 4 * LANES {
        out[k] = k as Real;
        k += 1;
    }
    out
};

/// [`IOTA`] in `f32`.
const IOTA32: [f32; MAX_LANES32] = {
    let mut out = [0.0; MAX_LANES32];
    let mut k = 0;
    while k < MAX_LANES32 {
        out[k] = k as f32;
        k += 1;
    }
    out
};

/// Crowds of at most this many agents go eight pairs at a time ([`body_packed`]) rather than
/// eight candidates of one agent: their runs are shorter than a vector. The choice depends
/// on the crowd's size only, never on the processor.
const SMALL: usize = 8;

/// Every pair of every run laid out side by side, eight pairs per vector (copied into lane
/// arrays, 32 pairs at a time), each force applied to its two agents in pair order: for
/// crowds so small that one agent's candidates would leave most lanes of a vector empty
/// (the cell list's short runs are packed too, by [`body_prefiltered`] and
/// [`body_single`]).
#[inline(always)]
fn body_packed<S: Simd>(params: &CorrectedSocial, s: &mut Sorted, runs: &[Run]) {
    const CAP: usize = 4 * LANES;
    let mut ids = [(0u32, 0u32); CAP];
    let mut lanes = [[0.0 as Real; CAP + LANES]; 8];
    let mut count = 0;
    for run in runs {
        let i = run.i as usize;
        let mut j = run.from as usize;
        let to = run.to as usize;
        while j < to {
            // As many of the run's candidates as fit, a vector at a time (a copy may run
            // up to a vector past `take`: the lanes have room, and later pairs overwrite it).
            let take = (to - j).min(CAP - count);
            let sp = V::<S>::splat;
            let own = [sp(s.px[i]), sp(s.py[i]), sp(s.vx[i]), sp(s.vy[i])];
            let mut c = 0;
            while c < take {
                for (lane, value) in lanes[..4].iter_mut().zip(own) {
                    value.store(lane, count + c);
                }
                for (lane, column) in lanes[4..].iter_mut().zip([&s.px, &s.py, &s.vx, &s.vy]) {
                    V::<S>::load(column, j + c).store(lane, count + c);
                }
                c += LANES;
            }
            for (k, id) in ids[count..count + take].iter_mut().enumerate() {
                *id = (i as u32, (j + k) as u32);
            }
            count += take;
            j += take;
            if count == CAP {
                packed_forces::<S>(params, s, &ids, &lanes, count);
                count = 0;
            }
        }
    }
    if count > 0 {
        // Lanes past `count` hold earlier pairs' values: evaluated, never applied.
        packed_forces::<S>(params, s, &ids, &lanes, count);
    }
}

/// Pairs packed as in [`body_packed`], for the cell list's runs, whose candidates mostly
/// fail the bound (a crowd's pass one time in four or five): each vector of a run's
/// candidates first goes through [`within_reach`], a cheap necessary condition of the
/// bound, and only those that meet it are copied into the lanes, packed (`vcompresspd` on
/// AVX-512), for the whole geometry. The candidates left out would have failed the bound
/// and added +0: the same forces, the same sums in the same order, the same bits.
#[inline(always)]
fn body_prefiltered<S: Simd, const FOUR: bool>(
    params: &CorrectedSocial,
    s: &mut Sorted,
    runs: &[Run],
) {
    const CAP: usize = 4 * LANES;
    let iota = V::<S>::load(&IOTA, 0);
    let reach = Reach::new(params);
    // The pairs' p_i − p_j and v_j − v_i, then i and j (as f64: exact below 2⁵³).
    let mut lanes = [[0.0 as Real; CAP + LANES]; 6];
    let mut count = 0;
    let mut passed = Passed::default();
    for run in runs {
        let i = run.i as usize;
        let mut j = run.from as usize;
        let to = run.to as usize;
        let sp = V::<S>::splat;
        let own = [sp(s.px[i]), sp(s.py[i]), sp(s.vx[i]), sp(s.vy[i])];
        let (i_lane, end) = (sp(i as Real), sp(to as Real));
        while j < to {
            let l = |column: &[Real]| V::<S>::load(column, j);
            let at = iota + sp(j as Real);
            // The pair's differences, as the geometry takes them.
            let d = [
                own[0] - l(&s.px),
                own[1] - l(&s.py),
                l(&s.vx) - own[2],
                l(&s.vy) - own[3],
            ];
            let near = within_reach(&reach, &d);
            // Lanes past the run hold other agents or padding.
            let keep = near.and(at.lt(end)).bits();
            // Without a branch on `keep` (it is as good as random): a vector none of whose
            // lanes is kept writes past `count` and leaves it.
            i_lane.store(&mut lanes[4], count);
            for (k, value) in [0, 1, 2, 3, 5]
                .into_iter()
                .zip([d[0], d[1], d[2], d[3], at])
            {
                value.compress_store(keep, &mut lanes[k], count);
            }
            count += keep.count_ones() as usize;
            if count >= CAP {
                prefiltered_forces::<S, FOUR>(params, s, &lanes, CAP, &mut passed);
                // The pairs past the batch move to its front.
                for lane in lanes.iter_mut() {
                    lane.copy_within(CAP..count, 0);
                }
                count -= CAP;
            }
            j += LANES;
        }
    }
    if count > 0 {
        // Lanes past `count` hold earlier pairs' values: evaluated, never applied.
        prefiltered_forces::<S, FOUR>(params, s, &lanes, count, &mut passed);
    }
}

/// The forces of the first `count` pairs of `lanes` (the columns of [`body_prefiltered`]),
/// applied to `s`'s accumulators: the geometry of all of them, then the force of only
/// those that pass, gathered eight to a vector (a crowd's candidates pass one time in two
/// or three even after the reach test). Both four vectors issued side by side (two on
/// AVX2, whose vectors are two registers each): one vector at a time left the processor
/// waiting on each one's chain of Newton steps and polynomials. The same arithmetic lane
/// by lane and the same order of sums as without the gathering, so the same bits.
#[inline(always)]
fn prefiltered_forces<S: Simd, const FOUR: bool>(
    params: &CorrectedSocial,
    s: &mut Sorted,
    lanes: &[[Real; 5 * LANES]; 6],
    count: usize,
    passed: &mut Passed,
) {
    passed.count = 0;
    if FOUR {
        compact_passing::<Two<Two<S>>>(params, lanes, count, passed);
    } else {
        compact_passing::<Two<S>>(params, lanes, count, passed);
    }
    let mut at = 0;
    if FOUR {
        at = passed_forces::<S, Two<Two<S>>>(params, s, passed, at);
    }
    at = passed_forces::<S, Two<S>>(params, s, passed, at);
    passed_forces::<S, S>(params, s, passed, at);
}

/// [`body_prefiltered`] in single precision ([`crate::numerics::social_lanes32`]), `T::N`
/// candidates a vector: each pair's differences taken in `f64` and rounded to `f32`, the
/// reach test on them (widened by 10⁻⁴ for the rounding, so that it never drops a pair the
/// single-precision bound keeps), the kept ones packed 32 to a batch for the geometry and
/// force. Deterministic and the same on every instruction set: the arithmetic is lane by
/// lane and the forces are added in pair order.
#[inline(always)]
fn body_single<T: Simd32>(params: &CorrectedSocial, s: &Sorted, runs: &[Run], sums: &mut Sums) {
    const CAP: usize = 4 * LANES;
    let p32 = Params32::new(params);
    let sp = F::<T>::splat;
    let iota = F::<T>::load(&IOTA32, 0);
    let c = sp((params.gamma * params.max_exponent.max(0.0) * (1.0 + 1e-4)) as f32);
    let lambda = sp(params.lambda as f32);
    // The pairs' p_i − p_j and v_j − v_i, i and j, and (p_i − p_j) × (v_j − v_i).
    let mut lanes = [[0.0f32; CAP + MAX_LANES32]; 7];
    let mut count = 0;
    for run in runs {
        let i = run.i as usize;
        let mut j = run.from as usize;
        let to = run.to as usize;
        // i and j travel as the bits of whole numbers (so the scatter reads them without a
        // conversion); `at` is j as a float, for the test against the run's end.
        let (i_lane, end) = (sp(f32::from_bits(i as u32)), sp(to as f32));
        let own = [s.px[i], s.py[i], s.vx[i], s.vy[i]];
        while j < to {
            let at = iota + sp(j as f32);
            let d = F::<T>::pair_diffs([&s.px, &s.py, &s.vx, &s.vy], j, own);
            let dist_sq = d[0].mul_add(d[0], d[1] * d[1]);
            let speed = d[2].mul_add(d[2], d[3] * d[3]).sqrt();
            let r = c * lambda.mul_add(speed, sp(1.0));
            // Lanes past the run hold other agents or padding; NaN lanes fail.
            let keep = dist_sq.le(r * r).and(at.lt(end)).bits();
            let [dx, dy, ux, uy, i_col, j_col, cross] = &mut lanes;
            i_lane.store(i_col, count);
            F::compress_with_places(
                [d[0], d[1], d[2], d[3], d[4]],
                keep,
                [dx, dy, ux, uy, cross],
                j as u32,
                j_col,
                count,
            );
            count += keep.count_ones() as usize;
            if count >= CAP {
                single_forces::<T>(&p32, sums, &lanes, CAP);
                // The pairs past CAP (fewer than a vector's) to the front: a vector's worth
                // copied in registers, not by a call (which would also spill every register).
                for lane in lanes.iter_mut() {
                    let mut k = 0;
                    while k < MAX_LANES32 {
                        F::<T>::load(lane, CAP + k).store(lane, k);
                        k += T::N;
                    }
                }
                count -= CAP;
            }
            j += T::N;
        }
    }
    if count > 0 {
        // Lanes past `count` hold earlier pairs' values: evaluated, never applied.
        single_forces::<T>(&p32, sums, &lanes, count);
    }
}

/// The forces of the first `count` pairs of `lanes` (the columns of [`body_single`]),
/// two vectors' geometry and force at a time without a branch (side by side, [`Two32`], so
/// that the processor overlaps their long dependency chains: 6 % faster a step at 10,000
/// agents than one vector at a time), then each passing pair's force added to its two
/// agents' `f64` sums in pair order.
#[inline(always)]
fn single_forces<T: Simd32>(
    p: &Params32,
    s: &mut Sums,
    lanes: &[[f32; 4 * LANES + MAX_LANES32]; 7],
    count: usize,
) {
    const CAP: usize = 4 * LANES;
    let mut fx = [0.0f32; CAP + MAX_LANES32];
    let mut fy = [0.0f32; CAP + MAX_LANES32];
    let mut passing = 0u64;
    let mut at = 0;
    // CAP is a whole number of pairs of vectors, so the pairs' loads and stores stay within
    // the columns.
    const { assert!(CAP.is_multiple_of(2 * MAX_LANES32)) };
    while at < count {
        let l = |k: usize| F::<Two32<T>>::load(&lanes[k], at);
        let g = geometry32(p, [l(0), l(1), l(2), l(3), l(6)]);
        let f = force32(p, &g);
        f[0].store(&mut fx, at);
        f[1].store(&mut fy, at);
        passing |= u64::from(g.pass.bits()) << at;
        at += 2 * T::N;
    }
    let mut bits = passing & ((1u64 << count) - 1);
    while bits != 0 {
        let k = bits.trailing_zeros() as usize;
        bits &= bits - 1;
        let (i, j) = (
            lanes[4][k].to_bits() as usize - s.base,
            lanes[5][k].to_bits() as usize - s.base,
        );
        let (x, y) = (Real::from(fx[k]), Real::from(fy[k]));
        let fi = &mut s.f[i];
        (fi[0], fi[1]) = (fi[0] + x, fi[1] + y);
        let fj = &mut s.f[j];
        (fj[0], fj[1]) = (fj[0] - x, fj[1] - y);
    }
}

/// The constants of [`within_reach`].
struct Reach {
    /// `γ·max(M, 0)` widened by 10⁻⁹ for rounding.
    c: Real,
    lambda: Real,
}

impl Reach {
    fn new(params: &CorrectedSocial) -> Reach {
        Reach {
            c: params.gamma * params.max_exponent.max(0.0) * (1.0 + 1e-9),
            lambda: params.lambda,
        }
    }
}

/// Lanes whose pair is within `γ·M·(λ|v_j − v_i| + 1)`: a necessary condition of the bound
/// of [`geometry`], as ℓ/B ≥ |p_i − p_j| / (γ(λ|v_j − v_i| + 1)) (|ê| = 1) and ℓ/B ≤ M there.
/// One square root and no division, where the geometry takes two reciprocal square roots'
/// Newton steps, and the angle.
#[inline(always)]
fn within_reach<S: Simd>(reach: &Reach, &[dx, dy, ux, uy]: &[V<S>; 4]) -> M<S> {
    let s = V::<S>::splat;
    let dist_sq = dx.mul_add(dx, dy * dy);
    let speed = ux.mul_add(ux, uy * uy).sqrt();
    let r = s(reach.c) * s(reach.lambda).mul_add(speed, s(1.0));
    // NaN lanes fail, as they fail the bound.
    dist_sq.le(r * r)
}

/// The forces of the first `count` pairs of `lanes`, applied to `s`'s accumulators in
/// pair order, a vector at a time.
#[inline(always)]
fn packed_forces<S: Simd>(
    params: &CorrectedSocial,
    s: &mut Sorted,
    ids: &[(u32, u32)],
    lanes: &[[Real; 5 * LANES]; 8],
    count: usize,
) {
    let zero = V::<S>::splat(0.0);
    let mut at = 0;
    while at < count {
        let l = |k: usize| V::<S>::load(&lanes[k], at);
        let g = geometry(
            params,
            [l(0), l(1)],
            [l(2), l(3)],
            [l(4), l(5)],
            [l(6), l(7)],
        );
        if g.pass.bits() != 0 {
            let f = force(params, g.sin, g.cos, g.radial, g.b, [g.tx, g.ty]);
            let (fx, fy) = (g.pass.select(f[0], zero), g.pass.select(f[1], zero));
            let n = (count - at).min(LANES);
            scatter(s, &ids[at..at + n], fx.to_array(), fy.to_array());
        }
        at += LANES;
    }
}

/// The geometry of the first `count` pairs of `lanes`, `W::N` at a time; the pairs that
/// pass, with their geometry, appended to `passed` in pair order.
#[inline(always)]
fn compact_passing<W: Simd>(
    params: &CorrectedSocial,
    lanes: &[[Real; 5 * LANES]; 6],
    count: usize,
    passed: &mut Passed,
) {
    let mut at = 0;
    while at < count {
        let l = |k: usize| V::<W>::load(&lanes[k], at);
        let g = geometry_of(params, l(0), l(1), l(2), l(3));
        let live = (count - at).min(W::N);
        let mut bits = g.pass.bits() & (((1u64 << live) - 1) as u32);
        if bits != 0 {
            // Stored one by one: an array `map` would call the store out of line, without
            // the instruction set of the caller.
            let mut values = [[0.0; 4 * LANES]; 6];
            g.sin.store(&mut values[0], 0);
            g.cos.store(&mut values[1], 0);
            g.radial.store(&mut values[2], 0);
            g.b.store(&mut values[3], 0);
            g.tx.store(&mut values[4], 0);
            g.ty.store(&mut values[5], 0);
            while bits != 0 {
                let k = bits.trailing_zeros() as usize;
                bits &= bits - 1;
                let n = passed.count;
                let id = |c: usize| lanes[c][at + k] as u32;
                passed.ids[n] = (id(4), id(5));
                for (column, value) in passed.values.iter_mut().zip(&values) {
                    column[n] = value[k];
                }
                passed.count += 1;
            }
        }
        at += W::N;
    }
}

/// The forces of `passed`'s pairs from `at` on, `W::N` at a time while at least that many
/// remain (all of them when `W` is one vector), applied in pair order; returns where it
/// stopped.
#[inline(always)]
fn passed_forces<S: Simd, W: SideBySide<S>>(
    params: &CorrectedSocial,
    s: &mut Sorted,
    passed: &Passed,
    mut at: usize,
) -> usize {
    let whole = W::N == S::N;
    while at + W::N <= passed.count || (whole && at < passed.count) {
        let l = |k: usize| V::<W>::load(&passed.values[k], at);
        let f = force(params, l(0), l(1), l(2), l(3), [l(4), l(5)]);
        for k in 0..W::K {
            let from = at + k * LANES;
            let n = passed.count.saturating_sub(from).min(LANES);
            let (fx, fy) = (W::part(f[0], k), W::part(f[1], k));
            scatter(s, &passed.ids[from..from + n], fx.to_array(), fy.to_array());
        }
        at += W::N;
    }
    at
}

/// Adds lane k's force to pair k's first agent and subtracts it from its second, in pair
/// order.
#[inline(always)]
fn scatter(s: &mut Sorted, ids: &[(u32, u32)], fx: [Real; LANES], fy: [Real; LANES]) {
    for (k, &(i, j)) in ids.iter().enumerate() {
        let (i, j) = (i as usize, j as usize);
        s.fx[i] += fx[k];
        s.fy[i] += fy[k];
        s.fx[j] -= fx[k];
        s.fy[j] -= fy[k];
    }
}

/// The pairs of one batch that pass the bound, and their geometry (sin, cos, ℓ/B, B, t̂).
struct Passed {
    ids: [(u32, u32); 4 * LANES],
    values: [[Real; 4 * LANES]; 6],
    count: usize,
}

impl Default for Passed {
    fn default() -> Self {
        // Lanes past `count` are evaluated and never applied: any finite value will do.
        Passed {
            ids: [(0, 0); 4 * LANES],
            values: [[1.0; 4 * LANES]; 6],
            count: 0,
        }
    }
}

/// Tests switch the four-wide loop off to check that it changes no bit.
#[cfg(test)]
static ONE_WIDE: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

#[inline(always)]
fn one_wide() -> bool {
    #[cfg(test)]
    return ONE_WIDE.load(std::sync::atomic::Ordering::Relaxed);
    #[cfg(not(test))]
    false
}

/// Every run, thirty-two candidates at a time while more than 24 remain (`FOUR`; sixteen
/// while more than 8 remain otherwise), then eight at a time (see the module's
/// documentation). The 32 are four vectors issued side by side ([`Two`] of [`Two`]): four
/// independent dependency chains for the processor to overlap, where one chain of square
/// roots, divisions and polynomials left it waiting (1.3× at 200 agents). AVX-512 takes four
/// (two: 0.88× at 200 agents), AVX2, whose vectors are two registers each, two (four spill:
/// two are 1.27× faster at 200 agents). Every width gives the same bits: the same arithmetic
/// lane by lane and the same sums in the same order (adding a zero force changes nothing,
/// as the sums start at +0 and never become −0).
#[inline(always)]
fn body<S: Simd, const FOUR: bool>(params: &CorrectedSocial, s: &mut Sorted, runs: &[Run]) {
    if s.index.len() <= SMALL {
        return body_packed::<S>(params, s, runs);
    }
    if s.packed {
        // The cell list's runs in double precision (single goes through `single_chunks`).
        return body_prefiltered::<S, FOUR>(params, s, runs);
    }
    let iota4 = V::<Two<Two<S>>>::load(&IOTA, 0);
    let iota2 = V::<Two<S>>::load(&IOTA, 0);
    let iota = V::<S>::load(&IOTA, 0);
    let zero = V::<S>::splat(0.0);
    for run in runs {
        let i = run.i as usize;
        let mut sum = [zero, zero];
        let mut j = run.from as usize;
        let to = run.to as usize;
        if FOUR {
            j = side_by_side(params, s, i, j, to, iota4, &mut sum);
        } else {
            j = side_by_side(params, s, i, j, to, iota2, &mut sum);
        }
        while j < to {
            if let Some(f) = forces_at(params, s, i, j, to, iota) {
                apply(s, j, f, &mut sum);
            }
            j += LANES;
        }
        s.fx[i] += sum[0].sum();
        s.fy[i] += sum[1].sum();
    }
}

/// The forces on entry `i` from the `W::N` candidates at `j..` (those of the run `..to`),
/// zero where the bound fails or past the run; `None` when no lane passes.
#[inline(always)]
fn forces_at<W: Simd>(
    params: &CorrectedSocial,
    s: &Sorted,
    i: usize,
    j: usize,
    to: usize,
    iota: V<W>,
) -> Option<[V<W>; 2]> {
    let pi = [V::<W>::splat(s.px[i]), V::splat(s.py[i])];
    let vi = [V::<W>::splat(s.vx[i]), V::splat(s.vy[i])];
    let pj = [V::load(&s.px, j), V::load(&s.py, j)];
    let vj = [V::load(&s.vx, j), V::load(&s.vy, j)];
    let g = geometry(params, pi, vi, pj, vj);
    // Lanes past the run (they hold other agents or padding) do not count.
    let pass = g.pass.and(iota.lt(V::splat((to - j) as Real)));
    if pass.bits() == 0 {
        return None;
    }
    let f = force(params, g.sin, g.cos, g.radial, g.b, [g.tx, g.ty]);
    let zero = V::splat(0.0);
    Some([pass.select(f[0], zero), pass.select(f[1], zero)])
}

/// Several eight-lane vectors issued side by side, split back into them.
trait SideBySide<S: Simd>: Simd {
    /// How many.
    const K: usize;
    /// The `k`-th, in lane order.
    fn part(v: V<Self>, k: usize) -> V<S>;
}

impl<S: Simd> SideBySide<S> for S {
    const K: usize = 1;
    #[inline(always)]
    fn part(v: V<Self>, _: usize) -> V<S> {
        v
    }
}

impl<S: Simd> SideBySide<S> for Two<S> {
    const K: usize = 2;
    #[inline(always)]
    fn part(v: V<Self>, k: usize) -> V<S> {
        Two::halves(v)[k]
    }
}

impl<S: Simd> SideBySide<S> for Two<Two<S>> {
    const K: usize = 4;
    #[inline(always)]
    fn part(v: V<Self>, k: usize) -> V<S> {
        Two::halves(Two::halves(v)[k / 2])[k % 2]
    }
}

/// Entry `i`'s candidates from `j` on, `W::K` vectors at a time while more than
/// `W::K − 1` vectors' worth remain in the run `..to`; returns where it stopped.
#[inline(always)]
fn side_by_side<S: Simd, W: SideBySide<S>>(
    params: &CorrectedSocial,
    s: &mut Sorted,
    i: usize,
    mut j: usize,
    to: usize,
    iota: V<W>,
    sum: &mut [V<S>; 2],
) -> usize {
    while j + (W::K - 1) * LANES < to && !one_wide() {
        if let Some([fx, fy]) = forces_at(params, s, i, j, to, iota) {
            for k in 0..W::K {
                apply(s, j + k * LANES, [W::part(fx, k), W::part(fy, k)], sum);
            }
        }
        j += W::K * LANES;
    }
    j
}

/// Eight forces on i from the candidates at `at..at + 8`: added to i's running sums,
/// subtracted from the candidates' accumulators (subtracting +0 leaves every value, −0
/// included, as it was).
#[inline(always)]
fn apply<S: Simd>(s: &mut Sorted, at: usize, f: [V<S>; 2], sum: &mut [V<S>; 2]) {
    sum[0] = sum[0] + f[0];
    sum[1] = sum[1] + f[1];
    (V::load(&s.fx, at) - f[0]).store(&mut s.fx, at);
    (V::load(&s.fy, at) - f[1]).store(&mut s.fy, at);
}

/// Squared lengths at or below this count as zero (their `1/√` would need a subnormal).
const TINY: Real = 1e-300;

/// One vector of pairs' geometry: the cheap half (no transcendental function).
#[derive(Clone, Copy)]
pub(crate) struct Geometry<S: Simd> {
    /// Lanes that pass every bound.
    pub(crate) pass: M<S>,
    pub(crate) tx: V<S>,
    pub(crate) ty: V<S>,
    pub(crate) b: V<S>,
    pub(crate) radial: V<S>,
    pub(crate) sin: V<S>,
    pub(crate) cos: V<S>,
}

/// Geometry and the bounds of [`CorrectedSocial`] for agents i at `(pi, vi)` and j at
/// `(pj, vj)`, lane by lane: the interaction direction t̂ = (λ(v_j − v_i) + ê)/|…| with
/// ê = (p_i − p_j)/|p_i − p_j|, B = γ|λ(v_j − v_i) + ê|, ℓ/B, and sin and cos of the angle from
/// ê to t̂. A lane passes when it is within the cut-off, its exponent's lower bound
/// `ℓ/B + (min(n, n′)·B·θ_min)²` stays within the limit, and t̂ exists. (A test without
/// square roots first would save nothing here: every lane computes them anyway.)
#[inline(always)]
pub(crate) fn geometry<S: Simd>(
    params: &CorrectedSocial,
    pi: [V<S>; 2],
    vi: [V<S>; 2],
    pj: [V<S>; 2],
    vj: [V<S>; 2],
) -> Geometry<S> {
    geometry_of(
        params,
        pi[0] - pj[0],
        pi[1] - pj[1],
        vj[0] - vi[0],
        vj[1] - vi[1],
    )
}

/// [`geometry`] from the pair's differences `p_i − p_j = (dx, dy)` and
/// `v_j − v_i = (ux, uy)`.
#[inline(always)]
pub(crate) fn geometry_of<S: Simd>(
    params: &CorrectedSocial,
    dx: V<S>,
    dy: V<S>,
    ux: V<S>,
    uy: V<S>,
) -> Geometry<S> {
    let s = V::<S>::splat;
    let zero = s(0.0);
    let lambda = s(params.lambda);
    let dist_sq = dx.mul_add(dx, dy * dy);
    let near = dist_sq.le(s(params.cutoff * params.cutoff));
    // Agents closer than 10⁻¹⁵⁰ m count as on one spot (ê = 0), below which 1/√ would
    // need a subnormal argument.
    let apart = dist_sq.gt(s(TINY));
    let inv = apart.select(dist_sq.rsqrt(), zero);
    let dist = dist_sq * inv;
    let (ex, ey) = (dx * inv, dy * inv);
    let wx = lambda.mul_add(ux, ex);
    let wy = lambda.mul_add(uy, ey);
    let length_sq = wx.mul_add(wx, wy * wy);
    let moving = length_sq.gt(s(TINY));
    let inv_length = length_sq.rsqrt();
    let length = length_sq * inv_length;
    let (tx, ty) = (wx * inv_length, wy * inv_length);
    let b = s(params.gamma) * length;
    let radial = dist * inv_length * s(1.0 / params.gamma);
    let sin = ex.mul_add(ty, -(ey * tx));
    let cos = ex.mul_add(tx, ey * ty);
    // |θ| ≥ |sin θ|, and past a right angle |θ| = π − asin|sin θ| ≥ π − (π/2)|sin θ|, which
    // drops separating pairs (θ near π).
    let theta_min = cos.lt(zero).select(
        s(std::f64::consts::PI) - s(std::f64::consts::FRAC_PI_2) * sin.abs(),
        sin.abs(),
    );
    let bound = s(params.n_min) * b * theta_min;
    let weak = bound.mul_add(bound, radial).le(s(params.max_exponent));
    Geometry {
        pass: if params.cutoff.is_finite() {
            near.and(moving).and(weak)
        } else {
            moving.and(weak)
        },
        tx,
        ty,
        b,
        radial,
        sin,
        cos,
    }
}

/// The expensive half: θ = atan2(sin, cos) (wrapped into (−π, π], so the force is rotation
/// invariant and antisymmetric), `K_v = exp(−ℓ/B − (n′Bθ)²)`, `K_a = −sign θ·exp(−ℓ/B − (nBθ)²)`
/// and the force on i, `factor·(K_v·t̂ + K_a·left(t̂))`, as (x, y).
#[inline(always)]
pub(crate) fn force<S: Simd>(
    params: &CorrectedSocial,
    sin: V<S>,
    cos: V<S>,
    radial: V<S>,
    b: V<S>,
    t: [V<S>; 2],
) -> [V<S>; 2] {
    let s = V::<S>::splat;
    let theta = sin.atan2(cos);
    let bt = b * theta;
    let nb = s(params.n_prime) * bt;
    let k_v = (-nb).mul_add(nb, -radial).exp_nonpositive();
    let nb = s(params.n) * bt;
    let k_a = -theta.signum0() * (-nb).mul_add(nb, -radial).exp_nonpositive();
    let factor = s(params.factor);
    [
        factor * k_v.mul_add(t[0], k_a * -t[1]),
        factor * k_v.mul_add(t[1], k_a * t[0]),
    ]
}

/// One pair's force on i (factor applied), or `None` when it is provably below ε: the same
/// arithmetic as the simulator's, so the same bits.
pub(crate) fn pair(
    params: &CorrectedSocial,
    pi: Vec2,
    vi: Vec2,
    pj: Vec2,
    vj: Vec2,
) -> Option<Vec2> {
    let s = |v: Vec2| [V::<Scalar>::splat(v.x), V::splat(v.y)];
    let g = geometry(params, s(pi), s(vi), s(pj), s(vj));
    if g.pass.bits() & 1 == 0 {
        return None;
    }
    let f = force(params, g.sin, g.cos, g.radial, g.b, [g.tx, g.ty]);
    Some(Vec2::new(f[0].first(), f[1].first()))
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::config::SocialTermConfig;
    use crate::forces::social::tests::crowd;
    use crate::forces::social::{PairSearch, social_corrected};

    #[test]
    fn every_instruction_set_gives_the_same_bits() {
        for (n, spread, cutoff) in [
            (3, 1.0, Real::INFINITY),
            (37, 4.0, Real::INFINITY),
            (300, 40.0, Real::INFINITY),
            (300, 40.0, 3.0),
        ] {
            let (p, v) = crowd(n, spread);
            let cfg = SocialTermConfig {
                cutoff_distance: cutoff,
                ..SocialTermConfig::default()
            };
            let params = CorrectedSocial::new(&cfg);
            // The runs of the simulator's own search, replayed on every level.
            let mut search = PairSearch::default();
            let mut want = vec![Vec2::ZERO; n];
            social_corrected(&params, &p, &v, &mut search, &mut want);
            let (mut sorted, runs) = search.runs_for_tests();
            for level in Level::available() {
                let mut got = vec![Vec2::ZERO; n];
                apply_runs_on(level, &params, &mut sorted, &runs, &mut got);
                for (g, w) in got.iter().zip(&want) {
                    assert_eq!(
                        (g.x.to_bits(), g.y.to_bits()),
                        (w.x.to_bits(), w.y.to_bits()),
                        "{level:?}, n {n}"
                    );
                }
            }
        }
    }

    #[test]
    fn prefiltered_cell_runs_give_the_bits_of_every_candidate() {
        use crate::config::NeighbourSearch;
        for (n, spread, speed, epsilon) in [
            (600, 40.0, 1.0, 1e-3),
            (600, 8.0, 0.1, 1e-3),
            (900, 20.0, 1.0, 1e-9),
            (300, 3.0, 2.0, 0.3),
            (7, 2.0, 1.0, 1e-3),
        ] {
            let (p, v) = crowd(n, spread);
            let v: Vec<Vec2> = v.iter().map(|v| *v * speed).collect();
            let cfg = SocialTermConfig {
                pair_force_epsilon: epsilon,
                search: NeighbourSearch::Cells,
                ..SocialTermConfig::default()
            };
            let params = CorrectedSocial::new(&cfg);
            let mut search = PairSearch::default();
            social_corrected(&params, &p, &v, &mut search, &mut vec![Vec2::ZERO; n]);
            let (mut sorted, runs) = search.runs_for_tests();
            assert!(sorted.packed);
            // Every candidate through the whole geometry, one vector at a time.
            let padded = sorted.px.len();
            sorted.fx = vec![0.0; padded];
            sorted.fy = vec![0.0; padded];
            body_packed::<Portable>(&params, &mut sorted, &runs);
            let want: Vec<(u64, u64)> = (0..n)
                .map(|k| (sorted.fx[k].to_bits(), sorted.fy[k].to_bits()))
                .collect();
            assert!(want.iter().any(|&(x, _)| x != 0), "n {n}: no force");
            for level in Level::available() {
                let mut got = vec![Vec2::ZERO; n];
                apply_runs_on(level, &params, &mut sorted, &runs, &mut got);
                for (k, &i) in sorted.index.iter().enumerate() {
                    let g = got[i as usize];
                    assert_eq!((g.x.to_bits(), g.y.to_bits()), want[k], "{level:?}, n {n}");
                }
            }
        }
    }

    /// The crowd settings' single precision: the same bits on every instruction set, and
    /// each agent's force that of double precision to rounding, but for pairs at the limit
    /// (kept by one precision, skipped by the other: each pushes about ε).
    #[test]
    fn single_precision_is_the_same_everywhere_and_near_double() {
        use crate::config::NeighbourSearch;
        let epsilon = 1e-3;
        for (n, spread, speed) in [(600, 40.0, 1.0), (900, 20.0, 0.3), (300, 3.0, 2.0)] {
            let (p, v) = crowd(n, spread);
            let v: Vec<Vec2> = v.iter().map(|v| *v * speed).collect();
            let double = SocialTermConfig {
                pair_force_epsilon: epsilon,
                search: NeighbourSearch::Cells,
                ..SocialTermConfig::default()
            };
            let single = SocialTermConfig {
                single_precision: true,
                ..double.clone()
            };
            let mut want = vec![Vec2::ZERO; n];
            let double = CorrectedSocial::new(&double);
            social_corrected(&double, &p, &v, &mut PairSearch::default(), &mut want);
            let params = CorrectedSocial::new(&single);
            let mut search = PairSearch::default();
            let mut first = vec![Vec2::ZERO; n];
            social_corrected(&params, &p, &v, &mut search, &mut first);
            let (mut sorted, runs) = search.runs_for_tests();
            for level in Level::available() {
                let mut got = vec![Vec2::ZERO; n];
                apply_runs_on(level, &params, &mut sorted, &runs, &mut got);
                for (g, f) in got.iter().zip(&first) {
                    assert_eq!(
                        (g.x.to_bits(), g.y.to_bits()),
                        (f.x.to_bits(), f.y.to_bits())
                    );
                }
            }
            let mut errors: Vec<Real> = first
                .iter()
                .zip(&want)
                .map(|(g, w)| (*g - *w).length())
                .collect();
            errors.sort_by(Real::total_cmp);
            let largest = want.iter().map(|w| w.length()).fold(0.0, Real::max);
            assert!(largest > 0.1, "n {n}: {largest}");
            // Most agents within rounding; the worst within a few pairs at the limit.
            assert!(
                errors[n * 9 / 10] <= 1e-6 * largest,
                "n {n}: {:?}",
                &errors[n * 9 / 10..]
            );
            assert!(errors[n - 1] <= 4.0 * epsilon, "n {n}: {}", errors[n - 1]);
        }
    }

    /// The crowd settings' pairs of a crowd of several chunks: the same bits on one, two
    /// and three threads and on every instruction set, and the forces of one loop over
    /// every run (no chunks) to rounding.
    #[test]
    fn chunks_give_the_same_bits_on_any_number_of_threads() {
        use crate::config::NeighbourSearch;
        let n = 3 * CHUNK + 100;
        let (p, v) = crowd(n, 60.0);
        let cfg = SocialTermConfig {
            pair_force_epsilon: 1e-3,
            search: NeighbourSearch::Cells,
            single_precision: true,
            ..SocialTermConfig::default()
        };
        let params = CorrectedSocial::new(&cfg);
        let on = |threads: usize| {
            let pool = rayon::ThreadPoolBuilder::new()
                .num_threads(threads)
                .build()
                .unwrap();
            let mut out = vec![Vec2::ZERO; n];
            let mut search = PairSearch::default();
            pool.install(|| social_corrected(&params, &p, &v, &mut search, &mut out));
            (out, search)
        };
        let (one, search) = on(1);
        let bits = |f: &[Vec2]| -> Vec<(u64, u64)> {
            f.iter().map(|f| (f.x.to_bits(), f.y.to_bits())).collect()
        };
        for threads in [2, 3] {
            let (out, other) = on(threads);
            assert_eq!(bits(&out), bits(&one), "{threads} threads");
            assert_eq!(other.candidates(), search.candidates());
        }
        let (mut sorted, runs) = search.runs_for_tests();
        assert!(
            runs.iter()
                .any(|r| r.to as usize - (r.i as usize / CHUNK) * CHUNK > CHUNK)
        );
        for level in Level::available() {
            let mut got = vec![Vec2::ZERO; n];
            apply_runs_on(level, &params, &mut sorted, &runs, &mut got);
            assert_eq!(bits(&got), bits(&one), "{level:?}");
        }
        // One loop over every run, without chunks.
        let padded = sorted.px.len();
        let mut sums = Sums {
            base: 0,
            f: vec![[0.0; 2]; padded],
        };
        single_on(Level::Portable, &params, &sorted, &runs, &mut sums);
        let largest = one.iter().map(|f| f.length()).fold(0.0, Real::max);
        assert!(largest > 0.1, "{largest}");
        for (k, &i) in sorted.index.iter().enumerate() {
            let unchunked = Vec2::new(sums.f[k][0], sums.f[k][1]);
            assert!((unchunked - one[i as usize]).length() <= 1e-12 * largest);
        }
    }

    #[test]
    fn four_vectors_side_by_side_change_no_bit() {
        let (p, v) = crowd(300, 6.0);
        let params = CorrectedSocial::new(&SocialTermConfig::default());
        let mut four = vec![Vec2::ZERO; p.len()];
        social_corrected(&params, &p, &v, &mut PairSearch::default(), &mut four);
        // Other tests running meanwhile take the one-wide loop too: by this test's claim,
        // with the same results.
        ONE_WIDE.store(true, std::sync::atomic::Ordering::Relaxed);
        let mut one = vec![Vec2::ZERO; p.len()];
        social_corrected(&params, &p, &v, &mut PairSearch::default(), &mut one);
        ONE_WIDE.store(false, std::sync::atomic::Ordering::Relaxed);
        assert!(four.iter().any(|f| f.length() > 0.0));
        for (a, b) in four.iter().zip(&one) {
            assert_eq!(
                (a.x.to_bits(), a.y.to_bits()),
                (b.x.to_bits(), b.y.to_bits())
            );
        }
    }

    #[test]
    fn one_pair_is_the_simulators_pair_bit_for_bit() {
        let params = CorrectedSocial::new(&SocialTermConfig::default());
        let (p, v) = crowd(40, 3.0);
        for k in 0..p.len() - 1 {
            let (pp, vv) = ([p[k], p[k + 1]], [v[k], v[k + 1]]);
            let mut out = [Vec2::ZERO; 2];
            social_corrected(&params, &pp, &vv, &mut PairSearch::default(), &mut out);
            let f = params
                .pair(pp[0], vv[0], pp[1], vv[1])
                .unwrap_or(Vec2::ZERO);
            assert_eq!(
                (f.x.to_bits(), f.y.to_bits()),
                (out[0].x.to_bits(), out[0].y.to_bits())
            );
            assert_eq!(out[0], -out[1]);
        }
    }
}
