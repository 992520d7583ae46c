//! `groupnav-ros sim`: a groupnav environment on the wire as a robot's sensors would give
//! it (odometry, tracked people, the goal) and its robot driven by the `cmd_vel` it hears,
//! so the whole loop (node and robot) runs on one machine. In lockstep the simulation waits
//! for the command that answers each state: node + sim then reproduce `cargo xtask eval`'s
//! trials (same seed, same episodes).

use std::time::{Duration, Instant};

use anyhow::{Context as _, Result, bail};
use crowdnav::{Action, Env, EnvConfig, Outcome, Vec2};
use ros2_client::{
    Context, ContextOptions, NodeName, NodeOptions, Publisher, QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use serde::Serialize;

use crate::dds::{ros_name, type_name};
use crate::msgs::{
    Header, Odometry, People, Person, Point, Pose, PoseStamped, Quaternion, RosType, Time, Twist,
};

/// Topic names, domain and how commands are read back.
#[derive(Debug, Clone)]
pub struct SimWiring {
    /// The ROS domain.
    pub domain_id: u16,
    /// The robot's odometry topic.
    pub odometry: String,
    /// The people topic (`people_msgs/People`, named by pedestrian index, with velocities).
    pub people: String,
    /// The goal topic.
    pub goal: String,
    /// The command topic.
    pub cmd_vel: String,
    /// The node's speed scale: a command is divided by it to get the policy's velocity.
    pub scale: f64,
    /// Seconds to wait for a command before giving up.
    pub timeout: f64,
}

/// One trial's end, as the evaluation reports it.
#[derive(Debug, Clone, PartialEq, Serialize)]
pub struct TrialEnd {
    /// The trial (episode) index.
    pub trial: u64,
    /// How it ended.
    pub outcome: Outcome,
    /// Steps taken.
    pub steps: u64,
    /// Simulated time at the end (s).
    pub time: f64,
    /// The robot's final position (m).
    pub robot: [f64; 2],
}

struct Ends {
    odometry: Publisher<Odometry>,
    people: Publisher<People>,
    goal: Publisher<PoseStamped>,
    cmd: Subscription<Twist>,
}

fn open(node: &mut ros2_client::Node, w: &SimWiring) -> Result<Ends> {
    let qos = QosProfile::publisher_default()
        .reliability_reliable(WhenFull::DEFAULT)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    fn publisher<M: RosType + Serialize>(
        node: &mut ros2_client::Node,
        name: &str,
        qos: &QosProfile,
    ) -> Result<Publisher<M>> {
        let topic = node.create_topic(&ros_name(name)?, type_name::<M>(), qos)?;
        node.create_publisher(&topic, Some(qos.clone()))
            .with_context(|| format!("publishing {name}"))
    }
    let topic = node.create_topic(&ros_name(&w.cmd_vel)?, type_name::<Twist>(), &qos)?;
    Ok(Ends {
        odometry: publisher(node, &w.odometry, &qos)?,
        people: publisher(node, &w.people, &qos)?,
        goal: publisher(node, &w.goal, &qos)?,
        cmd: node
            .create_subscription(&topic, Some(qos.clone()))
            .context("subscribing to cmd_vel")?,
    })
}

/// Sensor messages of the environment's state at `stamp`: odometry (yaw 0, so body and
/// world frames agree; the twist is the robot's velocity), the present pedestrians by index
/// with their velocities, the goal.
fn sensors(env: &Env, stamp: f64) -> (Odometry, People, PoseStamped) {
    let header = Header {
        stamp: Time::from_seconds(stamp),
        frame_id: "map".to_owned(),
    };
    let at = |p: Vec2| Point {
        x: p.x,
        y: p.y,
        z: 0.0,
    };
    let robot = env.robot();
    let mut odom = Odometry {
        header: header.clone(),
        child_frame_id: "base_link".to_owned(),
        ..Odometry::default()
    };
    odom.pose.pose = Pose {
        position: at(robot.position),
        orientation: Quaternion::from_yaw(0.0),
    };
    odom.twist.twist.linear = at(robot.velocity);
    let n = env.config().humans.n_humans;
    let (p, v) = (&env.sim().positions()[..n], &env.sim().velocities()[..n]);
    let people = People {
        header: header.clone(),
        people: (0..n)
            .filter(|&i| env.human_active().get(i).copied().unwrap_or(true))
            .map(|i| Person {
                name: i.to_string(),
                position: at(p[i]),
                velocity: at(v[i]),
                reliability: 1.0,
                ..Person::default()
            })
            .collect(),
    };
    let goal = PoseStamped {
        header,
        pose: Pose {
            position: at(robot.goal),
            orientation: Quaternion::default(),
        },
    };
    (odom, people, goal)
}

/// The action a command stands for: the discrete action whose velocity it is exactly (as
/// the evaluation steps a discrete policy), else the velocity itself.
fn action_of(env: &Env, v: Vec2) -> Action {
    let space = env.action_space();
    let a = space.nearest(v);
    if space.velocity(a).is_ok_and(|u| u == v) {
        Action::Discrete(a)
    } else {
        Action::Velocity(v)
    }
}

/// Runs `trials` trials of `cfg` (seed `seed`, episodes `0..trials`) in lockstep with a
/// node, calling `done` after each.
pub fn run(
    cfg: &EnvConfig,
    seed: u64,
    trials: u64,
    wiring: &SimWiring,
    mut done: impl FnMut(&TrialEnd),
) -> Result<Vec<TrialEnd>> {
    let ctx = Context::with_options(ContextOptions::new().domain_id(wiring.domain_id))?;
    let mut node = ctx.new_node(
        NodeName::new("/", "groupnav_sim").map_err(|e| anyhow::anyhow!("{e:?}"))?,
        NodeOptions::new().enable_rosout(false),
    )?;
    let ends = open(&mut node, wiring)?;
    let mut env = Env::new(cfg.clone(), seed)?;
    let mut out = Vec::new();
    for trial in 0..trials {
        env.reset(trial)?;
        // Stamps grow across trials and leave a gap the node's tracker forgets tracks in.
        let base = 1000.0 * (trial + 1) as f64;
        loop {
            let twist = exchange(&env, base + env.time(), &ends, wiring)?;
            let v = Vec2::new(twist.linear.x, twist.linear.y) / wiring.scale;
            let step = env.step(action_of(&env, v))?;
            if let Some(outcome) = step.outcome {
                let end = TrialEnd {
                    trial,
                    outcome,
                    steps: env.steps(),
                    time: env.time(),
                    robot: env.robot().position.to_array(),
                };
                done(&end);
                out.push(end);
                break;
            }
        }
    }
    Ok(out)
}

/// Publishes the state at `stamp` and waits for the command that answers it; the state is
/// sent again every half second until one comes (the first ones may precede discovery;
/// the node answers each stamp once).
fn exchange(env: &Env, stamp: f64, ends: &Ends, wiring: &SimWiring) -> Result<Twist> {
    let (odom, people, goal) = sensors(env, stamp);
    let start = Instant::now();
    let mut sent = None::<Instant>;
    loop {
        if sent.is_none_or(|s| s.elapsed() > Duration::from_millis(500)) {
            ends.goal
                .publish(goal.clone())
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            ends.odometry
                .publish(odom.clone())
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            ends.people
                .publish(people.clone())
                .map_err(|e| anyhow::anyhow!("{e:?}"))?;
            sent = Some(Instant::now());
        }
        match ends.cmd.take() {
            Ok(Some((twist, _))) => return Ok(twist),
            Ok(None) => std::thread::sleep(Duration::from_micros(200)),
            Err(e) => bail!("reading cmd_vel: {e:?}"),
        }
        if start.elapsed().as_secs_f64() > wiring.timeout {
            bail!(
                "no command on {} within {} s (is `groupnav-ros --lockstep` running on domain {}?)",
                wiring.cmd_vel,
                wiring.timeout,
                wiring.domain_id
            );
        }
    }
}
