//! A way round the walls for the built-in robots: the shortest-path distance to the robot's
//! goal over the free cells of the scene (Dijkstra on a 0.1 m grid, 8-connected, cells at
//! least the robot's radius + 0.1 m from every wall), and from it the direction to walk:
//! straight at the goal when nothing blocks the way, else at a point up to 2 m along the
//! shortest path that the robot can reach without touching a wall. ORCA and the
//! social-force robot take it as their preferred direction (`docs/scenarios.md`).

use std::cmp::Reverse;
use std::collections::BinaryHeap;

use crate::cells::Cells;
use crate::walls::Walls;
use crate::{Real, Vec2};

/// Cell side (m).
const CELL: Real = 0.1;
/// Clearance beyond the robot's radius that the path keeps from walls (m).
const MARGIN: Real = 0.1;
/// How far along the path the robot aims (cells).
const LOOKAHEAD: usize = 20;
/// Most cells of a guide; a larger scene gets none (its robots go straight at the goal).
const MAX_CELLS: usize = 2_000_000;

/// The distance field of one episode's goal.
#[derive(Debug, Clone)]
pub struct Guide {
    cells: Cells,
    /// Path length to the goal per cell (m; infinite: blocked or unreachable).
    dist: Vec<f32>,
    goal: Vec2,
    radius: Real,
}

impl Guide {
    /// The field over the box `[lo, hi]` for a robot of `radius` going to `goal`; `None`
    /// when the box is too large or the goal's cell is inside a wall's margin.
    pub fn new(walls: &Walls, lo: Vec2, hi: Vec2, goal: Vec2, radius: Real) -> Option<Self> {
        if !(lo.is_finite() && hi.is_finite()) {
            return None;
        }
        let cells = Cells::over(lo, hi, CELL);
        if cells.nx.saturating_mul(cells.ny) > MAX_CELLS {
            return None;
        }
        let mut sc = Vec::new();
        let need = radius + MARGIN;
        let free: Vec<bool> = (0..cells.len())
            .map(|c| walls.clearance(cells.centre(c), need, &mut sc) >= need)
            .collect();
        let mut guide = Self {
            cells,
            dist: vec![f32::INFINITY; cells.len()],
            goal,
            radius,
        };
        let start = guide.nearest_free(goal, &free)?;
        let mut heap = BinaryHeap::new();
        guide.dist[start] = 0.0;
        heap.push(Reverse((0u32, start)));
        // Integer millimetres as the key: a total order, so the field is the same on every
        // machine.
        while let Some(Reverse((d, c))) = heap.pop() {
            if (d as f32 / 1000.0) > guide.dist[c] {
                continue;
            }
            let around: Vec<(usize, f32)> = guide.neighbours(c).collect();
            for (n, step) in around {
                let nd = guide.dist[c] + step;
                if free[n] && nd < guide.dist[n] {
                    guide.dist[n] = nd;
                    heap.push(Reverse(((nd * 1000.0) as u32, n)));
                }
            }
        }
        Some(guide)
    }

    fn centre(&self, c: usize) -> Vec2 {
        self.cells.centre(c)
    }

    /// Cell `c`'s neighbours with the step to each in m (f32, as the field).
    fn neighbours(&self, c: usize) -> impl Iterator<Item = (usize, f32)> + '_ {
        const D: f32 = std::f32::consts::SQRT_2 * CELL as f32;
        self.cells
            .neighbours(c)
            .map(|(n, diagonal)| (n, if diagonal { D } else { CELL as f32 }))
    }

    /// The free cell nearest to `p` within 0.5 m (its own, if free).
    fn nearest_free(&self, p: Vec2, free: &[bool]) -> Option<usize> {
        let c = self.cells.at(p)?;
        if free[c] {
            return Some(c);
        }
        self.best_around(c, |n| {
            if free[n] {
                (self.centre(n) - p).length()
            } else {
                Real::INFINITY
            }
        })
    }

    /// The cell within five of `c` (each way) with the lowest finite `score`, the first
    /// found on ties (rows from the bottom, cells from the left).
    fn best_around(&self, c: usize, score: impl Fn(usize) -> Real) -> Option<usize> {
        let mut best: Option<(Real, usize)> = None;
        for dy in -5..=5isize {
            for dx in -5..=5isize {
                let Some(n) = self.cells.offset(c, dx, dy) else {
                    continue;
                };
                let d = score(n);
                if d.is_finite() && best.is_none_or(|(b, _)| d < b) {
                    best = Some((d, n));
                }
            }
        }
        best.map(|(_, n)| n)
    }

    /// Which way to walk from `p`: at the goal when the robot's disc can get there without
    /// touching a wall, else at the farthest point it can reach in a straight line among the
    /// next [`LOOKAHEAD`] cells of the shortest path; `None` where the field does not reach.
    pub fn direction(&self, walls: &Walls, p: Vec2) -> Option<Vec2> {
        let mut sc = Vec::new();
        if walls
            .swept_hit(p, self.goal, self.radius, &mut sc)
            .is_none()
        {
            return Some((self.goal - p).normalize_or_zero());
        }
        // Start from the reachable cell nearest p (the robot may stand inside the margin).
        let mut c = self.cells.at(p)?;
        if !self.dist[c].is_finite() {
            // The path length in f32, as the field holds it (widened exactly for comparing).
            c = self.best_around(c, |n| {
                (self.dist[n] + (self.centre(n) - p).length() as f32) as Real
            })?;
        }
        let mut path = vec![c];
        for _ in 0..LOOKAHEAD {
            let here = *path.last().expect("one cell");
            let next = self.neighbours(here).min_by(|a, b| {
                self.dist[a.0]
                    .total_cmp(&self.dist[b.0])
                    .then(a.0.cmp(&b.0))
            })?;
            if self.dist[next.0] >= self.dist[here] {
                break;
            }
            path.push(next.0);
        }
        let target = path
            .iter()
            .rev()
            .map(|&c| self.centre(c))
            .find(|q| walls.swept_hit(p, *q, self.radius, &mut sc).is_none());
        let d = match target {
            Some(q) => q - p,
            // Too close to a wall to see the path: step away from the wall first.
            None => match walls.nearest_point(p, self.radius + 2.0 * MARGIN, &mut sc) {
                Some(q) => p - q,
                None => self.centre(path[0]) - p,
            },
        };
        Some(if d.length() > 1e-9 {
            d.normalize()
        } else {
            (self.goal - p).normalize_or_zero()
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::WallConfig;

    #[test]
    fn goes_round_a_wall_and_straight_in_the_open() {
        // A wall across the way with a gap on the right.
        let walls = Walls::new(&[WallConfig {
            points: vec![[-5.0, 0.0], [1.0, 0.0]],
            closed: false,
        }]);
        let goal = Vec2::new(0.0, 3.0);
        let g = Guide::new(
            &walls,
            Vec2::new(-5.0, -5.0),
            Vec2::new(5.0, 5.0),
            goal,
            0.3,
        )
        .unwrap();
        let d = g.direction(&walls, Vec2::new(0.0, -3.0)).unwrap();
        assert!(d.x > 0.3, "heads for the gap: {d:?}");
        let open = g.direction(&walls, Vec2::new(0.0, 1.0)).unwrap();
        assert!((open - Vec2::new(0.0, 1.0)).length() < 1e-9);
        // Walking the field reaches the goal without touching the wall.
        let mut p = Vec2::new(0.0, -3.0);
        let mut sc = Vec::new();
        for _ in 0..200 {
            let step = g.direction(&walls, p).unwrap() * 0.1;
            assert!(
                walls.swept_hit(p, p + step, 0.3, &mut sc).is_none(),
                "{p:?} {step:?}"
            );
            p += step;
            if (p - goal).length() < 0.2 {
                return;
            }
        }
        panic!("did not arrive: {p:?}");
    }
}
