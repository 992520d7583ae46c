"""The paper's group crossing as a Gymnasium environment, and the scenario suite's scenes
with walls (``scenario="narrow_doorway"``, ``groupnav/Scenario-v0``).

Observation (``observation="joint"``, the default): a ``Box(max_humans, 14)`` float32
array (bounds ±1000), one row per pedestrian slot: the 13 robot-centric joint-state features CrowdNav's
``rotate`` computes (``dg, v_pref, θ, vx, vy, r`` of the robot, then the pedestrian's
``px, py, vx, vy, r, d, r + r_robot`` in the robot's frame), then a mask (1 for a real
pedestrian, 0 for padding). That is exactly what the shipped networks read.
``observation="flat"``: the same values as one ``Box(max_humans · 14)`` vector, for
libraries whose default policies take vectors (Stable-Baselines3's ``MlpPolicy``).
``observation="raw"``: a ``Dict`` of world-frame states, ``robot`` (9: px, py, vx, vy,
radius, gx, gy, v_pref, theta) and ``humans`` (max_humans × 5: px, py, vx, vy, radius).

Actions (``actions="discrete"``): ``Discrete(81)``, index 0 stops and index
``1 + 5·k + i`` moves at speed ``s_i = (e^((i+1)/5) − 1)/(e − 1)·v_pref`` towards heading
``k·π/8`` in the world frame (CrowdNav's order). ``actions="continuous"``: a
``Box(-v_pref, v_pref, (2,))`` holonomic velocity, clipped to the robot's speed.

Episodes: ``reset(seed=s)`` starts the scene seed ``s`` at episode 0 and every later
``reset()`` the next episode, so the i-th episode after ``reset(seed=s)`` is trial i of
``cargo xtask eval --seed s``; ``options={"episode": i}`` jumps to trial i. A collision
or success terminates; the time limit truncates.

Info: ``trial`` (the episode's index under its seed), ``seed``, ``time``, ``outcome``
(``None`` or the outcome's name: ``success``, ``collision``, ``timeout``,
``non_finite``, ``invalid_action``), the reward's terms and, once the episode is over,
``metrics`` (``cargo xtask eval``'s per-trial metrics). The key ``episode`` is left to
Gymnasium's ``RecordEpisodeStatistics`` and Stable-Baselines3's ``Monitor``.

Scenarios (``scenario=NAME``, a suite name from ``groupnav.shipped.scenarios()`` or a
scenario file): the scene's own pedestrians (``setting`` and ``humans`` do not apply);
pedestrians not in the scene yet (late starts, empty slots) are left out of the rows;
``observation="raw"`` adds ``walls``, the ``(n, 4)`` wall segments ``[x1, y1, x2, y2]``;
``reset()``'s info carries ``walls`` too, and a collision's info says what was ``hit``
(``pedestrian`` or ``wall``). By default the joint observation holds no walls: the paper's
networks cannot see them (``docs/scenarios.md``). ``max_walls=K`` (``K > 0``) makes it
``wall-rows/1``, what a wall-aware network (``groupnav-walls``) reads: ``max_humans`` rows
of the nearest present pedestrians (they may be fewer than the scene's), then ``K`` rows
of the nearest 1 m wall pieces within 4 m, ``Box(max_humans + K, 14)`` in all
(``docs/policy.md``); :meth:`groupnav.Policy.act` takes it as it is.

An environment pickles as its constructor's arguments and its place in its seed's
episodes (``AsyncVectorEnv``, ``SubprocVecEnv``): the copy must be ``reset()`` before it
steps.
"""

from __future__ import annotations

import os
from typing import Any

import gymnasium as gym
import numpy as np
from gymnasium import spaces

from ._groupnav import HUMAN_STATE_LEN, JOINT_STATE_LEN, ROBOT_STATE_LEN, EnvCore

ROW = JOINT_STATE_LEN + 1
#: Bound of every observation value (m, m/s, rad): far beyond any world's extent.
BOUND = 1.0e3
_SETTINGS = ("single", "stochastic", "none")


def _count(name: str, value: Any) -> int:
    """A count argument as an int, or a ``ValueError`` that names it."""
    if isinstance(value, bool) or not isinstance(value, (int, np.integer)) or value < 0:
        raise ValueError(f"{name} = {value!r}: expected an integer >= 0")
    return int(value)


def _config_path(config: Any) -> str:
    """A config file's path (``os.PathLike`` or ``str``), or a ``TypeError`` naming it."""
    try:
        return os.fspath(config)
    except TypeError:
        raise TypeError(f"config = {config!r}: expected a path to a TOML file") from None


class GroupCrossingEnv(gym.Env):
    """One robot among pedestrian groups, in the paper's world by default."""

    metadata = {"render_modes": ["rgb_array"], "render_fps": 4}

    def __init__(
        self,
        setting: str = "stochastic",
        humans: int = 10,
        world: str = "paper",
        config: str | None = None,
        actions: str = "discrete",
        observation: str = "joint",
        max_humans: int | None = None,
        render_mode: str | None = None,
        scenario: str | None = None,
        max_walls: int = 0,
    ) -> None:
        if setting not in _SETTINGS:
            raise ValueError(f"setting = {setting!r}: expected one of {_SETTINGS}")
        if actions not in ("discrete", "continuous"):
            raise ValueError(f"actions = {actions!r}: expected 'discrete' or 'continuous'")
        if observation not in ("joint", "flat", "raw"):
            raise ValueError(f"observation = {observation!r}: expected 'joint', 'flat' or 'raw'")
        if render_mode not in (None, "rgb_array"):
            raise ValueError(f"render_mode = {render_mode!r}: expected None or 'rgb_array'")
        self.render_mode = render_mode
        self._kwargs = dict(
            setting=setting, humans=humans, world=world, config=config, actions=actions,
            observation=observation, max_humans=max_humans, render_mode=render_mode,
            scenario=scenario, max_walls=max_walls,
        )
        if scenario is not None and not isinstance(scenario, (str, os.PathLike)):
            raise TypeError(f"scenario = {scenario!r}: expected a suite name or a .toml path")
        self._core = EnvCore(
            world=world,
            config=None if config is None else _config_path(config),
            setting=None if scenario is not None else setting,
            humans=None if scenario is not None else _count("humans", humans),
            max_humans=None if max_humans is None else _count("max_humans", max_humans),
            scenario=None if scenario is None else os.fspath(scenario),
            max_walls=_count("max_walls", max_walls),
        )
        self._walls = self._core.walls()
        self._observation = observation
        self._discrete = actions == "discrete"
        rows = self._core.rows + self._core.wall_rows
        slots = self._core.slots
        v = self._core.v_pref
        if self._discrete:
            self.action_space = spaces.Discrete(self._core.n_actions)
        else:
            self.action_space = spaces.Box(-v, v, shape=(2,), dtype=np.float32)
        if observation == "joint":
            self.observation_space = spaces.Box(-BOUND, BOUND, shape=(rows, ROW), dtype=np.float32)
        elif observation == "flat":
            self.observation_space = spaces.Box(-BOUND, BOUND, shape=(rows * ROW,), dtype=np.float32)
        else:
            parts: dict[str, spaces.Space[Any]] = {
                "robot": spaces.Box(-BOUND, BOUND, shape=(ROBOT_STATE_LEN,), dtype=np.float32),
                "humans": spaces.Box(-BOUND, BOUND, shape=(slots, HUMAN_STATE_LEN), dtype=np.float32),
            }
            if len(self._walls):
                parts["walls"] = spaces.Box(-BOUND, BOUND, shape=self._walls.shape, dtype=np.float32)
            self.observation_space = spaces.Dict(parts)
        self._scene_seed: int | None = None
        self._episode = -1
        self._started = False

    def __getstate__(self) -> dict[str, Any]:
        return {
            "kwargs": self._kwargs,
            "scene_seed": self._scene_seed,
            "episode": self._episode,
            "np_random": self._np_random,
        }

    def __setstate__(self, state: dict[str, Any]) -> None:
        GroupCrossingEnv.__init__(self, **state["kwargs"])
        self._scene_seed = state["scene_seed"]
        self._episode = state["episode"]
        self._np_random = state["np_random"]

    @property
    def setting(self) -> str:
        """The setting's name, e.g. ``stochastic/10``, or the scenario's."""
        return self._core.setting

    @property
    def walls(self) -> np.ndarray:
        """The scene's wall segments, ``(n, 4)`` float32 ``[x1, y1, x2, y2]`` (world frame;
        zero rows in the paper's open plane)."""
        return self._walls.copy()

    def world_state(self) -> tuple[tuple[float, float, float, float], tuple[float, float], np.ndarray]:
        """The world-frame state as a tracker would give it (float64): the robot's
        ``(px, py, vx, vy)``, its goal ``(gx, gy)`` and the pedestrians' ``(n, 4)``
        ``[px, py, vx, vy]``: :meth:`groupnav.Policy.command`'s arguments."""
        return self._core.world_state()

    @property
    def done(self) -> bool:
        """Whether the current episode has ended (``reset()`` starts the next)."""
        return self._core.done

    def action_velocities(self) -> np.ndarray:
        """The discrete actions' velocities, ``(81, 2)`` in m/s (world frame)."""
        return self._core.action_velocities()

    def _obs(self) -> Any:
        if self._observation != "raw":
            out = np.empty((self._core.rows + self._core.wall_rows, ROW), dtype=np.float32)
            self._core.observe(out)
            return out if self._observation == "joint" else out.reshape(-1)
        robot = np.empty(ROBOT_STATE_LEN, dtype=np.float32)
        humans = np.empty((self._core.slots, HUMAN_STATE_LEN), dtype=np.float32)
        self._core.observe_raw(robot, humans)
        if len(self._walls):
            return {"robot": robot, "humans": humans, "walls": self._walls.copy()}
        return {"robot": robot, "humans": humans}

    def render(self):
        """With ``render_mode="rgb_array"``: the current state drawn by groupnav's renderer
        (``cargo xtask render``'s frames), a ``(620, 600, 3)`` uint8 array."""
        if self.render_mode is None:
            return None
        return self._core.render(600, 620)

    def reset(self, *, seed: int | None = None, options: dict[str, Any] | None = None):
        super().reset(seed=seed)
        options = options or {}
        unknown = set(options) - {"episode"}
        if unknown:
            raise ValueError(f"unknown reset options {sorted(unknown)}: only 'episode' is known")
        if seed is not None:
            if seed < 0:
                raise ValueError(f"seed = {seed}: must be >= 0")
            self._scene_seed = int(seed)
            self._episode = -1
        elif self._scene_seed is None:
            self._scene_seed = int(self.np_random.integers(2**62))
        if "episode" in options:
            episode = int(options["episode"])
            if episode < 0:
                raise ValueError(f"options['episode'] = {episode}: must be >= 0")
            self._episode = episode
        else:
            self._episode += 1
        self._core.reset(self._scene_seed, self._episode)
        self._started = True
        return self._obs(), self._core.info()

    def step(self, action):
        if self._discrete:
            if type(action) is not int and not isinstance(action, np.integer):
                a = np.asarray(action)
                if a.shape != () or not np.issubdtype(a.dtype, np.integer):
                    raise TypeError(
                        f"action {action!r}: expected one integer in 0..{self.action_space.n - 1}"
                    )
            reward, outcome = self._core.step(int(action))
        else:
            a = np.asarray(action, dtype=np.float64)
            if a.shape != (2,):
                raise ValueError(f"action has shape {a.shape}, expected (2,): (vx, vy) in m/s")
            reward, outcome = self._core.step_velocity(float(a[0]), float(a[1]))
        terminated = outcome is not None and outcome != "timeout"
        truncated = outcome == "timeout"
        return self._obs(), float(reward), terminated, truncated, self._core.info()


class ScenarioEnv(GroupCrossingEnv):
    """A scene of the scenario suite (``groupnav/Scenario-v0``): ``scenario`` names it
    (``groupnav.shipped.scenarios()``) or is a scenario file; the other arguments as
    :class:`GroupCrossingEnv`'s (the scene brings its own pedestrians and world)."""

    def __init__(
        self,
        scenario: str = "narrow_doorway",
        actions: str = "discrete",
        observation: str = "joint",
        max_humans: int | None = None,
        render_mode: str | None = None,
        max_walls: int = 0,
    ) -> None:
        super().__init__(
            actions=actions, observation=observation, max_humans=max_humans,
            render_mode=render_mode, scenario=scenario, max_walls=max_walls,
        )

    def __setstate__(self, state: dict[str, Any]) -> None:
        kwargs = dict(state["kwargs"])
        for unused in ("setting", "humans", "world", "config"):
            kwargs.pop(unused, None)
        ScenarioEnv.__init__(self, **kwargs)
        self._scene_seed = state["scene_seed"]
        self._episode = state["episode"]
        self._np_random = state["np_random"]
