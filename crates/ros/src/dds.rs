//! The node on the wire: subscriptions and the `cmd_vel` publisher over `ros2-client`, one
//! poll loop that hands each message to [`NodeCore`] and publishes its decision at the
//! policy's rate, and a zero `Twist` on shutdown.

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use anyhow::{Context as _, Result};
use mio::{Events, Interest, Poll, Token};
use ros2_client::{
    Context, ContextOptions, MessageTypeName, Name, Node, NodeName, NodeOptions, Publisher,
    QosProfile, Subscription,
    qos::{Durability, History, WhenFull},
};
use serde::Serialize;
use serde::de::DeserializeOwned;

use crate::core::{Decision, NodeCore};
use crate::msgs::{Odometry, People, PoseArray, PoseStamped, RosType, Twist};
use crate::record::{Recorder, now_ns};

/// Where the robot's pose comes from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PoseSource {
    /// `geometry_msgs/msg/PoseStamped`.
    Pose,
    /// `nav_msgs/msg/Odometry`.
    Odometry,
}

/// Where the people come from.
#[derive(Debug, Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum PeopleSource {
    /// `geometry_msgs/msg/PoseArray` (velocities by finite differences).
    PoseArray,
    /// `people_msgs/msg/People` (velocities as given).
    People,
}

/// Topic names and the node's name (ROS names: `/cmd_vel`, or relative to the namespace).
#[derive(Debug, Clone)]
pub struct Wiring {
    /// The ROS domain (`ROS_DOMAIN_ID`).
    pub domain_id: u16,
    /// Node name.
    pub node: String,
    /// Namespace, e.g. `/`.
    pub namespace: String,
    /// The robot's pose topic and its type.
    pub pose: (String, PoseSource),
    /// The people topic and its type.
    pub people: (String, PeopleSource),
    /// The goal topic.
    pub goal: String,
    /// The command topic.
    pub cmd_vel: String,
    /// Commands per second.
    pub rate_hz: f64,
    /// Answer each state (a pose and people with one stamp) once, as it comes, instead of
    /// at the rate: for a simulation that waits for each command (`groupnav-ros sim`).
    pub lockstep: bool,
}

enum PoseSub {
    Pose(Subscription<PoseStamped>),
    Odometry(Subscription<Odometry>),
}

enum PeopleSub {
    Poses(Subscription<PoseArray>),
    People(Subscription<People>),
}

const POSE: Token = Token(0);
const PEOPLE: Token = Token(1);
const GOAL: Token = Token(2);

/// The node's DDS entities (the context and node are kept alive with them).
struct Endpoints {
    _ctx: Context,
    _node: Node,
    pose: PoseSub,
    people: PeopleSub,
    goal: Subscription<PoseStamped>,
    cmd: Publisher<Twist>,
}

/// Joins the domain and creates the subscriptions and the `cmd_vel` publisher.
fn open(wiring: &Wiring) -> Result<Endpoints> {
    let ctx = Context::with_options(ContextOptions::new().domain_id(wiring.domain_id))
        .context("starting DDS")?;
    let mut node = ctx
        .new_node(
            NodeName::new(&wiring.namespace, &wiring.node)
                .map_err(|e| anyhow::anyhow!("node name {:?}: {e:?}", wiring.node))?,
            NodeOptions::new().enable_rosout(false),
        )
        .context("creating the node")?;
    // Best effort subscriptions match reliable and best-effort publishers alike (sensor
    // data is often best effort); the command goes out with ROS's default QoS, except that
    // a full send window (a reader that stopped acknowledging) fails the publish at once
    // instead of blocking the loop: the node keeps reading its inputs and ticking.
    let sensor = QosProfile::subscription_default()
        .reliability_best_effort()
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    let command_qos = QosProfile::publisher_default()
        .reliability_reliable(WhenFull::Fail)
        .durability(Durability::Volatile)
        .history(History::KeepLast { depth: 10 });
    let pose = match wiring.pose.1 {
        PoseSource::Pose => PoseSub::Pose(subscribe(&mut node, &wiring.pose.0, &sensor)?),
        PoseSource::Odometry => PoseSub::Odometry(subscribe(&mut node, &wiring.pose.0, &sensor)?),
    };
    let people = match wiring.people.1 {
        PeopleSource::PoseArray => {
            PeopleSub::Poses(subscribe(&mut node, &wiring.people.0, &sensor)?)
        }
        PeopleSource::People => PeopleSub::People(subscribe(&mut node, &wiring.people.0, &sensor)?),
    };
    let goal = subscribe(&mut node, &wiring.goal, &sensor)?;
    let name = ros_name(&wiring.cmd_vel)?;
    let topic = node
        .create_topic(&name, type_name::<Twist>(), &command_qos)
        .with_context(|| format!("creating topic {}", wiring.cmd_vel))?;
    let cmd = node
        .create_publisher(&topic, Some(command_qos.clone()))
        .context("creating the cmd_vel publisher")?;
    Ok(Endpoints {
        _ctx: ctx,
        _node: node,
        pose,
        people,
        goal,
        cmd,
    })
}

/// Records `msg` when recording; a failure is a warning (the message is still handled).
fn keep<M: RosType + Serialize>(rec: &mut Option<Recorder>, topic: &str, msg: &M) {
    if let Some(r) = rec
        && let Err(e) = r.record(topic, now_ns(), msg)
    {
        log::warn!("recording {topic}: {e:#}");
    }
}

impl Endpoints {
    /// Registers the subscriptions with `poll`.
    fn register(&mut self, poll: &Poll) -> Result<()> {
        let r = poll.registry();
        match &mut self.pose {
            PoseSub::Pose(s) => r.register(s, POSE, Interest::READABLE)?,
            PoseSub::Odometry(s) => r.register(s, POSE, Interest::READABLE)?,
        }
        match &mut self.people {
            PeopleSub::Poses(s) => r.register(s, PEOPLE, Interest::READABLE)?,
            PeopleSub::People(s) => r.register(s, PEOPLE, Interest::READABLE)?,
        }
        r.register(&mut self.goal, GOAL, Interest::READABLE)?;
        Ok(())
    }

    /// Hands every waiting message to `core` (recording it first); returns the warnings.
    fn take_all(
        &self,
        core: &mut NodeCore,
        rec: &mut Option<Recorder>,
        wiring: &Wiring,
        now: f64,
    ) -> Vec<String> {
        let mut w = Vec::new();
        let (pt, ht, gt) = (&wiring.pose.0, &wiring.people.0, &wiring.goal);
        match &self.pose {
            PoseSub::Pose(s) => drain(
                s,
                |m| {
                    keep(rec, pt, &m);
                    core.on_pose(now, &m)
                },
                &mut w,
            ),
            PoseSub::Odometry(s) => drain(
                s,
                |m| {
                    keep(rec, pt, &m);
                    core.on_odometry(now, &m)
                },
                &mut w,
            ),
        }
        match &self.people {
            PeopleSub::Poses(s) => drain(
                s,
                |m| {
                    keep(rec, ht, &m);
                    core.on_pose_array(now, &m)
                },
                &mut w,
            ),
            PeopleSub::People(s) => drain(
                s,
                |m| {
                    keep(rec, ht, &m);
                    core.on_people(now, &m)
                },
                &mut w,
            ),
        }
        drain(
            &self.goal,
            |m| {
                keep(rec, gt, &m);
                core.on_goal(&m)
            },
            &mut w,
        );
        w
    }

    /// Publishes (and records) a command.
    fn send(&self, twist: Twist, rec: &mut Option<Recorder>, wiring: &Wiring) {
        if let Err(e) = self.cmd.publish(twist) {
            log::warn!("publishing cmd_vel: {e:?}");
        }
        keep(rec, &wiring.cmd_vel, &twist);
    }
}

/// Runs the node until `stop` is set; then publishes a zero `Twist` and returns. With a
/// recorder, every message in and out is recorded.
pub fn run(
    mut core: NodeCore,
    wiring: &Wiring,
    stop: Arc<AtomicBool>,
    mut rec: Option<Recorder>,
) -> Result<()> {
    let mut ends = open(wiring)?;
    let mut poll = Poll::new()?;
    ends.register(&poll)?;
    let start = Instant::now();
    let clock = || start.elapsed().as_secs_f64();
    let period = Duration::from_secs_f64(1.0 / wiring.rate_hz);
    let mut next = Instant::now();
    let mut events = Events::with_capacity(16);
    let mut last_warning = String::new();
    while !stop.load(Ordering::Relaxed) {
        let wait = next
            .saturating_duration_since(Instant::now())
            .min(Duration::from_millis(50));
        if let Err(e) = poll.poll(&mut events, Some(wait))
            && e.kind() != std::io::ErrorKind::Interrupted
        {
            log::warn!("poll: {e}");
        }
        // Edge-triggered: drain every subscription each round, whatever woke the loop.
        for w in ends.take_all(&mut core, &mut rec, wiring, clock()) {
            log::warn!("{w}");
        }
        let due = if wiring.lockstep {
            core.lockstep_ready()
        } else {
            Instant::now() >= next
        };
        if due {
            let decision = core.tick(clock());
            match &decision {
                Decision::Stop(why) if why.0 != last_warning => {
                    log::warn!("zero command: {why}");
                    last_warning = why.0.clone();
                }
                Decision::Stop(_) => {}
                Decision::Drive(_) => last_warning.clear(),
            }
            ends.send(decision.twist(), &mut rec, wiring);
            if let Some(r) = &mut rec
                && let Err(e) = r.flush()
            {
                log::warn!("recording: {e:#}");
            }
            next += period;
            if next < Instant::now() {
                next = Instant::now() + period;
            }
        }
    }
    // Shutdown: stop the robot. Sent a few times over a quarter of a second and kept alive
    // a moment longer, so that a lossy link gets it and reliable resends can happen before
    // the participant goes.
    for _ in 0..5 {
        ends.send(Twist::default(), &mut rec, wiring);
        std::thread::sleep(Duration::from_millis(50));
    }
    std::thread::sleep(Duration::from_millis(250));
    if let Some(r) = rec {
        r.finish().context("finishing the recording")?;
    }
    Ok(())
}

/// The ROS 2 type name of `M`.
pub fn type_name<M: RosType>() -> MessageTypeName {
    MessageTypeName::new(M::TYPE.0, M::TYPE.1)
}

fn subscribe<M: RosType + DeserializeOwned + 'static>(
    node: &mut Node,
    name: &str,
    qos: &QosProfile,
) -> Result<Subscription<M>> {
    let topic = node
        .create_topic(&ros_name(name)?, type_name::<M>(), qos)
        .with_context(|| format!("creating topic {name}"))?;
    node.create_subscription(&topic, Some(qos.clone()))
        .with_context(|| format!("subscribing to {name}"))
}

/// A ROS topic name (`/cmd_vel`, `robot/pose`) as `ros2-client`'s (namespace, base name).
pub fn ros_name(name: &str) -> Result<Name> {
    let (ns, base) = match name.rfind('/') {
        Some(0) => ("/", &name[1..]),
        Some(k) => (&name[..k], &name[k + 1..]),
        None => ("", name),
    };
    Name::new(ns, base).map_err(|e| anyhow::anyhow!("topic name {name:?}: {e:?}"))
}

/// Every message waiting on `sub` through `handle`; a message that cannot be read or is
/// dropped adds a warning.
fn drain<M: DeserializeOwned + 'static>(
    sub: &Subscription<M>,
    mut handle: impl FnMut(M) -> Result<(), crate::core::Warning>,
    warnings: &mut Vec<String>,
) {
    loop {
        match sub.take() {
            Ok(Some((m, _))) => {
                if let Err(w) = handle(m) {
                    warnings.push(w.0);
                }
            }
            Ok(None) => break,
            Err(e) => {
                warnings.push(format!("reading a message: {e:?}"));
                break;
            }
        }
    }
}
