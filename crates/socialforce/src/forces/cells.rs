//! The corrected social force's neighbour search for crowds: a cell list whose reach
//! follows the pair-force bound, so that it skips exactly what ε lets it skip.
//!
//! A pair's exponent is at least `ℓ/B` with `B = γ|λ(v_j − v_i) + ê| ≤ γ(λ|v_j − v_i| + 1)`,
//! so two agents farther apart than `γ(λ|Δv| + 1)·M` (M the exponent at which a pair falls
//! below ε, [`CorrectedSocial::max_exponent`]) cannot push each other by ε. Each cell keeps
//! the box of its agents' positions and the box of their velocities; a pair of cells is
//! skipped when the distance between their position boxes exceeds that reach for the
//! largest velocity difference their velocity boxes allow. What is left goes through the
//! same per-pair bound as every other search ([`crate::numerics::social_lanes::geometry`]),
//! so the pairs evaluated, and hence the forces up to summation order, are those of the
//! all-pairs sweep. Slow pedestrians (a jam, a queue, a flow walking one way) have short
//! reaches; two agents walking at each other keep their long one, as the model asks.
//!
//! The cost is linear in the number of agents at a given density and speed spread: a
//! counting sort into cells, one box test per pair of cells within the global reach, and
//! the pair kernel over contiguous runs of the sorted order (cells of one row are adjacent).

use crate::forces::social::CorrectedSocial;
use crate::numerics::lanes::{LANES, Simd, V};
use crate::numerics::social_lanes::Run;
use crate::numerics::{CHUNK, chunked, parallel};
use crate::{Real, Vec2};

/// The cells' side, in units of the reach of two agents at rest (`γ·M`): measured fastest
/// on the crowd room between 0.7 and 2 (docs/perf.md; 1.0 before the reach test, the
/// vector cell tests and single precision made candidates cheaper than cell tests).
const CELL_IN_REACHES: Real = 1.4;

/// At most this many cells per agent: a sparse scene gets larger cells, not more memory.
const MAX_CELLS_PER_AGENT: usize = 2;

/// Cells per side of a block: the search tests a block's box before its cells', so that a
/// far block (most of them when fast agents make the reach many cells long) costs one
/// test; a block's cells in one row are one vector ([`LANES`]), tested together.
const BLOCK: usize = LANES;

/// Reaches are widened by this factor so that rounding never skips a pair the per-pair
/// bound would keep.
const SLACK: Real = 1.0 + 1e-9;

/// The bounding boxes of one cell's agents: positions and velocities.
#[derive(Debug, Clone, Copy)]
struct CellBox {
    p_min: Vec2,
    p_max: Vec2,
    v_min: Vec2,
    v_max: Vec2,
}

impl CellBox {
    const EMPTY: CellBox = CellBox {
        p_min: Vec2::splat(Real::INFINITY),
        p_max: Vec2::splat(Real::NEG_INFINITY),
        v_min: Vec2::splat(Real::INFINITY),
        v_max: Vec2::splat(Real::NEG_INFINITY),
    };

    fn merge(&mut self, other: &CellBox) {
        self.p_min = self.p_min.min(other.p_min);
        self.p_max = self.p_max.max(other.p_max);
        self.v_min = self.v_min.min(other.v_min);
        self.v_max = self.v_max.max(other.v_max);
    }

    fn add(&mut self, p: Vec2, v: Vec2) {
        self.p_min = self.p_min.min(p);
        self.p_max = self.p_max.max(p);
        self.v_min = self.v_min.min(v);
        self.v_max = self.v_max.max(v);
    }

    /// Whether an agent of `self` and one of `other`, `gap_sq` apart at least, may push
    /// each other by ε: whether the gap is within `γ(λ·|Δv|max + 1)·M`, |Δv|max from the
    /// velocity boxes. `|Δv|max` lies between the larger of its two components and their
    /// sum; the square root is taken only when the gap is within the reach of the sum (far
    /// cells, most of them when the agents walk fast, fail the first test).
    #[inline]
    fn within_reach(&self, other: &CellBox, gap_sq: Real, params: &CorrectedSocial) -> bool {
        let spread = |lo_a: Real, hi_a: Real, lo_b: Real, hi_b: Real| {
            (hi_a - lo_b).abs().max((hi_b - lo_a).abs())
        };
        let ux = spread(self.v_min.x, self.v_max.x, other.v_min.x, other.v_max.x);
        let uy = spread(self.v_min.y, self.v_max.y, other.v_min.y, other.v_max.y);
        let c = params.gamma * params.max_exponent * SLACK;
        let reach = |du: Real| {
            let r = c * (params.lambda * du + 1.0);
            r * r
        };
        gap_sq <= reach(ux + uy) && gap_sq <= reach((ux * ux + uy * uy).sqrt())
    }

    /// The squared distance between the two position boxes.
    #[inline]
    fn gap_sq(&self, other: &CellBox) -> Real {
        let gap = |lo_a: Real, hi_a: Real, lo_b: Real, hi_b: Real| {
            (lo_b - hi_a).max(lo_a - hi_b).max(0.0)
        };
        let dx = gap(self.p_min.x, self.p_max.x, other.p_min.x, other.p_max.x);
        let dy = gap(self.p_min.y, self.p_max.y, other.p_min.y, other.p_max.y);
        dx * dx + dy * dy
    }
}

/// Scratch space of the cell search, kept between steps.
#[derive(Debug, Clone, Default)]
pub(crate) struct CellSearch {
    /// Each agent's cell.
    cell_of: Vec<u32>,
    /// Where each cell's agents start in the sorted order (one more entry than cells).
    starts: Vec<u32>,
    boxes: Vec<CellBox>,
    /// The boxes of blocks of `BLOCK × BLOCK` cells (by block row, then block column).
    block_boxes: Vec<CellBox>,
    /// The cells' boxes by coordinate (`p_min.x`, `p_min.y`, `p_max.x`, `p_max.y`, then the
    /// same of `v`), padded by a vector of empty cells; an empty cell's velocity box is the
    /// point 0 (so that its reach is finite and its infinite gap fails it).
    soa: [Vec<Real>; 8],
    /// The next free place of each cell while sorting.
    next: Vec<u32>,
    /// The bands of rows searched apart (scratch of [`crate::numerics::social_lanes::cell_runs_all`]).
    pub(crate) bands: Vec<Band>,
    /// Agents in cell order (by row, then column, then index).
    pub(crate) order: Vec<usize>,
}

impl CellSearch {
    /// Sorts the agents into cells (into [`CellSearch::order`]) and appends to `runs`, for
    /// each agent's position k in that order, the runs of later entries it may interact
    /// with. Needs a finite `max_exponent`.
    pub(crate) fn runs(
        &mut self,
        params: &CorrectedSocial,
        positions: &[Vec2],
        velocities: &[Vec2],
        runs: &mut Vec<Run>,
    ) {
        let n = positions.len();
        if n == 0 {
            return;
        }
        let (lo, hi, max_speed_sq) = bounds(positions, velocities);
        let max_speed = max_speed_sq.sqrt();
        let extent = hi - lo;
        let mut side = (params.gamma * params.max_exponent * CELL_IN_REACHES).max(1e-3);
        let cells_for = |side: Real| {
            ((extent.x / side) as usize + 1).saturating_mul((extent.y / side) as usize + 1)
        };
        while cells_for(side) > MAX_CELLS_PER_AGENT * n + 16 {
            side *= 2.0;
        }
        let cols = (extent.x / side) as usize + 1;
        let rows = (extent.y / side) as usize + 1;
        let cell = |p: Vec2| {
            let cx = (((p.x - lo.x) / side) as usize).min(cols - 1);
            let cy = (((p.y - lo.y) / side) as usize).min(rows - 1);
            cy * cols + cx
        };
        self.counting_sort(positions, velocities, rows * cols, cell);
        let block_cols = cols.div_ceil(BLOCK);
        self.block_boxes.clear();
        self.block_boxes
            .resize(rows.div_ceil(BLOCK) * block_cols, CellBox::EMPTY);
        for (c, b) in self.boxes.iter().enumerate() {
            let (cy, cx) = (c / cols, c % cols);
            self.block_boxes[(cy / BLOCK) * block_cols + cx / BLOCK].merge(b);
        }
        let reach = params.interaction_range(max_speed) * SLACK;
        let grid = Grid {
            rows,
            cols,
            k: ((reach / side).ceil() as usize).min(cols.max(rows)),
        };
        for column in &mut self.soa {
            column.clear();
        }
        for (c, b) in self.boxes.iter().enumerate() {
            let empty = self.starts[c] == self.starts[c + 1];
            let v = |x: Real| if empty { 0.0 } else { x };
            let values = [
                b.p_min.x,
                b.p_min.y,
                b.p_max.x,
                b.p_max.y,
                v(b.v_min.x),
                v(b.v_min.y),
                v(b.v_max.x),
                v(b.v_max.y),
            ];
            for (column, x) in self.soa.iter_mut().zip(values) {
                column.push(x);
            }
        }
        for (k, column) in self.soa.iter_mut().enumerate() {
            let pad = if k < 2 {
                Real::INFINITY
            } else if k < 4 {
                Real::NEG_INFINITY
            } else {
                0.0
            };
            column.resize(column.len() + LANES, pad);
        }
        crate::numerics::social_lanes::cell_runs_all(self, params, grid, runs);
    }

    /// The runs of every cell of rows `rows` ([`CellSearch::cell_runs`]), appended to
    /// `band.runs`, on instruction set `S` (inside a function compiled for it).
    #[inline(always)]
    pub(crate) fn band_runs<S: Simd>(
        &self,
        params: &CorrectedSocial,
        grid: Grid,
        rows: std::ops::Range<usize>,
        band: &mut Band,
    ) {
        for cy in rows {
            for cx in 0..grid.cols {
                self.cell_runs::<S>(params, (cy, cx), grid, &mut band.row_runs, &mut band.runs);
            }
        }
    }

    /// Which of the `LANES` cells from `base` (one row) are within reach of `own`'s box,
    /// lane k's bit for cell `base + k`: [`CellBox::within_reach`]'s test of each, the same
    /// arithmetic lane by lane (so the same answers).
    #[inline(always)]
    fn kept_lanes<S: Simd>(&self, own: &CellBox, base: usize, params: &CorrectedSocial) -> u32 {
        // Helper functions, not closures: a closure's body would not be compiled for the
        // caller's instruction set and would call each intrinsic out of line.
        #[inline(always)]
        fn gap<S: Simd>(lo_a: Real, hi_a: Real, lo_b: V<S>, hi_b: V<S>) -> V<S> {
            let sp = V::<S>::splat;
            (lo_b - sp(hi_a)).max(sp(lo_a) - hi_b).max(sp(0.0))
        }
        #[inline(always)]
        fn spread<S: Simd>(lo_a: Real, hi_a: Real, lo_b: V<S>, hi_b: V<S>) -> V<S> {
            let sp = V::<S>::splat;
            (sp(hi_a) - lo_b).abs().max((hi_b - sp(lo_a)).abs())
        }
        let sp = V::<S>::splat;
        let soa = &self.soa;
        let dx = gap::<S>(
            own.p_min.x,
            own.p_max.x,
            V::<S>::load(&soa[0], base),
            V::<S>::load(&soa[2], base),
        );
        let dy = gap::<S>(
            own.p_min.y,
            own.p_max.y,
            V::<S>::load(&soa[1], base),
            V::<S>::load(&soa[3], base),
        );
        let gap_sq = dx * dx + dy * dy;
        let ux = spread::<S>(
            own.v_min.x,
            own.v_max.x,
            V::<S>::load(&soa[4], base),
            V::<S>::load(&soa[6], base),
        );
        let uy = spread::<S>(
            own.v_min.y,
            own.v_max.y,
            V::<S>::load(&soa[5], base),
            V::<S>::load(&soa[7], base),
        );
        let c = params.gamma * params.max_exponent * SLACK;
        let r = sp(c) * (sp(params.lambda) * (ux * ux + uy * uy).sqrt() + sp(1.0));
        gap_sq.le(r * r).bits()
    }

    /// Counting sort of the agents into `n_cells` cells (stable: by index within a cell),
    /// and each cell's boxes.
    fn counting_sort(
        &mut self,
        positions: &[Vec2],
        velocities: &[Vec2],
        n_cells: usize,
        cell: impl Fn(Vec2) -> usize + Sync,
    ) {
        self.cell_of.clear();
        self.cell_of.resize(positions.len(), 0);
        chunked(&mut self.cell_of, |first, cells| {
            for (c, p) in cells.iter_mut().zip(&positions[first..]) {
                *c = cell(*p) as u32;
            }
        });
        self.starts.clear();
        self.starts.resize(n_cells + 1, 0);
        self.boxes.clear();
        self.boxes.resize(n_cells, CellBox::EMPTY);
        for (i, &c) in self.cell_of.iter().enumerate() {
            self.starts[c as usize + 1] += 1;
            self.boxes[c as usize].add(positions[i], velocities[i]);
        }
        for c in 0..n_cells {
            self.starts[c + 1] += self.starts[c];
        }
        self.next.clear();
        self.next.extend_from_slice(&self.starts[..n_cells]);
        self.order.clear();
        self.order.resize(positions.len(), 0);
        for (i, &c) in self.cell_of.iter().enumerate() {
            let at = &mut self.next[c as usize];
            self.order[*at as usize] = i;
            *at += 1;
        }
    }

    /// The runs of every agent of cell `(cy, cx)`: the rest of its own cell and the `k`
    /// cells to its right in its row, then each of the next `k` rows (`k` cells either
    /// side). A cell is kept when its box is within reach of the own cell's box; a row's
    /// run goes from its first to its last kept cell, the same for every agent of the
    /// cell. (Trimming each agent's runs by its own distance to the kept cells' boxes
    /// saved candidates but cost more than they did: 3.1 against 2.4 ms at 10,000 agents,
    /// `docs/perf.md`.)
    #[inline(always)]
    fn cell_runs<S: Simd>(
        &self,
        params: &CorrectedSocial,
        (cy, cx): (usize, usize),
        Grid { rows, cols, k }: Grid,
        row_runs: &mut Vec<(u32, u32)>,
        runs: &mut Vec<Run>,
    ) {
        let a = cy * cols + cx;
        let (first, end) = (self.starts[a] as usize, self.starts[a + 1] as usize);
        if first == end {
            return;
        }
        let own = &self.boxes[a];
        row_runs.clear();
        let (left, right) = (cx.saturating_sub(k), (cx + k).min(cols - 1));
        let block_cols = cols.div_ceil(BLOCK);
        let own_row = std::iter::once((cy, cx + 1));
        let later_rows = (cy + 1..=(cy + k).min(rows - 1)).map(|row| (row, left));
        // The end of the own cell's row run (the own cell at least).
        let mut own_to = end as u32;
        for (r, (row, from)) in own_row.chain(later_rows).enumerate() {
            if from > right {
                continue;
            }
            // The first and last kept cell, without branches: empty cells (whose boxes are
            // empty, so infinitely far) and cells out of reach are not kept. A block out of
            // reach has every cell out of reach (its box holds theirs, so its gap is no
            // longer and its velocity spread no narrower): one test for its cells.
            let (mut first_kept, mut last_kept) = (usize::MAX, 0);
            if right - from < LANES {
                // A short row (the common case, a reach of a cell or so): one vector of
                // cells from `from`, without the blocks' tests (which keep the same cells).
                let base = row * cols + from;
                let span = (1u32 << (right - from + 1)) - 1;
                let kept = self.kept_lanes::<S>(own, base, params) & span;
                if kept != 0 {
                    first_kept = base + kept.trailing_zeros() as usize;
                    last_kept = base + 31 - kept.leading_zeros() as usize;
                }
            } else {
                for b in from / BLOCK..=right / BLOCK {
                    let block = &self.block_boxes[(row / BLOCK) * block_cols + b];
                    if !own.within_reach(block, own.gap_sq(block), params) {
                        continue;
                    }
                    // The block's cells of this row within from..=right, as lanes.
                    let base = row * cols + b * BLOCK;
                    let lo = from.max(b * BLOCK) - b * BLOCK;
                    let hi = right.min(b * BLOCK + BLOCK - 1) - b * BLOCK;
                    let span = ((1u32 << (hi + 1)) - 1) & !((1u32 << lo) - 1);
                    let kept = self.kept_lanes::<S>(own, base, params) & span;
                    if kept != 0 {
                        first_kept = first_kept.min(base + kept.trailing_zeros() as usize);
                        last_kept = base + 31 - kept.leading_zeros() as usize;
                    }
                }
            }
            if first_kept == usize::MAX {
                continue;
            }
            let span = (self.starts[first_kept], self.starts[last_kept + 1]);
            if r == 0 {
                own_to = span.1;
            } else {
                row_runs.push(span);
            }
        }
        for at in first..end {
            let at = at as u32;
            if at + 1 < own_to {
                runs.push(Run {
                    i: at,
                    from: at + 1,
                    to: own_to,
                });
            }
            for &(from, to) in row_runs.iter() {
                runs.push(Run { i: at, from, to });
            }
        }
    }
}

/// The box of the positions and the largest squared speed, by chunks of [`CHUNK`] agents
/// on rayon's pool for a crowd (minima and maxima are the same in any order).
fn bounds(positions: &[Vec2], velocities: &[Vec2]) -> (Vec2, Vec2, Real) {
    use rayon::prelude::*;
    let empty = (
        Vec2::splat(Real::INFINITY),
        Vec2::splat(Real::NEG_INFINITY),
        0.0,
    );
    let of = |(ps, vs): (&[Vec2], &[Vec2])| {
        let (lo, hi) = ps
            .iter()
            .fold((empty.0, empty.1), |(lo, hi), p| (lo.min(*p), hi.max(*p)));
        let speed_sq = vs.iter().map(|v| v.length_squared()).fold(0.0, Real::max);
        (lo, hi, speed_sq)
    };
    let merge =
        |a: (Vec2, Vec2, Real), b: (Vec2, Vec2, Real)| (a.0.min(b.0), a.1.max(b.1), a.2.max(b.2));
    if parallel(positions.len()) {
        positions
            .par_chunks(CHUNK)
            .zip(velocities.par_chunks(CHUNK))
            .map(of)
            .reduce(|| empty, merge)
    } else {
        of((positions, velocities))
    }
}

/// The runs of a band of rows of cells, and its scratch.
#[derive(Debug, Clone, Default)]
pub(crate) struct Band {
    pub(crate) runs: Vec<Run>,
    /// The current cell's runs in later rows (scratch of [`CellSearch::cell_runs`]).
    row_runs: Vec<(u32, u32)>,
}

/// The cells' rows and columns, and how many cells away a partner may be.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Grid {
    pub(crate) rows: usize,
    cols: usize,
    k: usize,
}
