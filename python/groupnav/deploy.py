"""The paper's hardware path (Section V): poses from motion capture, velocities estimated
from them, the policy's ``(vx, vy)`` sent to the robot at a fraction of its speed.

    controller = groupnav.deploy.Controller("models/group_aware.safetensors", goal=(0, 4))
    while running:
        vx, vy = controller.update(t, robot_pose, {track_id: (x, y), ...})
        robot.send_velocity(vx, vy)

How it estimates what the policy observes (`docs/python.md`, "Deployment"):

- **Pedestrian velocities**: finite differences of consecutive timestamped positions of
  the same track, ``(p_t − p_prev)/(t − t_prev)``, smoothed by an exponential moving
  average ``v ← α·v + (1 − α)·v_fd`` (``smoothing = α``, 0 by default: plain
  differences, which reproduce the simulator's velocities, as its positions move by
  them).
- **A pedestrian that appears** has velocity 0 until its second pose. **One that
  disappears** leaves the observation at once; its track is kept ``forget_after``
  seconds, so that a short dropout continues the differences, and is then forgotten.
- **A repeated (or earlier) timestamp** changes no estimate: the same command as the last
  one is returned.
- **The robot's own velocity** is the last unscaled policy command (what the environment
  puts in the observation: the holonomic robot moves at its action), so the observation
  stays in the frame the policy was trained in, whatever ``speed_scale`` the robot runs at.
- More pedestrians than the network reads: the nearest ones.
- The command sent is the policy's velocity times ``speed_scale`` (the paper: 0.5).
"""

from __future__ import annotations

import os
from dataclasses import dataclass
from typing import Any, Mapping

import numpy as np

from ._groupnav import ControllerCore
from .policy import Policy, polylines


@dataclass(frozen=True)
class Track:
    """A pedestrian track's last estimate."""

    t: float
    position: np.ndarray
    velocity: np.ndarray


class Controller:
    """Turns timestamped poses into velocity commands (see the module doc).

    The rules are ``groupnav_deploy::Controller``'s, in Rust, the very code the ROS 2 node
    ``groupnav-ros`` runs: this class only maps track ids to numbers."""

    def __init__(
        self,
        model: Policy | str | os.PathLike,
        goal,
        speed_scale: float = 0.5,
        smoothing: float = 0.0,
        forget_after: float = 1.0,
        world: str = "paper",
        walls=None,
    ) -> None:
        self.policy = model if isinstance(model, Policy) else Policy.load(model, world=world)
        goal = np.asarray(goal, dtype=np.float64).reshape(2)
        self._core = ControllerCore(
            self.policy._core, (float(goal[0]), float(goal[1])), float(speed_scale),
            float(smoothing), float(forget_after),
        )
        self._ids: dict[Any, int] = {}
        if walls is not None:
            self.set_walls(walls)

    def update(self, t: float, robot_pose, pedestrian_poses) -> tuple[float, float]:
        """The command for the poses seen at time ``t`` (s): the robot's ``(x, y)`` or
        ``(x, y, theta)``, and the pedestrians as ``{track_id: (x, y)}`` or a ``(k, 2)``
        array (row i is track i)."""
        robot = np.asarray(robot_pose, dtype=np.float64).reshape(-1)[:2]
        seen = []
        for track_id, p in _as_mapping(pedestrian_poses).items():
            p = np.asarray(p, dtype=np.float64).reshape(2)
            number = self._ids.setdefault(track_id, len(self._ids))
            seen.append((number, float(p[0]), float(p[1])))
        return self._core.update(float(t), (float(robot[0]), float(robot[1])), seen)

    def set_goal(self, goal) -> None:
        """A new goal; tracks and the robot's velocity stay."""
        g = np.asarray(goal, dtype=np.float64).reshape(2)
        self._core.set_goal((float(g[0]), float(g[1])))

    def set_walls(self, walls) -> None:
        """The static map in the world frame (``Policy.command``'s ``walls``: segments or
        polylines), for a model that sees walls."""
        self._core.set_walls(polylines(walls))

    @property
    def tracks(self) -> dict[Any, Track]:
        """The kept tracks, by the ids given."""
        by_number = {n: k for k, n in self._ids.items()}
        return {
            by_number[n]: Track(t, np.array([x, y]), np.array([vx, vy]))
            for n, t, x, y, vx, vy in self._core.tracks()
        }


def _as_mapping(poses) -> Mapping[Any, Any]:
    if isinstance(poses, Mapping):
        return poses
    a = np.asarray(poses, dtype=np.float64)
    if a.size == 0:
        return {}
    if a.ndim != 2 or a.shape[1] != 2:
        raise ValueError(f"pedestrian poses have shape {a.shape}, expected (k, 2) or a dict")
    return {i: a[i] for i in range(len(a))}


def pose_log(model: str | os.PathLike, setting: str = "single", humans: int = 10, seed: int = 0,
             episode: int = 0) -> tuple[list[dict], list[tuple[float, float]]]:
    """A pose log of one simulated episode driven by ``model`` (its commands from the
    environment's own states), and the commands the environment executed."""
    from .env import GroupCrossingEnv

    policy = Policy.load(model)
    env = GroupCrossingEnv(setting=setting, humans=humans, actions="continuous")
    env.reset(seed=seed, options={"episode": episode})
    core = env._core
    log, commands = [], []
    t = 0.0
    while True:
        robot, goal, peds = core.world_state()
        log.append({"t": t, "robot": robot[:2], "goal": goal, "pedestrians": peds[:, :2].copy()})
        v = policy.command(robot, goal, peds)
        commands.append(v)
        _, _, terminated, truncated, info = env.step(np.array(v))
        t = info["time"]
        if terminated or truncated:
            return log, commands


def drift(model: str | os.PathLike, noise: float, episodes: int = 5, seed: int = 0,
          smoothing: float = 0.0) -> dict[str, float]:
    """Replays pose logs of ``episodes`` simulated episodes with Gaussian position noise
    (σ = ``noise`` m) through a ``Controller`` (speed scale 1): the share of steps whose
    command equals the environment's, and the mean and max command difference (m/s)."""
    rng = np.random.default_rng(seed)
    same, diffs = 0, []
    for e in range(episodes):
        log, commands = pose_log(model, seed=seed, episode=e)
        ctl = Controller(model, goal=log[0]["goal"], speed_scale=1.0, smoothing=smoothing)
        for entry, want in zip(log, commands):
            noisy = entry["pedestrians"] + rng.normal(0.0, noise, entry["pedestrians"].shape)
            robot = np.asarray(entry["robot"]) + rng.normal(0.0, noise, 2)
            got = ctl.update(entry["t"], robot, noisy)
            d = float(np.hypot(got[0] - want[0], got[1] - want[1]))
            same += d == 0.0
            diffs.append(d)
    return {"noise_m": noise, "steps": len(diffs), "same_share": same / len(diffs),
            "mean_diff_mps": float(np.mean(diffs)), "max_diff_mps": float(np.max(diffs))}


if __name__ == "__main__":
    import json
    import sys

    model = sys.argv[1] if len(sys.argv) > 1 else "models/group_aware.safetensors"
    for sigma in (0.0, 0.005, 0.01, 0.02, 0.05):
        for alpha in (0.0, 0.5):
            print(json.dumps({**drift(model, sigma, smoothing=alpha), "smoothing": alpha}))
