//! A model's command from a world-frame state (what a tracker gives: positions and
//! velocities, no goals, no groups): an environment put in that state, acted in by the very
//! code the evaluation acts with.

use crowdnav::{Action, Env, EnvConfig, Grouping, PedPlan, Scene, Vec2, WallConfig, clip_velocity};
use eval::{Agent, Choice, Policy as _};

use crate::error::{Error, Result};

/// How many pedestrian rows `choice` reads (a built-in robot: the config's).
pub fn model_rows(choice: &Choice, cfg: &EnvConfig) -> usize {
    match choice {
        Choice::Learned { net, .. } | Choice::Lookahead { net, .. } => net.config().max_humans,
        Choice::Sail { net, .. } => net.config().max_humans,
        Choice::BuiltIn(_) => cfg.humans.max_humans,
        Choice::Shielded { inner, .. } => model_rows(inner, cfg),
    }
}

/// Whether `choice` reads the nearest pedestrians of any number, none included (a
/// wall-aware network, or a built-in robot), rather than exactly its rows.
pub fn reads_nearest(choice: &Choice) -> bool {
    match choice {
        Choice::Learned { net, .. } | Choice::Lookahead { net, .. } => net.config().sees_walls(),
        Choice::Sail { .. } => false,
        Choice::BuiltIn(_) => true,
        Choice::Shielded { inner, .. } => reads_nearest(inner),
    }
}

/// Checks a static map for `choice`: a model that cannot see walls refuses one with any;
/// a bad wall is an error that names it (`walls[k]`).
pub fn check_map(choice: &Choice, walls: &[WallConfig]) -> Result<()> {
    if !walls.is_empty() && !choice.sees_walls() {
        return Err(Error::Observation(format!(
            "`{}` cannot see walls (it reads pedestrian rows only): give it no map, or use a wall-aware model",
            choice.name()
        )));
    }
    match walls
        .iter()
        .enumerate()
        .find_map(|(k, w)| w.problem().map(|p| (k, p)))
    {
        Some((k, why)) => Err(Error::Observation(format!("walls[{k}] {why}"))),
        None => Ok(()),
    }
}

/// An environment of `cfg` (its walls the static map) in the observed state: the robot at
/// `robot = (position, velocity)` heading for `goal`, and one pedestrian per `(position,
/// velocity)` of `humans`, each its own group and heading on along its velocity (a tracker
/// knows no goals). A model reading exactly `rows` rows takes 1 to `rows` pedestrians; one
/// that reads the nearest (`nearest`, [`reads_nearest`]) any number, none included.
pub fn observed_env(
    cfg: &EnvConfig,
    rows: usize,
    nearest: bool,
    robot: (Vec2, Vec2),
    goal: Vec2,
    humans: &[(Vec2, Vec2)],
) -> Result<Env> {
    let k = humans.len();
    if k == 0 && !nearest {
        return Err(Error::Observation(
            "no pedestrians: the paper's networks need at least one (command the goal directly)"
                .to_owned(),
        ));
    }
    if k > rows && !nearest {
        return Err(Error::Observation(format!(
            "{k} pedestrians, but the model reads {rows} rows"
        )));
    }
    let mut cfg = cfg.clone();
    // Nobody in view: one slot that never enters the scene.
    let slots = k.max(1);
    cfg.humans.n_humans = slots;
    cfg.humans.grouping = Grouping::None;
    cfg.humans.max_humans = rows.max(slots);
    let mut env = Env::new(cfg, 0)?;
    let (starts, goals, plan) = if k == 0 {
        let parked = PedPlan {
            waypoints: Vec::new(),
            start_time: 0.0,
            standing: true,
            reenter: false,
            present: false,
            speed: 1.0,
        };
        (vec![goal], vec![goal], vec![parked])
    } else {
        let starts = humans.iter().map(|h| h.0).collect();
        let goals = humans.iter().map(|h| h.0 + h.1 * 100.0).collect();
        (starts, goals, Vec::new())
    };
    let scene = Scene {
        starts,
        goals,
        groups: (0..slots).map(|i| vec![i]).collect(),
        robot_start: robot.0,
        robot_goal: goal,
        plan,
    };
    env.reset_to_scene(0, scene)?;
    if k == 0 {
        // The parked slot stays where the scene put it, at rest.
        let parked = (env.sim().positions()[0], Vec2::ZERO);
        env.set_observed(robot.0, robot.1, &[parked])?;
    } else {
        env.set_observed(robot.0, robot.1, humans)?;
    }
    Ok(env)
}

/// The velocity (m/s, world frame) `agent` commands in `env`: its discrete action's
/// velocity, or its continuous one clipped to the robot's preferred speed.
pub fn command(agent: &mut Agent, env: &Env) -> Result<Vec2> {
    match agent.act(env) {
        Action::Discrete(a) => Ok(env.action_space().velocity(a)?),
        Action::Velocity(v) => clip_velocity(v, env.config().robot.v_pref)
            .ok_or_else(|| Error::Observation("the policy gave a non-finite velocity".to_owned())),
    }
}
