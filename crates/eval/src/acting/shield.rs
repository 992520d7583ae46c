//! A safety layer over any policy (`learned=PATH+shield`): before acting, the pedestrians
//! are predicted at constant velocity for a horizon and the policy's most preferred action
//! whose swept disc stays clear of them (and of the walls) is taken; when none is clear, the
//! one that keeps the largest clearance.
//!
//! "Most preferred": the policy's own action first, then the discrete actions by its logits
//! (actor-critic) or action values (SARL's lookahead), highest first; for a policy without
//! either (a velocity policy, a built-in robot), by the distance of their velocity to the
//! policy's. An action the policy takes and the shield finds clear is taken unchanged, so a
//! shielded policy acts as the bare one wherever nothing is predicted to come close.

use crowd_geom::closest_approach_discs;
use crowdnav::{Action, Env, Vec2, clip_velocity};

use super::{Outputs, Policy};

/// The shield's parameters (`docs/deploy.md`, "A safety layer").
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ShieldConfig {
    /// Seconds the people are predicted ahead at constant velocity (default 0.5 s).
    pub horizon: f64,
    /// Extra gap (m) an action must keep from every person, beyond the two radii (default
    /// 0.05 m).
    pub margin: f64,
}

/// The defaults were chosen on the validation scenes (seed 1000) by
/// `docs/analysis/shield_tune.py`'s rule over horizons 0.5–2 s and margins 0–0.2 m
/// (`docs/results.md`, "A safety layer").
impl Default for ShieldConfig {
    fn default() -> Self {
        Self {
            horizon: 0.5,
            margin: 0.05,
        }
    }
}

impl ShieldConfig {
    /// Checks the ranges.
    pub fn validate(&self) -> std::result::Result<(), String> {
        if !(self.horizon > 0.0 && self.horizon.is_finite()) {
            return Err(format!(
                "shield horizon = {}: must be a positive number of seconds",
                self.horizon
            ));
        }
        if !(self.margin >= 0.0 && self.margin.is_finite()) {
            return Err(format!(
                "shield margin = {}: must be a distance >= 0",
                self.margin
            ));
        }
        Ok(())
    }

    /// The smallest gap (m) between the robot's disc moving at `v` and every present
    /// pedestrian's at its velocity, over the horizon, minus the margin; `-∞` when the robot
    /// would cross a wall.
    pub fn clearance(&self, env: &Env, v: Vec2, scratch: &mut Vec<u32>) -> f64 {
        let robot = env.robot();
        let n = env.config().humans.n_humans;
        let (p, vel) = (&env.sim().positions()[..n], &env.sim().velocities()[..n]);
        let r_h = env.config().humans.radius;
        let mut gap = f64::INFINITY;
        for i in env.present() {
            let d = closest_approach_discs(
                robot.position,
                v,
                robot.radius,
                p[i],
                vel[i],
                r_h,
                self.horizon,
            );
            gap = gap.min(d);
        }
        let end = robot.position + v * self.horizon;
        if env
            .walls()
            .swept_hit(robot.position, end, robot.radius + self.margin, scratch)
            .is_some()
        {
            return f64::NEG_INFINITY;
        }
        gap - self.margin
    }
}

/// A policy behind the shield.
pub struct Shielded<P> {
    inner: P,
    cfg: ShieldConfig,
    order: Vec<usize>,
    scratch: Vec<u32>,
    /// How many actions it replaced since it was made.
    replaced: u64,
}

impl<P: Policy> Shielded<P> {
    /// `inner` behind a shield of `cfg`.
    pub fn new(inner: P, cfg: ShieldConfig) -> Self {
        Self {
            inner,
            cfg,
            order: Vec::new(),
            scratch: Vec::new(),
            replaced: 0,
        }
    }

    /// How many of the policy's actions the shield replaced.
    pub fn replaced(&self) -> u64 {
        self.replaced
    }

    /// The discrete actions in the policy's order of preference (see the module doc).
    fn rank(&mut self, env: &Env, own: Vec2) {
        let space = env.action_space();
        let n = space.len();
        self.order.clear();
        self.order.extend(0..n);
        match self.inner.outputs() {
            Some(Outputs::Logits(l)) if l.len() == n => {
                self.order.sort_by(|&a, &b| l[b].total_cmp(&l[a]));
            }
            Some(Outputs::Values(q)) if q.len() == n => {
                self.order.sort_by(|&a, &b| q[b].total_cmp(&q[a]));
            }
            _ => {
                let dist = |a: usize| {
                    space
                        .velocity(a)
                        .map_or(f64::INFINITY, |u| (u - own).length())
                };
                self.order.sort_by(|&a, &b| dist(a).total_cmp(&dist(b)));
            }
        }
    }
}

impl<P: Policy> Policy for Shielded<P> {
    fn act(&mut self, env: &Env) -> Action {
        let action = self.inner.act(env);
        let v_pref = env.config().robot.v_pref;
        let own = match action {
            Action::Discrete(a) => env.action_space().velocity(a).ok(),
            Action::Velocity(v) => clip_velocity(v, v_pref),
        };
        let Some(own) = own else {
            return action; // an invalid action: the environment reports it
        };
        if self.cfg.clearance(env, own, &mut self.scratch) >= 0.0 {
            return action;
        }
        self.rank(env, own);
        let mut best = (f64::NEG_INFINITY, None);
        for k in 0..self.order.len() {
            let a = self.order[k];
            let Ok(v) = env.action_space().velocity(a) else {
                continue;
            };
            let gap = self.cfg.clearance(env, v, &mut self.scratch);
            if gap >= 0.0 {
                best = (gap, Some(a));
                break;
            }
            if gap > best.0 {
                best = (gap, Some(a));
            }
        }
        match best.1 {
            Some(a) => {
                self.replaced += 1;
                Action::Discrete(a)
            }
            None => action,
        }
    }

    fn attention(&self) -> Option<&[f32]> {
        self.inner.attention()
    }

    fn attention_rows(&self) -> Option<&crate::acting::AttentionRows> {
        self.inner.attention_rows()
    }

    fn outputs(&self) -> Option<Outputs<'_>> {
        self.inner.outputs()
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crowdnav::{EnvConfig, Grouping, Scene};

    /// Always full speed straight up (+y).
    struct Up;
    impl Policy for Up {
        fn act(&mut self, env: &Env) -> Action {
            Action::Velocity(Vec2::new(0.0, env.config().robot.v_pref))
        }
    }

    fn env_with(human: (Vec2, Vec2)) -> Env {
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 1;
        cfg.humans.grouping = Grouping::None;
        let mut env = Env::new(cfg, 0).unwrap();
        env.reset_to_scene(
            0,
            Scene {
                starts: vec![human.0],
                goals: vec![human.0 + human.1 * 100.0],
                groups: vec![vec![0]],
                robot_start: Vec2::new(0.0, -4.0),
                robot_goal: Vec2::new(0.0, 4.0),
                plan: Vec::new(),
            },
        )
        .unwrap();
        env.set_observed(Vec2::new(0.0, -4.0), Vec2::ZERO, &[human])
            .unwrap();
        env
    }

    #[test]
    fn a_clear_action_is_kept_and_a_blocked_one_replaced() {
        let cfg = ShieldConfig::default();
        // Someone far to the side: the policy's own velocity stays.
        let env = env_with((Vec2::new(5.0, 0.0), Vec2::ZERO));
        let mut s = Shielded::new(Up, cfg);
        assert_eq!(s.act(&env), Action::Velocity(Vec2::new(0.0, 1.0)));
        assert_eq!(s.replaced(), 0);
        // Someone 1 m ahead walking at the robot: moving up is not clear, the replacement is.
        let env = env_with((Vec2::new(0.0, -3.0), Vec2::new(0.0, -0.5)));
        let mut s = Shielded::new(Up, cfg);
        let Action::Discrete(a) = s.act(&env) else {
            panic!("replaced by a discrete action")
        };
        let v = env.action_space().velocity(a).unwrap();
        assert!(cfg.clearance(&env, v, &mut Vec::new()) >= 0.0, "{v}");
        assert_eq!(s.replaced(), 1);
        // Its preference: the clear action nearest to straight up.
        let mut scratch = Vec::new();
        let nearer_clear = (0..env.action_space().len()).any(|b| {
            let u = env.action_space().velocity(b).unwrap();
            (u - Vec2::new(0.0, 1.0)).length() < (v - Vec2::new(0.0, 1.0)).length() - 1e-12
                && cfg.clearance(&env, u, &mut scratch) >= 0.0
        });
        assert!(!nearer_clear);
    }

    #[test]
    fn names_with_a_shield_parse_and_bad_ones_are_refused() {
        let cfg = EnvConfig::paper();
        let c = crate::Choice::parse("orca+shield", &cfg).unwrap();
        assert_eq!(c.name(), "orca+shield");
        let crate::Choice::Shielded { shield, .. } =
            crate::Choice::parse("straight+shield=2,0.1", &cfg).unwrap()
        else {
            panic!("a shielded choice")
        };
        assert_eq!(
            shield,
            ShieldConfig {
                horizon: 2.0,
                margin: 0.1
            }
        );
        for bad in [
            "orca+shield=",
            "orca+shield=1",
            "orca+shield=x,0",
            "orca+shield=0,0",
            "orca+shieldy",
        ] {
            let e = crate::Choice::parse(bad, &cfg)
                .err()
                .map(|e| e.to_string())
                .unwrap_or_default();
            assert!(e.contains(bad), "{bad}: {e}");
        }
    }

    #[test]
    fn the_straight_robot_collides_less_behind_the_shield() {
        let mut cfg = EnvConfig::paper();
        cfg.humans.n_humans = 5;
        cfg.humans.grouping = Grouping::Single;
        let count = |name: &str| {
            let choice = crate::Choice::parse(name, &cfg).unwrap();
            (0..30)
                .filter(|&k| {
                    let t =
                        crate::run_trial(&cfg, "single/5", 7, k, name, &mut choice.make()).unwrap();
                    t.outcome == crowdnav::Outcome::Collision
                })
                .count()
        };
        // A 10 cm margin: without one, predictions at constant velocity of people who turn
        // leave the straight robot grazing them (16 → 13 of 30 with margin 0 here).
        let (bare, shielded) = (count("straight"), count("straight+shield=1,0.1"));
        assert!(
            bare >= 5 && shielded < bare / 2,
            "straight {bare}, shielded {shielded} collisions in 30"
        );
    }

    #[test]
    fn clearance_is_the_closest_approach_over_the_horizon() {
        let cfg = ShieldConfig {
            horizon: 2.0,
            margin: 0.1,
        };
        // Head-on: robot up at 1 m/s from y = −4, person 3 m ahead coming down at 0.5 m/s:
        // they meet within 2 s.
        let env = env_with((Vec2::new(0.0, -1.0), Vec2::new(0.0, -0.5)));
        let r = env.robot().radius + env.config().humans.radius;
        let gap = cfg.clearance(&env, Vec2::new(0.0, 1.0), &mut Vec::new());
        assert!((gap - (-r - 0.1)).abs() < 1e-12, "{gap}");
        // Standing still: the person arrives at 2 m − 1 m = 1 m away... 3 − 0.5·2 = 2 m.
        let gap = cfg.clearance(&env, Vec2::ZERO, &mut Vec::new());
        assert!((gap - (2.0 - r - 0.1)).abs() < 1e-12, "{gap}");
        assert!(
            ShieldConfig {
                horizon: 0.0,
                margin: 0.0
            }
            .validate()
            .is_err()
        );
        assert!(
            ShieldConfig {
                horizon: 1.0,
                margin: -0.1
            }
            .validate()
            .is_err()
        );
    }
}
