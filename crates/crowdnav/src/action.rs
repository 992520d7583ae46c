//! The robot's actions: the 81 discrete holonomic velocities of the paper (stop, plus 16
//! headings × 5 speeds) and continuous velocities clipped to the preferred speed.

use crate::config::{ActionConfig, SpeedSpacing};
use crate::{Error, Real, Result, Vec2};

/// An action the environment accepts.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Action {
    /// Index into the [`ActionSpace`].
    Discrete(usize),
    /// A velocity in m/s in the world frame, clipped to the robot's preferred speed.
    Velocity(Vec2),
}

/// The discrete action space. Index 0 is stop; index `1 + heading·n_speeds + speed` is
/// speed `speed` along heading `2π·heading/n_headings` (CrowdNav's layout).
#[derive(Debug, Clone, PartialEq)]
pub struct ActionSpace {
    velocities: Vec<Vec2>,
    speeds: Vec<Real>,
}

impl ActionSpace {
    /// Builds the space for a robot of preferred speed `v_pref` (m/s).
    pub fn new(cfg: &ActionConfig, v_pref: Real) -> Self {
        let n = cfg.speed_samples;
        let speeds: Vec<Real> = (0..n)
            .map(|i| match cfg.spacing {
                SpeedSpacing::Linear if n == 1 => v_pref,
                SpeedSpacing::Linear => {
                    let lo = cfg.min_speed.min(v_pref);
                    lo + (v_pref - lo) * i as Real / (n - 1) as Real
                }
                SpeedSpacing::Exponential => {
                    (((i + 1) as Real / n as Real).exp() - 1.0) / (std::f64::consts::E - 1.0)
                        * v_pref
                }
            })
            .collect();
        let mut velocities = vec![Vec2::ZERO];
        for k in 0..cfg.rotation_samples {
            let angle = std::f64::consts::TAU * k as Real / cfg.rotation_samples as Real;
            let dir = Vec2::new(angle.cos(), angle.sin());
            velocities.extend(speeds.iter().map(|s| *s * dir));
        }
        Self { velocities, speeds }
    }

    /// Number of actions (81 by default).
    pub fn len(&self) -> usize {
        self.velocities.len()
    }

    /// Never empty (stop is always there); for clippy's `len_without_is_empty`.
    pub fn is_empty(&self) -> bool {
        false
    }

    /// The speeds, slowest first (m/s).
    pub fn speeds(&self) -> &[Real] {
        &self.speeds
    }

    /// The velocity of action `index`, or an error naming the index.
    pub fn velocity(&self, index: usize) -> Result<Vec2> {
        self.velocities
            .get(index)
            .copied()
            .ok_or(Error::ActionOutOfRange {
                index,
                n_actions: self.len(),
            })
    }

    /// The index of the discrete action nearest to velocity `v`.
    pub fn nearest(&self, v: Vec2) -> usize {
        let mut best = (0, Real::INFINITY);
        for (i, a) in self.velocities.iter().enumerate() {
            let d = (*a - v).length_squared();
            if d < best.1 {
                best = (i, d);
            }
        }
        best.0
    }
}

/// Clips a velocity to length `max_speed`; `None` for a non-finite velocity.
pub fn clip_velocity(v: Vec2, max_speed: Real) -> Option<Vec2> {
    if !v.is_finite() {
        return None;
    }
    let speed = v.length();
    Some(if speed > max_speed {
        v * (max_speed / speed)
    } else {
        v
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn paper_layout_81_actions_linear_speeds() {
        let space = ActionSpace::new(&ActionConfig::default(), 1.0);
        assert_eq!(space.len(), 81);
        let want = [0.2, 0.4, 0.6, 0.8, 1.0];
        for (s, w) in space.speeds().iter().zip(want) {
            assert!((s - w).abs() < 1e-12);
        }
        assert_eq!(space.velocity(0).unwrap(), Vec2::ZERO);
        // Heading 4 of 16 is π/2 (straight up); its fastest speed is index 1 + 4·5 + 4 = 25.
        let v = space.velocity(25).unwrap();
        assert!((v - Vec2::new(0.0, 1.0)).length() < 1e-12);
        assert!(matches!(
            space.velocity(81),
            Err(Error::ActionOutOfRange {
                index: 81,
                n_actions: 81
            })
        ));
        assert_eq!(space.nearest(Vec2::new(0.0, 0.95)), 25);
    }

    #[test]
    fn crowdnav_exponential_speeds() {
        let cfg = ActionConfig {
            spacing: SpeedSpacing::Exponential,
            ..ActionConfig::default()
        };
        let space = ActionSpace::new(&cfg, 1.0);
        let want = [0.1289, 0.2862, 0.4785, 0.7132, 1.0];
        for (s, w) in space.speeds().iter().zip(want) {
            assert!((s - w).abs() < 1e-4, "{s} vs {w}");
        }
    }

    #[test]
    fn clipping() {
        let v = clip_velocity(Vec2::new(3.0, 4.0), 1.0).unwrap();
        assert!((v - Vec2::new(0.6, 0.8)).length() < 1e-15, "{v:?}");
        assert_eq!(
            clip_velocity(Vec2::new(0.3, 0.4), 1.0),
            Some(Vec2::new(0.3, 0.4))
        );
        assert_eq!(clip_velocity(Vec2::new(Real::NAN, 0.0), 1.0), None);
    }
}
