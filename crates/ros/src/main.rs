//! `groupnav-ros`: the command line of the ROS 2 node (`docs/deploy.md`).

use std::path::PathBuf;
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};

use anyhow::{Context as _, Result, bail};
use clap::Parser;
use crowdnav::EnvConfig;
use groupnav_deploy::{Controller, ControllerConfig, TrackerConfig, Vec2};
use groupnav_ros::core::{NodeCore, Safety};
use groupnav_ros::dds::{self, PeopleSource, PoseSource, Wiring};

/// Drive a robot with a groupnav model over ROS 2 (no ROS installation needed); or, with
/// `sim`, play the robot and its sensors from a groupnav environment.
#[derive(Debug, Parser)]
#[command(version, args_conflicts_with_subcommands = true)]
struct Cli {
    #[command(subcommand)]
    command: Option<Command>,
    #[command(flatten)]
    node: Args,
}

#[derive(Debug, clap::Subcommand)]
enum Command {
    /// A groupnav environment on the wire: odometry, people and goal out, `cmd_vel` in
    /// (run the node with `--lockstep --pose-type odometry --people-type people
    /// --measured-velocity`).
    Sim(SimArgs),
}

#[derive(Debug, clap::Args)]
struct SimArgs {
    /// The world: `paper` or `default`, or an environment config file (a scenario file
    /// included).
    #[arg(long, default_value = "paper")]
    world: String,
    /// The setting, e.g. `single/5` (ignored for a scenario file).
    #[arg(long, default_value = "single/5")]
    setting: String,
    /// Trials (episodes 0..N of the seed).
    #[arg(long, default_value_t = 3)]
    trials: u64,
    /// The master seed.
    #[arg(long, default_value_t = 0)]
    seed: u64,
    /// The node's `--scale` (its commands are divided by it).
    #[arg(long, default_value_t = 0.5)]
    scale: f64,
    /// Seconds to wait for a command.
    #[arg(long, default_value_t = 10.0)]
    timeout: f64,
    /// Odometry topic.
    #[arg(long, default_value = "/robot_pose")]
    pose_topic: String,
    /// People topic.
    #[arg(long, default_value = "/people")]
    people_topic: String,
    /// Goal topic.
    #[arg(long, default_value = "/goal_pose")]
    goal_topic: String,
    /// Command topic.
    #[arg(long, default_value = "/cmd_vel")]
    cmd_topic: String,
}

/// The node's flags.
#[derive(Debug, clap::Args)]
struct Args {
    /// The model: a shipped model file, or a built-in robot (`orca`, `social-force`,
    /// `straight`).
    #[arg(long, default_value = "models/group_aware.safetensors")]
    model: String,
    /// The world the model acts in: `paper` or `default`, or an environment config file.
    #[arg(long, default_value = "paper")]
    world: String,
    /// The robot's pose topic.
    #[arg(long, default_value = "/robot_pose")]
    pose_topic: String,
    /// Its type.
    #[arg(long, value_enum, default_value_t = PoseSource::Pose)]
    pose_type: PoseSource,
    /// The tracked people's topic.
    #[arg(long, default_value = "/people")]
    people_topic: String,
    /// Its type.
    #[arg(long, value_enum, default_value_t = PeopleSource::PoseArray)]
    people_type: PeopleSource,
    /// The goal topic (RViz's and Nav2's).
    #[arg(long, default_value = "/goal_pose")]
    goal_topic: String,
    /// The command topic.
    #[arg(long, default_value = "/cmd_vel")]
    cmd_topic: String,
    /// A goal to start with, `X,Y` in metres (otherwise the first `goal_pose`).
    #[arg(long, value_parser = parse_point)]
    goal: Option<Vec2>,
    /// Commands per second (the policy's rate: 1 / the environment's 0.25 s step).
    #[arg(long, default_value_t = 4.0)]
    rate: f64,
    /// The command is the policy's velocity times this (the paper: 0.5).
    #[arg(long, default_value_t = 0.5)]
    scale: f64,
    /// Send (vx, vy) in the world frame instead of the robot's body frame.
    #[arg(long)]
    world_frame: bool,
    /// Seconds without a robot pose before the command is zero.
    #[arg(long, default_value_t = 0.5)]
    pose_timeout: f64,
    /// Seconds without a people message before the command is zero.
    #[arg(long, default_value_t = 0.5)]
    people_timeout: f64,
    /// Metres from the goal within which the robot stops.
    #[arg(long, default_value_t = 0.3)]
    goal_tolerance: f64,
    /// Moving-average weight of the velocity estimates, in [0, 1).
    #[arg(long, default_value_t = 0.0)]
    smoothing: f64,
    /// Seconds a track out of view is kept.
    #[arg(long, default_value_t = 1.0)]
    forget_after: f64,
    /// The node's name.
    #[arg(long, default_value = "groupnav")]
    node_name: String,
    /// The node's namespace.
    #[arg(long, default_value = "/")]
    namespace: String,
    /// Record every message in and out to this MCAP file (ROS 2 messages in CDR).
    #[arg(long)]
    record: Option<PathBuf>,
    /// Answer each state (pose and people with one stamp) once, as it comes, instead of at
    /// `--rate` (for `groupnav-ros sim`).
    #[arg(long)]
    lockstep: bool,
    /// Take the robot's velocity in the observation from odometry instead of the last
    /// command.
    #[arg(long)]
    measured_velocity: bool,
    /// Put the model behind the safety layer: the people predicted at constant velocity
    /// for `--shield-horizon` s, the most preferred action that stays clear of them.
    #[arg(long)]
    shield: bool,
    /// The shield's horizon (s; chosen on validation scenes, docs/deploy.md).
    #[arg(long, default_value_t = 0.5)]
    shield_horizon: f64,
    /// The shield's extra gap (m).
    #[arg(long, default_value_t = 0.05)]
    shield_margin: f64,
    /// The static map: a TOML file whose `[[scene.walls]]` polylines (world frame, m) the
    /// model sees as walls (any scenario file of the suite is one); only a model that sees
    /// walls takes one.
    #[arg(long)]
    map: Option<PathBuf>,
}

fn parse_point(s: &str) -> std::result::Result<Vec2, String> {
    let parts: Vec<&str> = s.split(',').collect();
    match parts.as_slice() {
        [x, y] => match (x.trim().parse::<f64>(), y.trim().parse::<f64>()) {
            (Ok(x), Ok(y)) if x.is_finite() && y.is_finite() => Ok(Vec2::new(x, y)),
            _ => Err(format!("{s:?}: expected two finite numbers X,Y")),
        },
        _ => Err(format!("{s:?}: expected X,Y")),
    }
}

fn world(name: &str) -> Result<EnvConfig> {
    match name {
        "paper" => Ok(EnvConfig::paper()),
        "default" => Ok(EnvConfig::default()),
        path => EnvConfig::from_toml_file(std::path::Path::new(path))
            .with_context(|| format!("--world {path}")),
    }
}

fn main() -> Result<()> {
    init_log();
    let cli = Cli::parse();
    let domain_id = match std::env::var("ROS_DOMAIN_ID") {
        Ok(s) if !s.trim().is_empty() => s
            .trim()
            .parse()
            .with_context(|| format!("ROS_DOMAIN_ID = {s:?}: expected a number"))?,
        _ => 0,
    };
    match cli.command {
        Some(Command::Sim(args)) => sim(args, domain_id),
        None => node(cli.node, domain_id),
    }
}

/// `groupnav-ros sim`: prints one JSON line per trial.
fn sim(args: SimArgs, domain_id: u16) -> Result<()> {
    if !(args.scale > 0.0 && args.scale <= 1.0) {
        bail!("--scale = {}: must be in (0, 1]", args.scale);
    }
    let base = world(&args.world)?;
    let cfg = if base.scenario.is_some() {
        base
    } else {
        eval::Setting::parse(&args.setting)
            .map_err(|e| anyhow::anyhow!("--setting {e}"))?
            .config(&base)
    };
    let wiring = groupnav_ros::sim::SimWiring {
        domain_id,
        odometry: args.pose_topic,
        people: args.people_topic,
        goal: args.goal_topic,
        cmd_vel: args.cmd_topic,
        scale: args.scale,
        timeout: args.timeout,
    };
    groupnav_ros::sim::run(&cfg, args.seed, args.trials, &wiring, |end| {
        println!("{}", serde_json::to_string(end).unwrap_or_default());
    })?;
    Ok(())
}

/// The node.
fn node(args: Args, domain_id: u16) -> Result<()> {
    for (name, value) in [
        ("--rate", args.rate),
        ("--pose-timeout", args.pose_timeout),
        ("--people-timeout", args.people_timeout),
    ] {
        if !(value > 0.0 && value.is_finite()) {
            bail!("{name} = {value}: must be a positive number");
        }
    }
    if !(args.goal_tolerance >= 0.0 && args.goal_tolerance.is_finite()) {
        bail!("--goal-tolerance = {}: must be >= 0", args.goal_tolerance);
    }
    let env = world(&args.world)?;
    let name = if ["orca", "social-force", "straight"].contains(&args.model.as_str()) {
        args.model.clone()
    } else {
        if !PathBuf::from(&args.model).exists() {
            bail!("--model {}: no such file", args.model);
        }
        format!("learned={}", args.model)
    };
    let name = if args.shield {
        format!(
            "{name}+shield={},{}",
            args.shield_horizon, args.shield_margin
        )
    } else {
        name
    };
    let choice =
        eval::Choice::parse(&name, &env).with_context(|| format!("--model {}", args.model))?;
    let mut controller = Controller::new(
        choice,
        env,
        args.goal.unwrap_or(Vec2::ZERO),
        ControllerConfig {
            speed_scale: args.scale,
            tracker: TrackerConfig {
                smoothing: args.smoothing,
                forget_after: args.forget_after,
            },
        },
    )?;
    if let Some(map) = &args.map {
        let walls = EnvConfig::from_toml_file(map)
            .with_context(|| format!("--map {}", map.display()))?
            .scene
            .walls;
        if walls.is_empty() {
            bail!("--map {}: no [[scene.walls]] in it", map.display());
        }
        controller
            .set_walls(walls)
            .with_context(|| format!("--map {}", map.display()))?;
    }
    let safety = Safety {
        pose_timeout: args.pose_timeout,
        people_timeout: args.people_timeout,
        goal_tolerance: args.goal_tolerance,
        world_frame: args.world_frame,
        measured_velocity: args.measured_velocity,
    };
    let wiring = Wiring {
        domain_id,
        node: args.node_name,
        namespace: args.namespace,
        pose: (args.pose_topic, args.pose_type),
        people: (args.people_topic, args.people_type),
        goal: args.goal_topic,
        cmd_vel: args.cmd_topic,
        rate_hz: args.rate,
        lockstep: args.lockstep,
    };
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the signal handler")?;
    }
    log::info!(
        "groupnav-ros: {} on {} -> {} at {} Hz (domain {})",
        args.model,
        wiring.pose.0,
        wiring.cmd_vel,
        wiring.rate_hz,
        wiring.domain_id
    );
    let recorder = args
        .record
        .as_deref()
        .map(groupnav_ros::record::Recorder::create)
        .transpose()?;
    dds::run(
        NodeCore::new(controller, safety, args.goal),
        &wiring,
        stop,
        recorder,
    )
}

/// Warnings and information to stderr, one line each (`RUST_LOG`-free: this node's own
/// messages only, dependencies' from `warn` up).
fn init_log() {
    struct Stderr;
    impl log::Log for Stderr {
        fn enabled(&self, m: &log::Metadata) -> bool {
            m.level() <= log::Level::Warn
                || (m.level() <= log::Level::Info && m.target().starts_with("groupnav"))
        }
        fn log(&self, r: &log::Record) {
            if self.enabled(r.metadata()) {
                eprintln!("[{}] {}", r.level(), r.args());
            }
        }
        fn flush(&self) {}
    }
    static LOGGER: Stderr = Stderr;
    if log::set_logger(&LOGGER).is_ok() {
        log::set_max_level(log::LevelFilter::Info);
    }
}
