//! Non-learned robot policies that the evaluation reuses: straight to the goal, and the
//! robot as one more social-force pedestrian.

use crate::{Action, Env, Real, Vec2};

/// Straight to the goal at the preferred speed, slowing down so as not to overshoot it.
pub fn straight(env: &Env) -> Action {
    let robot = env.robot();
    let to_goal = robot.goal - robot.position;
    let dt = env.config().scene.time_step;
    let speed = robot.v_pref.min(to_goal.length() / dt);
    Action::Velocity(speed * to_goal.normalize_or_zero())
}

/// The robot walks like a social-force pedestrian: the desired force towards its goal at
/// its preferred speed plus the social force of every pedestrian on it (the simulator's
/// pair formula, so the active profile applies), integrated over one step and capped at the
/// preferred speed.
///
/// Group forces do not apply (the robot belongs to no group), nor do walls (there are none).
pub fn social_force(env: &Env) -> Action {
    let cfg = env.config();
    let robot = env.robot();
    let sf = &cfg.socialforce;
    let to_goal = robot.goal - robot.position;
    let dist = to_goal.length();
    let desired = if dist > sf.desired_force.goal_threshold {
        to_goal / dist * robot.v_pref - robot.velocity
    } else {
        -robot.velocity
    } / sf.desired_force.relaxation_time
        * sf.desired_force.factor;
    let social: Vec2 = social_on_robot(env);
    let v = robot.velocity + cfg.scene.time_step * (desired + social);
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
            for policy in [straight as fn(&Env) -> Action, social_force] {
                let o = run(policy, episode);
                assert!(
                    matches!(o, Outcome::Success | Outcome::Collision | Outcome::Timeout),
                    "{o:?}"
                );
            }
        }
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
