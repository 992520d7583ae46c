//! Non-learned robot policies that the evaluation reuses: straight to the goal, ORCA, and
//! the robot as one more social-force pedestrian.

use std::borrow::Cow;

use crate::{Action, Env, Real, Vec2};

/// Straight to the goal at the preferred speed, slowing down so as not to overshoot it.
pub fn straight(env: &Env) -> Action {
    let robot = env.robot();
    let to_goal = robot.goal - robot.position;
    let dt = env.config().scene.time_step;
    let speed = robot.v_pref.min(to_goal.length() / dt);
    Action::Velocity(speed * to_goal.normalize_or_zero())
}

/// Parameters of the ORCA robot, CrowdNav's (`PyRVOSimulator(time_step, neighborDist=10,
/// maxNeighbors=10, timeHorizon=5, ...)`, radius + 0.01 + safety space).
const ORCA_TIME_HORIZON: f32 = 5.0;
const ORCA_NEIGHBOUR_DIST: Real = 10.0;
const ORCA_MAX_NEIGHBOURS: usize = 10;
const ORCA_RADIUS_MARGIN: Real = 0.01;
/// ORCA's time horizon for walls (s): shorter than for people, so that a doorway still
/// looks passable (RVO2's examples use 5–10 s in open rooms; see `docs/scenarios.md`).
const ORCA_WALL_HORIZON: f32 = 2.0;
/// Extra distance (m) ORCA keeps from walls beyond the robot's radius: its discrete steps
/// creep closer than the continuous guarantee.
const ORCA_WALL_MARGIN: Real = 0.05;

/// ORCA (van den Berg et al., RVO2) for the robot, through the `dodgy_2d` port of RVO2.
///
/// As in CrowdNav: the preferred velocity points at the goal, at the preferred speed or
/// less inside the last metre; the robot sees the 10 nearest pedestrians within 10 m as
/// reciprocal agents moving at their current velocity, with radii enlarged by 0.01 m; time
/// horizon 5 s; speed capped at the preferred speed. `dodgy_2d` works in `f32`.
/// Walls within 10 m are static obstacles (each segment a two-vertex obstacle, as RVO2
/// builds a line wall), kept 0.05 m beyond the robot's radius with a 2 s horizon; in a
/// scene with walls the preferred velocity follows the shortest way round them
/// ([`Env::guided_direction`]), as a global planner would give a local one.
pub fn orca(env: &Env) -> Action {
    let robot = env.robot();
    let to_goal = robot.goal - robot.position;
    let dist = to_goal.length();
    let preferred = match env.guided_direction() {
        Some(dir) if dist > 1.0 => dir * robot.v_pref,
        _ if dist > 1.0 => to_goal / dist * robot.v_pref,
        _ => to_goal * robot.v_pref,
    };
    let f = |v: Vec2| dodgy_2d::Vec2::new(v.x as f32, v.y as f32);
    let me = dodgy_2d::Agent {
        position: f(robot.position),
        velocity: f(robot.velocity),
        radius: (robot.radius + ORCA_RADIUS_MARGIN) as f32,
        avoidance_responsibility: 1.0,
    };
    let radius = (env.config().humans.radius + ORCA_RADIUS_MARGIN) as f32;
    let mut near: Vec<(Real, usize)> = env
        .human_positions()
        .iter()
        .enumerate()
        .map(|(i, p)| ((*p - robot.position).length(), i))
        .filter(|(d, _)| *d <= ORCA_NEIGHBOUR_DIST)
        .collect();
    near.sort_by(|a, b| a.0.total_cmp(&b.0).then(a.1.cmp(&b.1)));
    near.truncate(ORCA_MAX_NEIGHBOURS);
    let neighbours: Vec<Cow<'_, dodgy_2d::Agent>> = near
        .iter()
        .map(|&(_, i)| {
            Cow::Owned(dodgy_2d::Agent {
                position: f(env.human_positions()[i]),
                velocity: f(env.human_velocities()[i]),
                radius,
                avoidance_responsibility: 1.0,
            })
        })
        .collect();
    let options = dodgy_2d::AvoidanceOptions {
        // dodgy_2d keeps the agent's centre this far from walls (its radius is not used).
        obstacle_margin: (robot.radius + ORCA_RADIUS_MARGIN + ORCA_WALL_MARGIN) as f32,
        time_horizon: ORCA_TIME_HORIZON,
        obstacle_time_horizon: ORCA_WALL_HORIZON,
    };
    let obstacles: Vec<Cow<'_, dodgy_2d::Obstacle>> = env
        .walls()
        .segments()
        .iter()
        .filter(|s| {
            crowd_geom::distance_point_segment(robot.position, s.start, s.end)
                <= ORCA_NEIGHBOUR_DIST
        })
        .map(|s| {
            Cow::Owned(dodgy_2d::Obstacle::Closed {
                vertices: vec![f(s.start), f(s.end)],
            })
        })
        .collect();
    let v = me.compute_avoiding_velocity(
        &neighbours,
        &obstacles,
        f(preferred),
        robot.v_pref as f32,
        env.config().scene.time_step as f32,
        &options,
    );
    Action::Velocity(Vec2::new(v.x as Real, v.y as Real))
}

/// The robot walks like a social-force pedestrian: the desired force towards its goal at
/// its preferred speed plus the social force of every pedestrian on it (the simulator's
/// pair formula, so the active profile applies), integrated over one step and capped at the
/// preferred speed.
///
/// Group forces do not apply (the robot belongs to no group); walls push it by the
/// simulator's obstacle force, as they push pedestrians, and its desired direction follows
/// the shortest way round them ([`Env::guided_direction`]).
pub fn social_force(env: &Env) -> Action {
    let cfg = env.config();
    let robot = env.robot();
    let sf = &cfg.socialforce;
    let to_goal = robot.goal - robot.position;
    let dist = to_goal.length();
    let desired = if dist > sf.desired_force.goal_threshold {
        match env.guided_direction() {
            Some(dir) => dir * robot.v_pref - robot.velocity,
            None => to_goal / dist * robot.v_pref - robot.velocity,
        }
    } else {
        -robot.velocity
    } / sf.desired_force.relaxation_time
        * sf.desired_force.factor;
    let social: Vec2 = social_on_robot(env);
    let walls = if env.walls().is_empty() {
        Vec2::ZERO
    } else {
        env.sim().obstacle_force_at(robot.position)
    };
    let v = robot.velocity + cfg.scene.time_step * (desired + social + walls);
    let speed = v.length();
    let cap: Real = robot.v_pref;
    Action::Velocity(if speed > cap { v * (cap / speed) } else { v })
}

/// Sum of the social forces of all pedestrians on the robot, on the current state.
fn social_on_robot(env: &Env) -> Vec2 {
    let cfg = &env.config().socialforce;
    let robot = env.robot();
    env.human_positions()
        .iter()
        .zip(env.human_velocities())
        .map(|(p, v)| socialforce::social_force_pair(cfg, robot.position, robot.velocity, *p, *v))
        .sum()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::{EnvConfig, Outcome};

    fn run(policy: fn(&Env) -> Action, episode: u64) -> Outcome {
        let mut env = Env::new(EnvConfig::default(), 0).unwrap();
        env.reset(episode).unwrap();
        loop {
            if let Some(o) = env.step(policy(&env)).unwrap().outcome {
                return o;
            }
        }
    }

    #[test]
    fn policies_finish_episodes_with_a_defined_outcome() {
        for episode in 0..10 {
            for policy in [straight as fn(&Env) -> Action, orca, social_force] {
                let o = run(policy, episode);
                assert!(
                    matches!(o, Outcome::Success | Outcome::Collision | Outcome::Timeout),
                    "{o:?}"
                );
            }
        }
    }

    #[test]
    fn orca_avoids_a_pedestrian_standing_on_the_path() {
        // A pedestrian frozen 2 m ahead, 5 cm off the straight line (an exactly symmetric
        // head-on case is a known ORCA deadlock): ORCA steps around it.
        let mut cfg = EnvConfig::default();
        cfg.humans.n_humans = 1;
        cfg.humans.v_pref = 0.0;
        cfg.robot.visible = false;
        let mut env = Env::new(cfg, 0).unwrap();
        let scene = crate::Scene {
            starts: vec![Vec2::new(0.05, -2.0)],
            goals: vec![Vec2::new(0.05, -2.0)],
            groups: vec![vec![0]],
            robot_start: Vec2::new(0.0, -4.0),
            robot_goal: Vec2::new(0.0, 4.0),
            plan: Vec::new(),
        };
        env.reset_to_scene(0, scene).unwrap();
        let outcome = loop {
            if let Some(o) = env.step(orca(&env)).unwrap().outcome {
                break o;
            }
        };
        assert_eq!(outcome, Outcome::Success);
        // Straight into it collides.
        env.reset_to_scene(0, env.scene().clone()).unwrap();
        let outcome = loop {
            if let Some(o) = env.step(straight(&env)).unwrap().outcome {
                break o;
            }
        };
        assert_eq!(outcome, Outcome::Collision);
    }

    #[test]
    fn straight_heads_for_the_goal_at_preferred_speed() {
        let env = Env::new(EnvConfig::default(), 0).unwrap();
        match straight(&env) {
            Action::Velocity(v) => assert!((v - Vec2::new(0.0, 1.0)).length() < 1e-12, "{v:?}"),
            a => panic!("unexpected {a:?}"),
        }
    }
}
