//! A square grid of cells over a box, 8-connected: what the scenario check's free-path test
//! and the built-in robots' guide walk over.

use crate::{Real, Vec2};

/// Cells of side `side` over a box whose lower-left corner is `lo`, row by row.
#[derive(Debug, Clone, Copy)]
pub(crate) struct Cells {
    pub(crate) lo: Vec2,
    pub(crate) side: Real,
    pub(crate) nx: usize,
    pub(crate) ny: usize,
}

/// The eight neighbours' offsets: the four sides, then the diagonals.
const AROUND: [(isize, isize); 8] = [
    (-1, 0),
    (1, 0),
    (0, -1),
    (0, 1),
    (-1, -1),
    (1, 1),
    (-1, 1),
    (1, -1),
];

impl Cells {
    /// The cells covering `[lo, hi]` (at least one each way).
    pub(crate) fn over(lo: Vec2, hi: Vec2, side: Real) -> Self {
        Self {
            lo,
            side,
            nx: ((hi.x - lo.x) / side).ceil().max(1.0) as usize,
            ny: ((hi.y - lo.y) / side).ceil().max(1.0) as usize,
        }
    }

    /// How many cells.
    pub(crate) fn len(&self) -> usize {
        self.nx * self.ny
    }

    /// Cell `c`'s centre.
    pub(crate) fn centre(&self, c: usize) -> Vec2 {
        self.lo + Vec2::new((c % self.nx) as Real + 0.5, (c / self.nx) as Real + 0.5) * self.side
    }

    /// The cell holding `p`, if it is inside.
    pub(crate) fn at(&self, p: Vec2) -> Option<usize> {
        let x = ((p.x - self.lo.x) / self.side).floor();
        let y = ((p.y - self.lo.y) / self.side).floor();
        (x >= 0.0 && y >= 0.0 && (x as usize) < self.nx && (y as usize) < self.ny)
            .then(|| y as usize * self.nx + x as usize)
    }

    /// The cell holding `p`, or the nearest one on the edge.
    pub(crate) fn at_clamped(&self, p: Vec2) -> usize {
        let x = (((p.x - self.lo.x) / self.side).floor().max(0.0) as usize).min(self.nx - 1);
        let y = (((p.y - self.lo.y) / self.side).floor().max(0.0) as usize).min(self.ny - 1);
        y * self.nx + x
    }

    /// Cell `(x, y)` offset by `(dx, dy)`, if it is inside.
    pub(crate) fn offset(&self, c: usize, dx: isize, dy: isize) -> Option<usize> {
        let (u, v) = ((c % self.nx) as isize + dx, (c / self.nx) as isize + dy);
        (u >= 0 && v >= 0 && u < self.nx as isize && v < self.ny as isize)
            .then(|| v as usize * self.nx + u as usize)
    }

    /// Cell `c`'s neighbours inside the grid, each with whether it is diagonal.
    pub(crate) fn neighbours(&self, c: usize) -> impl Iterator<Item = (usize, bool)> + '_ {
        AROUND
            .iter()
            .enumerate()
            .filter_map(move |(k, &(dx, dy))| self.offset(c, dx, dy).map(|n| (n, k >= 4)))
    }
}
