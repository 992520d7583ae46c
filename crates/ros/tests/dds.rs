//! The node on a real DDS wire, in one process: a second participant publishes a robot's
//! pose, people and a goal and reads `cmd_vel` (the independent implementation's check,
//! Cyclone DDS from Python, is `python/tests/test_ros.py`).

use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::{Duration, Instant};

use crowdnav::EnvConfig;
use groupnav_deploy::{Controller, ControllerConfig, Vec2};
use groupnav_ros::core::{NodeCore, Safety};
use groupnav_ros::dds::{self, PeopleSource, PoseSource, Wiring, ros_name};
use groupnav_ros::msgs::{Point, Pose, PoseArray, PoseStamped, Quaternion, RosType, Time, Twist};
use ros2_client::{Context, ContextOptions, MessageTypeName, NodeName, NodeOptions, QosProfile};

fn qos() -> QosProfile {
    QosProfile::publisher_default().reliability_reliable(ros2_client::qos::WhenFull::DEFAULT)
}

#[test]
fn commands_come_back_and_it_fails_safe() {
    // A domain of its own, so parallel test runs on one host do not meet.
    let domain = 40 + (std::process::id() % 100) as u16;
    let choice = eval::Choice::parse("straight", &EnvConfig::paper()).unwrap();
    let ctl = Controller::new(
        choice,
        EnvConfig::paper(),
        Vec2::ZERO,
        ControllerConfig::default(),
    )
    .unwrap();
    let core = NodeCore::new(ctl, Safety::default(), None);
    let wiring = Wiring {
        domain_id: domain,
        node: "groupnav_test".to_owned(),
        namespace: "/".to_owned(),
        pose: ("/robot_pose".to_owned(), PoseSource::Pose),
        people: ("/people".to_owned(), PeopleSource::PoseArray),
        goal: "/goal_pose".to_owned(),
        cmd_vel: "/cmd_vel".to_owned(),
        rate_hz: 20.0,
        lockstep: false,
    };
    let stop = Arc::new(AtomicBool::new(false));
    let node = {
        let stop = stop.clone();
        std::thread::spawn(move || dds::run(core, &wiring, stop, None))
    };

    let ctx = Context::with_options(ContextOptions::new().domain_id(domain)).unwrap();
    let mut peer = ctx
        .new_node(
            NodeName::new("/", "peer").unwrap(),
            NodeOptions::new().enable_rosout(false),
        )
        .unwrap();
    let topic = |peer: &mut ros2_client::Node, name: &str, ty: (&str, &str)| {
        peer.create_topic(
            &ros_name(name).unwrap(),
            MessageTypeName::new(ty.0, ty.1),
            &qos(),
        )
        .unwrap()
    };
    let t_pose = topic(&mut peer, "/robot_pose", PoseStamped::TYPE);
    let t_goal = topic(&mut peer, "/goal_pose", PoseStamped::TYPE);
    let t_people = topic(&mut peer, "/people", PoseArray::TYPE);
    let t_cmd = topic(&mut peer, "/cmd_vel", Twist::TYPE);
    let pose_pub = peer.create_publisher::<PoseStamped>(&t_pose, None).unwrap();
    let goal_pub = peer.create_publisher::<PoseStamped>(&t_goal, None).unwrap();
    let people_pub = peer.create_publisher::<PoseArray>(&t_people, None).unwrap();
    let cmd_sub = peer.create_subscription::<Twist>(&t_cmd, None).unwrap();

    let stamped = |t: f64, x: f64, y: f64| {
        let mut p = PoseStamped::default();
        p.header.stamp = Time::from_seconds(t);
        p.header.frame_id = "map".to_owned();
        p.pose.position = Point { x, y, z: 0.0 };
        p.pose.orientation = Quaternion::from_yaw(std::f64::consts::FRAC_PI_2);
        p
    };
    let start = Instant::now();
    let mut commands: Vec<(f64, Twist)> = Vec::new();
    let mut t = 1.0;
    // Sensing for 4 s (discovery takes a moment), silence for 1.5 s, sensing again until
    // the node is stopped while it drives.
    while start.elapsed() < Duration::from_secs(7) {
        let at = start.elapsed().as_secs_f64();
        let sensing = !(4.0..5.5).contains(&at);
        if sensing {
            t += 0.05;
            goal_pub.publish(stamped(t, 0.0, 4.0)).unwrap();
            pose_pub.publish(stamped(t, 0.0, -4.0)).unwrap();
            let mut people = PoseArray::default();
            people.header.stamp = Time::from_seconds(t);
            people.poses = vec![Pose {
                position: Point {
                    x: 3.0,
                    y: 0.0,
                    z: 0.0,
                },
                ..Pose::default()
            }];
            people_pub.publish(people).unwrap();
        }
        while let Ok(Some((twist, _))) = cmd_sub.take() {
            commands.push((start.elapsed().as_secs_f64(), twist));
        }
        std::thread::sleep(Duration::from_millis(50));
    }
    // Stopped while driving; read while it shuts down (its last messages must arrive while
    // its participant still exists).
    stop.store(true, Ordering::Relaxed);
    let deadline = Instant::now() + Duration::from_millis(450);
    while Instant::now() < deadline {
        while let Ok(Some((twist, _))) = cmd_sub.take() {
            commands.push((start.elapsed().as_secs_f64(), twist));
        }
        std::thread::sleep(Duration::from_millis(20));
    }
    node.join().unwrap().unwrap();
    // Facing +y with the goal ahead: the straight robot's 1 m/s × 0.5, forward in the body
    // frame.
    let driving = commands
        .iter()
        .filter(|(_, c)| (c.linear.x - 0.5).abs() < 1e-9 && c.linear.y.abs() < 1e-9)
        .count();
    assert!(
        driving > 5,
        "{} commands, {driving} forward: {commands:?}",
        commands.len()
    );
    let forward = |c: &Twist| c.linear.x > 0.4;
    // After the sensing stops (4 s) and the timeout (0.5 s): zero only.
    let silent: Vec<&Twist> = commands
        .iter()
        .filter(|(at, _)| (4.7..5.5).contains(at))
        .map(|(_, c)| c)
        .collect();
    assert!(
        !silent.is_empty() && silent.iter().all(|c| **c == Twist::default()),
        "{commands:?}"
    );
    // Driving again when sensing resumes, until the stop; then a zero command last.
    assert!(
        commands.iter().any(|(at, c)| *at > 6.0 && forward(c)),
        "{commands:?}"
    );
    assert_eq!(
        commands.last().unwrap().1,
        Twist::default(),
        "zero on shutdown: {:?}",
        &commands[commands.len().saturating_sub(4)..]
    );
}
