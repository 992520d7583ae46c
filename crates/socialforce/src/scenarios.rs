//! Ready-made scenes for benchmarks, demos and smoke tests.
//!
//! They are deterministic (no random numbers), so that a benchmark measures the same scene
//! on every machine and the PySocialForce comparison can be fed the very same input.

use crate::{Agent, Real, Segment, Vec2};

/// A scene: agents, groups and walls, ready for [`crate::Sim::new`].
#[derive(Debug, Clone, PartialEq)]
pub struct Scene {
    /// The agents.
    pub agents: Vec<Agent>,
    /// Index lists of the groups.
    pub groups: Vec<Vec<usize>>,
    /// Wall segments.
    pub obstacles: Vec<Segment>,
}

/// Circle crossing: `n_agents` agents evenly spaced on a circle, each heading for the
/// antipodal point, consecutive agents paired into groups of two.
///
/// The radius is 4 m (CrowdNav's circle) or larger, so that neighbours start at least 0.8 m
/// apart: `max(4, 0.8·n/(2π))`.
/// Initial speeds are spread over 1.0–1.3 m/s (a fixed low-discrepancy sequence), so that no
/// two agents have equal velocities.
/// With `walls`, four 10 m walls form a 10 m × 10 m box around the origin.
pub fn circle_crossing(n_agents: usize, walls: bool) -> Scene {
    let radius = (0.8 * n_agents as Real / std::f64::consts::TAU).max(4.0);
    let agents = (0..n_agents)
        .map(|i| {
            let angle = std::f64::consts::TAU * i as Real / n_agents as Real;
            let dir = Vec2::new(angle.cos(), angle.sin());
            // Golden-ratio sequence in [0, 1): well spread, never repeating.
            let jitter = (i as Real * 0.618_033_988_749_895).fract();
            let speed = 1.0 + 0.3 * jitter;
            Agent::new(radius * dir, -speed * dir, -radius * dir)
        })
        .collect();
    let groups = (0..n_agents / 2).map(|g| vec![2 * g, 2 * g + 1]).collect();
    let obstacles = if walls { box_walls(5.0) } else { Vec::new() };
    Scene {
        agents,
        groups,
        obstacles,
    }
}

/// The crowd density of [`crowd_room`], agents per m² of the room.
pub const CROWD_DENSITY: Real = 0.5;

/// A walled room of `n_agents` walking to one exit point: JuPedSim's benchmark scene
/// (`../shared/peers/time_jupedsim.py`, our copy `xtask/python/time_jupedsim.py`) made
/// deterministic. The room is the square `[0, side]²` with `side = max(20, √(n/0.5))`
/// (0.5 agents/m²), its four walls one segment each; the agents stand on a jittered grid
/// over `[1, side − 3] × [1, side − 1]` (at least 0.5 m apart), all heading for
/// `(side − 1.5, side/2)`. With `walking`, each starts at `speed` m/s towards it, else at
/// rest; every agent's preferred speed is `speed`. No groups.
pub fn crowd_room(n_agents: usize, walking: bool, speed: Real) -> Scene {
    let side = (n_agents as Real / CROWD_DENSITY).sqrt().max(20.0);
    let goal = Vec2::new(side - 1.5, side / 2.0);
    let (w, h) = (side - 4.0, side - 2.0);
    let cols = ((n_agents as Real * w / h).sqrt().ceil() as usize).max(1);
    let rows = n_agents.div_ceil(cols).max(1);
    let (dx, dy) = (w / cols as Real, h / rows as Real);
    let agents = (0..n_agents)
        .map(|i| {
            // Two golden-ratio sequences: jitter of up to ±20 % of a cell, never repeating.
            let jx = (i as Real * 0.618_033_988_749_895).fract() - 0.5;
            let jy = (i as Real * 0.754_877_666_246_693).fract() - 0.5;
            let p = Vec2::new(
                1.0 + dx * ((i % cols) as Real + 0.5 + 0.4 * jx),
                1.0 + dy * ((i / cols) as Real + 0.5 + 0.4 * jy),
            );
            let v = if walking {
                (goal - p).normalize_or_zero() * speed
            } else {
                Vec2::ZERO
            };
            Agent::new(p, v, goal).with_preferred_speed(speed)
        })
        .collect();
    let c = [
        Vec2::new(0.0, 0.0),
        Vec2::new(side, 0.0),
        Vec2::new(side, side),
        Vec2::new(0.0, side),
    ];
    Scene {
        agents,
        groups: Vec::new(),
        obstacles: (0..4).map(|k| Segment::new(c[k], c[(k + 1) % 4])).collect(),
    }
}

/// Four walls forming the square `[−half, half]²`.
pub fn box_walls(half: Real) -> Vec<Segment> {
    let c = [
        Vec2::new(-half, -half),
        Vec2::new(half, -half),
        Vec2::new(half, half),
        Vec2::new(-half, half),
    ];
    (0..4).map(|k| Segment::new(c[k], c[(k + 1) % 4])).collect()
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn circle_crossing_shape() {
        let scene = circle_crossing(10, true);
        assert_eq!(scene.agents.len(), 10);
        assert_eq!(
            scene.groups,
            vec![vec![0, 1], vec![2, 3], vec![4, 5], vec![6, 7], vec![8, 9]]
        );
        assert_eq!(scene.obstacles.len(), 4);
        for a in &scene.agents {
            assert!((a.position.length() - 4.0).abs() < 1e-12);
            assert!((a.position + a.goal).length() < 1e-12);
        }
        let room = crowd_room(10_000, true, 1.3);
        let side = room.obstacles[1].start.x;
        assert!((side - (10_000.0f64 / 0.5).sqrt()).abs() < 1e-9);
        let mut p: Vec<Vec2> = room.agents.iter().map(|a| a.position).collect();
        assert!(
            p.iter()
                .all(|p| p.x >= 1.0 && p.x <= side - 3.0 && p.y >= 1.0 && p.y <= side - 1.0)
        );
        p.sort_by(|a, b| a.x.total_cmp(&b.x));
        let mut closest = Real::INFINITY;
        for i in 0..p.len() {
            for q in p[i + 1..].iter().take_while(|q| q.x - p[i].x < 0.5) {
                closest = closest.min((*q - p[i]).length());
            }
        }
        assert!(closest >= 0.5, "{closest}");
        assert!(
            room.agents
                .iter()
                .all(|a| (a.velocity.length() - 1.3).abs() < 1e-12)
        );
        let big = circle_crossing(1000, false);
        let gap = (big.agents[0].position - big.agents[1].position).length();
        assert!(gap > 0.79, "{gap}");
    }
}
