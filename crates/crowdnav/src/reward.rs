//! The paper's reward, Eq. (1), term by term.

use serde::Serialize;

use crate::Real;
use crate::config::RewardConfig;

/// The five terms of one step's reward (their sum is the reward).
#[derive(Debug, Clone, Copy, Default, PartialEq, Serialize)]
pub struct RewardTerms {
    /// `C_prog · (d_goal(t−1) − d_goal(t))`.
    pub progress: Real,
    /// `C_goal · 1(d_goal(t) < d_coll)`.
    pub goal: Real,
    /// `−C_disc · Σ_i (d_disc − d_i) · 1(d_coll ≤ d_i ≤ d_disc)`.
    pub discomfort: Real,
    /// `−C_coll · Σ_i 1(d_i < d_coll)`.
    pub collision: Real,
    /// `−C_group · Σ_j 1(d^g_j < d_group)` (d_group = d_coll = 0.6 in Eq. (1)).
    pub group: Real,
}

impl RewardTerms {
    /// The reward: the sum of the terms.
    pub fn total(&self) -> Real {
        self.progress + self.goal + self.discomfort + self.collision + self.group
    }

    /// Computes the terms from the goal distances before and after the step, the robot's
    /// centre distance to each pedestrian and to each group's convex hull (after the step).
    pub fn compute(
        cfg: &RewardConfig,
        goal_dist_before: Real,
        goal_dist_after: Real,
        human_dists: impl Iterator<Item = Real>,
        group_dists: impl Iterator<Item = Real>,
    ) -> Self {
        let mut discomfort = 0.0;
        let mut collisions = 0usize;
        for d in human_dists {
            if d < cfg.d_coll {
                collisions += 1;
            } else if d <= cfg.d_disc {
                discomfort += cfg.d_disc - d;
            }
        }
        let intrusions = group_dists.filter(|d| *d < cfg.d_group).count();
        Self {
            progress: cfg.progress * (goal_dist_before - goal_dist_after),
            goal: if goal_dist_after < cfg.d_coll {
                cfg.goal
            } else {
                0.0
            },
            discomfort: -cfg.discomfort * discomfort,
            collision: -cfg.collision * collisions as Real,
            group: -cfg.group * intrusions as Real,
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn terms(before: Real, after: Real, humans: &[Real], groups: &[Real]) -> RewardTerms {
        RewardTerms::compute(
            &RewardConfig::default(),
            before,
            after,
            humans.iter().copied(),
            groups.iter().copied(),
        )
    }

    #[test]
    fn each_term_on_hand_built_values() {
        let t = terms(3.0, 2.75, &[], &[]);
        assert!((t.progress - 0.025).abs() < 1e-12);
        assert_eq!(
            (t.goal, t.discomfort, t.collision, t.group),
            (0.0, 0.0, 0.0, 0.0)
        );
        // Goal reached: distance below d_coll = 0.6.
        assert_eq!(terms(0.7, 0.55, &[], &[]).goal, 1.0);
        assert_eq!(terms(0.7, 0.6, &[], &[]).goal, 0.0);
        // Discomfort: 0.7 m and 0.8 m are inside [0.6, 0.8]; 0.9 is not; 0.5 is a collision.
        let t = terms(1.0, 1.0, &[0.7, 0.8, 0.9, 0.5], &[]);
        assert!((t.discomfort - (-0.5 * 0.1)).abs() < 1e-12, "{t:?}");
        assert_eq!(t.collision, -0.25);
        // Two of three groups within d_coll of the robot.
        let t = terms(1.0, 1.0, &[], &[0.0, 0.59, 0.61]);
        assert_eq!(t.group, -0.5);
        assert!((t.total() - t.group).abs() < 1e-15);
    }

    #[test]
    fn group_unaware_control() {
        let cfg = RewardConfig {
            group: 0.0,
            ..RewardConfig::default()
        };
        let t = RewardTerms::compute(&cfg, 1.0, 1.0, std::iter::empty(), [0.0].into_iter());
        assert_eq!(t.group, 0.0);
    }

    #[test]
    fn the_group_space_is_d_group_wide() {
        let cfg = RewardConfig {
            d_group: 0.3,
            ..RewardConfig::default()
        };
        let t = RewardTerms::compute(&cfg, 1.0, 1.0, std::iter::empty(), [0.29, 0.31].into_iter());
        assert_eq!(t.group, -0.25);
    }
}
