"""`groupnav-ros` on the wire against an independent DDS implementation: Eclipse Cyclone DDS
(its Python binding) plays the robot, its tracker and RViz, and reads `cmd_vel`. The node's
commands must be `groupnav.deploy.Controller`'s for the same poses, in the robot's body frame;
it must stop when the robot's pose stops coming and when it is shut down."""

# No `from __future__ import annotations`: Cyclone resolves the IDL field types at run time;
# they are its runtime type markers (t.sequence[...], t.array[...]), which mypy cannot read.
# mypy: disable-error-code="type-arg,assignment,arg-type,valid-type"


import math
import os
import signal
import subprocess
import time
from dataclasses import dataclass, field
from pathlib import Path

import pytest

from conftest import ROOT
from groupnav import deploy

dds = pytest.importorskip("cyclonedds")
from cyclonedds.core import Policy, Qos  # noqa: E402
from cyclonedds.domain import DomainParticipant  # noqa: E402
from cyclonedds.idl import IdlStruct  # noqa: E402
from cyclonedds.idl import types as t  # noqa: E402
from cyclonedds.pub import DataWriter  # noqa: E402
from cyclonedds.sub import DataReader  # noqa: E402
from cyclonedds.topic import Topic  # noqa: E402

MODEL = ROOT / "models/group_aware.safetensors"

# Discovery by unicast on the loopback, multicast off: the test needs no multicast route
# (a container or CI host may have none). rustdds announces itself to the localhost's
# well-known discovery ports by default; Cyclone is told to do the same.
os.environ.setdefault("CYCLONEDDS_URI", (
    "<CycloneDDS><Domain Id='any'><General><Interfaces>"
    "<NetworkInterface address='127.0.0.1'/></Interfaces>"
    "<AllowMulticast>false</AllowMulticast></General>"
    "<Discovery><ParticipantIndex>auto</ParticipantIndex>"
    "<Peers><Peer address='127.0.0.1'/></Peers></Discovery></Domain></CycloneDDS>"
))


def binary() -> Path:
    """The node: `$GROUPNAV_ROS`, or the workspace's build (CI builds it first)."""
    if os.environ.get("GROUPNAV_ROS"):
        return Path(os.environ["GROUPNAV_ROS"])
    for profile in ("debug", "release"):
        path = ROOT / "target" / profile / "groupnav-ros"
        if path.exists():
            return path
    pytest.skip("groupnav-ros is not built (cargo build -p groupnav-ros)")


# The standard messages, with ROS 2's DDS type names.
@dataclass
class Time(IdlStruct, typename="builtin_interfaces::msg::dds_::Time_"):
    sec: t.int32
    nanosec: t.uint32


@dataclass
class Header(IdlStruct, typename="std_msgs::msg::dds_::Header_"):
    stamp: Time
    frame_id: str


@dataclass
class Point(IdlStruct, typename="geometry_msgs::msg::dds_::Point_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Vector3(IdlStruct, typename="geometry_msgs::msg::dds_::Vector3_"):
    x: t.float64
    y: t.float64
    z: t.float64


@dataclass
class Quaternion(IdlStruct, typename="geometry_msgs::msg::dds_::Quaternion_"):
    x: t.float64
    y: t.float64
    z: t.float64
    w: t.float64


@dataclass
class Pose(IdlStruct, typename="geometry_msgs::msg::dds_::Pose_"):
    position: Point
    orientation: Quaternion


@dataclass
class PoseStamped(IdlStruct, typename="geometry_msgs::msg::dds_::PoseStamped_"):
    header: Header
    pose: Pose


@dataclass
class PoseArray(IdlStruct, typename="geometry_msgs::msg::dds_::PoseArray_"):
    header: Header
    poses: t.sequence[Pose]


@dataclass
class Twist(IdlStruct, typename="geometry_msgs::msg::dds_::Twist_"):
    linear: Vector3
    angular: Vector3


@dataclass
class PoseWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::PoseWithCovariance_"):
    pose: Pose
    covariance: t.array[t.float64, 36]


@dataclass
class TwistWithCovariance(IdlStruct, typename="geometry_msgs::msg::dds_::TwistWithCovariance_"):
    twist: Twist
    covariance: t.array[t.float64, 36]


@dataclass
class Odometry(IdlStruct, typename="nav_msgs::msg::dds_::Odometry_"):
    header: Header
    child_frame_id: str
    pose: PoseWithCovariance
    twist: TwistWithCovariance


@dataclass
class Person(IdlStruct, typename="people_msgs::msg::dds_::Person_"):
    name: str
    position: Point
    velocity: Point
    reliability: t.float64
    tagnames: t.sequence[str] = field(default_factory=list)
    tags: t.sequence[str] = field(default_factory=list)


@dataclass
class People(IdlStruct, typename="people_msgs::msg::dds_::People_"):
    header: Header
    people: t.sequence[Person]


def header(now: float) -> Header:
    return Header(Time(int(now), int((now - int(now)) * 1e9)), "map")


def pose(x: float, y: float, yaw: float) -> Pose:
    return Pose(Point(x, y, 0.0), Quaternion(0.0, 0.0, math.sin(yaw / 2), math.cos(yaw / 2)))


YAW = math.pi / 2  # the robot faces +y, towards its goal
ROBOT, GOAL = (0.0, -4.0), (0.0, 4.0)
PEOPLE = [(1.0, -2.0), (-1.5, 0.5), (0.5, 1.5)]


class Peer:
    """The robot's side of the wire on domain `domain`."""

    def __init__(self, domain: int, odometry: bool = False) -> None:
        self.dp = DomainParticipant(domain)
        reliable = Qos(Policy.Reliability.Reliable(max_blocking_time=100_000_000))
        self.odometry = odometry
        pose_type = Odometry if odometry else PoseStamped
        people_type = People if odometry else PoseArray
        self.pose = DataWriter(self.dp, Topic(self.dp, "rt/robot_pose", pose_type), qos=reliable)
        self.people = DataWriter(self.dp, Topic(self.dp, "rt/people", people_type), qos=reliable)
        self.goal = DataWriter(self.dp, Topic(self.dp, "rt/goal_pose", PoseStamped), qos=reliable)
        self.cmd = DataReader(self.dp, Topic(self.dp, "rt/cmd_vel", Twist), qos=reliable)
        self.start = time.monotonic()
        self.received: list[tuple[float, Twist]] = []

    def now(self) -> float:
        return time.monotonic() - self.start

    def send(self, now: float, with_pose: bool = True) -> None:
        self.goal.write(PoseStamped(header(now), pose(*GOAL, 0.0)))
        if with_pose:
            if self.odometry:
                zeros = [0.0] * 36
                self.pose.write(Odometry(header(now), "base_link",
                                         PoseWithCovariance(pose(*ROBOT, YAW), zeros),
                                         TwistWithCovariance(Twist(Vector3(0, 0, 0), Vector3(0, 0, 0)), zeros)))
            else:
                self.pose.write(PoseStamped(header(now), pose(*ROBOT, YAW)))
        if self.odometry:
            people = [Person(f"p{k}", Point(x, y, 0.0), Point(0.0, 0.0, 0.0), 1.0)
                      for k, (x, y) in enumerate(PEOPLE)]
            self.people.write(People(header(now), people))
        else:
            self.people.write(PoseArray(header(now), [pose(x, y, 0.0) for x, y in PEOPLE]))

    def read(self) -> None:
        for twist in self.cmd.take(N=100):
            # The writer's going away arrives as an invalid sample (no data): not a command.
            if isinstance(twist, Twist):
                self.received.append((self.now(), twist))

    def run(self, seconds: float, with_pose: bool = True, until=None) -> None:
        end = self.now() + seconds
        while self.now() < end:
            self.send(self.now() + 1.0, with_pose)
            self.read()
            if until is not None and until():
                return
            time.sleep(0.1)


def start_node(domain: int, *extra: str) -> subprocess.Popen:
    env = {**os.environ, "ROS_DOMAIN_ID": str(domain)}
    return subprocess.Popen(
        [str(binary()), "--model", str(MODEL), "--rate", "10", *extra],
        cwd=ROOT, env=env, stderr=subprocess.PIPE, text=True,
    )


def stop_node(node: subprocess.Popen, peer: Peer) -> str:
    node.send_signal(signal.SIGINT)
    end = time.monotonic() + 5.0
    while node.poll() is None and time.monotonic() < end:
        peer.read()
        time.sleep(0.05)
    peer.read()
    if node.poll() is None:
        node.kill()
        pytest.fail("groupnav-ros did not stop within 5 s of SIGINT")
    return node.stderr.read() if node.stderr else ""


def expected_commands(n: int) -> list[tuple[float, float]]:
    """The Python controller's first `n` commands for the static scene, in the body frame
    (a static scene: every update sees the same poses; only the robot's own remembered
    velocity changes from one to the next)."""
    ctl = deploy.Controller(MODEL, goal=GOAL, speed_scale=0.5)
    out = []
    for k in range(n):
        vx, vy = ctl.update(1.0 + 0.1 * k, ROBOT, dict(enumerate(PEOPLE)))
        s, c = math.sin(YAW), math.cos(YAW)
        out.append((c * vx + s * vy, -s * vx + c * vy))
    return out


def check_recording(path: Path, peer: Peer, odometry: bool) -> None:
    """The node's recording, read by the `mcap` package and decoded by `mcap-ros2-support`
    from the schemas it carries: every input topic with its ROS 2 type, and the commands
    it sent, the ones Cyclone received among them, ending with the shutdown's zero."""
    from mcap.reader import make_reader
    from mcap_ros2.decoder import DecoderFactory

    with open(path, "rb") as f:
        reader = make_reader(f, decoder_factories=[DecoderFactory()])
        by_topic: dict[str, list] = {}
        types = {}
        for schema, channel, _message, decoded in reader.iter_decoded_messages():
            by_topic.setdefault(channel.topic, []).append(decoded)
            assert schema is not None, channel.topic
            types[channel.topic] = schema.name
    assert types["/cmd_vel"] == "geometry_msgs/msg/Twist"
    assert types["/robot_pose"] == ("nav_msgs/msg/Odometry" if odometry else "geometry_msgs/msg/PoseStamped")
    assert types["/people"] == ("people_msgs/msg/People" if odometry else "geometry_msgs/msg/PoseArray")
    assert types["/goal_pose"] == "geometry_msgs/msg/PoseStamped"
    people = by_topic["/people"][-1]
    points = [p.position for p in (people.people if odometry else people.poses)]
    assert [(q.x, q.y) for q in points] == PEOPLE
    sent = [(c.linear.x, c.linear.y) for c in by_topic["/cmd_vel"]]
    received = {(c.linear.x, c.linear.y) for _, c in peer.received}
    assert received <= set(sent)
    assert sent[-1] == (0.0, 0.0)


def collapse(xs: list[tuple[float, float]]) -> list[tuple[float, float]]:
    out: list[tuple[float, float]] = []
    for x in xs:
        if not out or max(abs(x[0] - out[-1][0]), abs(x[1] - out[-1][1])) > 1e-9:
            out.append(x)
    return out


@pytest.mark.parametrize("odometry", [False, True], ids=["pose+posearray", "odometry+people"])
def test_the_node_drives_as_the_python_controller_and_fails_safe(odometry, tmp_path):
    domain = 60 + (os.getpid() + odometry) % 100
    recording = tmp_path / "run.mcap"
    extra = ["--pose-type", "odometry", "--people-type", "people"] if odometry else []
    node = start_node(domain, *extra, "--record", str(recording))
    try:
        peer = Peer(domain, odometry)

        def moving() -> int:
            return sum(1 for _, c in peer.received if c.linear.x != 0.0 or c.linear.y != 0.0)

        # Discovery, then commands: at least 12 that move the robot.
        peer.run(20.0, until=lambda: moving() >= 12)
        assert moving() >= 12, f"{len(peer.received)} commands, {moving()} moving"
        sent = [(c.linear.x, c.linear.y) for _, c in peer.received
                if c.linear.x != 0.0 or c.linear.y != 0.0]
        assert all(c.angular.z == 0.0 for _, c in peer.received)
        got = collapse(sent)
        # On a loaded machine the peer may see the node's first command late or not at all:
        # the sequence it saw must be the controller's from wherever it starts.
        every = collapse(expected_commands(len(sent) + 10))
        start = next((k for k, c in enumerate(every) if max(abs(c[0] - got[0][0]), abs(c[1] - got[0][1])) <= 1e-9), 0)
        assert start <= 2, f"the first command seen is the controller's command {start}"
        want = every[start : start + len(got)]
        assert len(got) == len(want)
        assert [x for c in got for x in c] == pytest.approx([x for c in want for x in c], abs=1e-9)
        # No robot pose: zero after the 0.5 s timeout.
        mark = peer.now()
        peer.run(1.5, with_pose=False)
        late = [c for at, c in peer.received if at > mark + 0.8]
        assert late and all(c.linear.x == 0.0 and c.linear.y == 0.0 for c in late), [
            (round(at - mark, 2), c.linear.x) for at, c in peer.received[-10:]]
        # The pose back: driving again; then shut down while driving: zero last.
        mark = peer.now()
        peer.run(10.0, until=lambda: any(at > mark and c.linear.x != 0.0 for at, c in peer.received))
        assert any(at > mark and c.linear.x != 0.0 for at, c in peer.received)
        log = stop_node(node, peer)
        last = peer.received[-1][1]
        assert (last.linear.x, last.linear.y) == (0.0, 0.0), log
        assert node.returncode == 0, log
        assert "zero command: no robot pose" in log
        check_recording(recording, peer, odometry)
    finally:
        if node.poll() is None:
            node.kill()
