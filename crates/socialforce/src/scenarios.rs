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
        let big = circle_crossing(1000, false);
        let gap = (big.agents[0].position - big.agents[1].position).length();
        assert!(gap > 0.79, "{gap}");
    }
}
