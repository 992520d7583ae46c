"""PySocialForce 1.1.2's ``Simulator`` on groupnav's simulator: change one import line.

    # import pysocialforce as psf
    from groupnav import socialforce as psf
    sim = psf.Simulator(state, groups=groups, obstacles=obstacles)
    sim.step(50)
    states, group_states = sim.get_states()

``profile="pysocialforce"`` (the default) computes what PySocialForce 1.1.2 computes,
quirks included (``docs/socialforce.md``); ``profile="corrected"`` fixes them.
``crowd=True`` is for thousands of agents: the corrected profile with a cell list that
skips every pair provably pushing less than 10⁻³ m/s², each pair's force in single
precision (within 10⁻⁶ of double; linear in the crowd's size where the package is
quadratic; ``docs/socialforce.md``, "Crowds"). A crowd of more than 512 agents steps
on every core (``RAYON_NUM_THREADS`` to choose how many), with the same results on any
number of them::

    sim = psf.Simulator(state, obstacles=walls, crowd=True)
``groupnav.socialforce.plot.SceneVisualizer`` draws a simulation as PySocialForce's
``pysocialforce.plot.SceneVisualizer`` does (matplotlib, optional).
``config_file`` is a PySocialForce TOML file, read as the package reads it
(:func:`pysocialforce_config`); ``config`` is a groupnav simulator config
(``configs/socialforce.toml``'s format) instead. The caller's state array is never
modified in place.
"""

from __future__ import annotations

import math
import os
import tempfile
from typing import Any, Sequence

import numpy as np

from .._groupnav import SimCore

# PySocialForce 1.1.2's built-in config (utils/config.py's DefaultConfig), section by section.
_PSF_DEFAULT: dict[str, Any] = {
    "title": "Social Force Default Config File",
    "scene": {"enable_group": True, "agent_radius": 0.35, "step_width": 1.0,
              "max_speed_multiplier": 1.3, "tau": 0.5, "resolution": 10},
    "goal_attractive_force": {"factor": 1},
    "ped_repulsive_force": {"factor": 1.5, "v0": 2.1, "sigma": 0.3, "fov_phi": 100.0,
                            "fov_factor": 0.5},
    "space_repulsive_force": {"factor": 1, "u0": 10, "r": 0.2},
    "group_coherence_force": {"factor": 3.0},
    "group_repulsive_force": {"factor": 1.0, "threshold": 0.55},
    "group_gaze_force": {"factor": 4.0, "fov_phi": 90.0},
    "desired_force": {"factor": 1.0, "relaxation_time": 0.5, "goal_threshold": 0.2},
    "social_force": {"factor": 5.1, "lambda_importance": 2.0, "gamma": 0.35, "n": 2,
                     "n_prime": 3},
    "obstacle_force": {"factor": 10.0, "sigma": 0.2, "threshold": 3.0},
    "along_wall_force": {},
}


def _load_toml(path: str) -> dict[str, Any]:
    try:
        import tomllib  # Python >= 3.11
    except ImportError:  # pragma: no cover (older Pythons)
        try:
            import tomli as tomllib  # type: ignore[no-redef]
        except ImportError:
            import toml  # PySocialForce's own dependency

            return toml.load(path)
    with open(path, "rb") as f:
        return tomllib.load(f)


def pysocialforce_config(path: str | os.PathLike) -> str:
    """A PySocialForce 1.1.2 TOML file as a groupnav simulator config (TOML text), read as
    the package reads it: the file's sections replace the built-in config's at the top
    level only (a section given replaces the whole default section, and keys left out of
    it fall back to the code's defaults); every lookup is ``value or default`` (so ``0``
    gives the default); ``step_width``, ``agent_radius``, ``max_speed_multiplier`` and
    ``resolution`` are read from the top level (``[scene]`` supplies only
    ``enable_group``); each force reads the section named after its class
    (``[group_coherence_force_alt]`` and ``[group_gaze_force_alt]`` for the group forces the
    Simulator runs), a missing one giving factor 1."""
    path = os.fspath(path)
    if not os.path.exists(path):
        raise FileNotFoundError(f"config file {path} does not exist")
    try:
        user = _load_toml(path)
    except Exception as e:  # a TOML syntax error, named with the file
        raise ValueError(f"config file {path}: {e}") from e
    cfg = {k: (dict(v) if isinstance(v, dict) else v) for k, v in _PSF_DEFAULT.items()}
    cfg.update(user)

    def section(name: str) -> dict[str, Any]:
        sub = cfg.get(name)
        return sub if isinstance(sub, dict) else {}

    def get(table: dict[str, Any], key: str, default: Any) -> float:
        value = table.get(key) or default
        try:
            return float(value)
        except (TypeError, ValueError):
            raise ValueError(f"config file {path}: {key} = {value!r} is not a number") from None

    desired, social, obstacle = section("desired_force"), section("social_force"), section("obstacle_force")
    repulsive = section("group_repulsive_force")
    out = {
        "scene": {
            "enable_group": bool(section("scene").get("enable_group") or False),
            "agent_radius": get(cfg, "agent_radius", 0.35),
            "step_width": get(cfg, "step_width", 0.4),
            "max_speed_multiplier": get(cfg, "max_speed_multiplier", 1.3),
            "resolution": get(cfg, "resolution", 10.0),
        },
        "desired_force": {
            "factor": get(desired, "factor", 1.0),
            "relaxation_time": get(desired, "relaxation_time", 0.5),
            "goal_threshold": get(desired, "goal_threshold", 0.1),
        },
        "social_force": {
            "factor": get(social, "factor", 1.0),
            "lambda_importance": get(social, "lambda_importance", 2.0),
            "gamma": get(social, "gamma", 0.35),
            "n": get(social, "n", 2.0),
            "n_prime": get(social, "n_prime", 3.0),
        },
        "obstacle_force": {
            "factor": get(obstacle, "factor", 1.0),
            "sigma": get(obstacle, "sigma", 0.2),
            "threshold": get(obstacle, "threshold", 0.2),
        },
        "group_coherence_force": {"alt_factor": get(section("group_coherence_force_alt"), "factor", 1.0)},
        "group_repulsive_force": {
            "factor": get(repulsive, "factor", 1.0),
            "threshold": get(repulsive, "threshold", 0.5),
        },
        "group_gaze_force": {"alt_factor": get(section("group_gaze_force_alt"), "factor", 1.0)},
    }
    lines = []
    for name, table in out.items():
        lines.append(f"[{name}]")
        for key, value in table.items():
            if isinstance(value, bool):
                lines.append(f"{key} = {'true' if value else 'false'}")
            elif math.isfinite(value):
                lines.append(f"{key} = {value!r}")
            else:
                raise ValueError(f"config file {path}: {name}.{key} = {value} is not finite")
    return "\n".join(lines) + "\n"

__all__ = ["PedState", "Simulator", "pysocialforce_config"]


class PedState:
    """The pedestrians' state, as ``Simulator.peds``."""

    def __init__(self, core: SimCore, groups: list[list[int]]) -> None:
        self._core = core
        self._groups = groups

    @property
    def state(self) -> np.ndarray:
        """The current ``(n, 7)`` state ``[px, py, vx, vy, gx, gy, tau]``."""
        return self._core.state()

    @property
    def groups(self) -> list[list[int]]:
        """The groups (lists of agent indices)."""
        return [list(g) for g in self._groups]

    @property
    def ped_states(self) -> np.ndarray:
        """Every frame's state, ``(frames, n, 7)``."""
        return self._core.states()

    @property
    def group_states(self) -> list[list[list[int]]]:
        """Every frame's groups."""
        return [self.groups for _ in range(self._core.length())]

    @property
    def initial_speeds(self) -> np.ndarray:
        """Desired speeds (the initial speeds)."""
        return np.asarray(self._core.desired_speeds())

    @property
    def max_speeds(self) -> np.ndarray:
        """Speed caps (1.3 × the desired speeds)."""
        return np.asarray(self._core.max_speeds())

    @property
    def step_width(self) -> float:
        """Seconds per step (0.4 by default, as PySocialForce really runs)."""
        return self._core.step_width

    def size(self) -> int:
        """Number of agents."""
        return self._core.n_agents

    def pos(self) -> np.ndarray:
        """Positions, ``(n, 2)``."""
        return self.state[:, 0:2]

    def vel(self) -> np.ndarray:
        """Velocities, ``(n, 2)``."""
        return self.state[:, 2:4]

    def goal(self) -> np.ndarray:
        """Goals, ``(n, 2)``."""
        return self.state[:, 4:6]

    def tau(self) -> np.ndarray:
        """Relaxation times, ``(n, 1)``."""
        return self.state[:, 6:7]

    def speeds(self) -> np.ndarray:
        """Current speeds."""
        return np.linalg.norm(self.vel(), axis=-1)

    def get_states(self):
        """``(ped_states, group_states)``."""
        return self.ped_states, self.group_states


def _obstacles(obstacles: Any) -> list[tuple[float, float, float, float]]:
    """Obstacles in every form PySocialForce takes them: ``None``, a list of
    ``(startx, endx, starty, endy)`` sequences, or an array of shape ``(k, 4)``."""
    if obstacles is None:
        return []
    try:
        rows = np.asarray(obstacles, dtype=np.float64)
    except (TypeError, ValueError):
        rows = None
    if rows is not None and rows.size == 0:
        return []
    if rows is None or rows.ndim != 2 or rows.shape[1] != 4:
        for k, o in enumerate(obstacles):
            n = len(o) if hasattr(o, "__len__") else 1
            if n != 4:
                raise ValueError(
                    f"obstacles[{k}] has {n} values, expected 4: (startx, endx, starty, endy)"
                )
        raise ValueError(f"obstacles: expected (k, 4) numbers, got {obstacles!r}")
    bad = np.argwhere(~np.isfinite(rows))
    if len(bad):
        k, j = bad[0]
        raise ValueError(f"obstacles[{k}][{j}] = {rows[k, j]}: must be finite")
    return [tuple(float(x) for x in r) for r in rows]  # type: ignore[misc]


class Simulator:
    """A social force simulation with PySocialForce 1.1.2's public methods and shapes."""

    def __init__(
        self,
        state,
        groups: Sequence[Sequence[int]] | None = None,  # as PySocialForce takes them
        obstacles: Sequence[Sequence[float]] | None = None,
        config_file: str | os.PathLike | None = None,
        profile: str | None = None,
        config: str | os.PathLike | None = None,
        crowd: bool = False,
    ) -> None:
        if profile is None:
            profile = "corrected" if crowd else "pysocialforce"
        if crowd and profile != "corrected":
            raise ValueError(
                f"crowd=True needs profile='corrected' (got {profile!r}): the pysocialforce "
                "profile evaluates every pair, as the package does"
            )
        state = np.asarray(state)
        if state.ndim != 2 or state.shape[1] < 6:
            raise ValueError(
                f"state has shape {state.shape}, expected (n, 6) or (n, 7): px, py, vx, vy, gx, gy[, tau]"
            )
        if not np.issubdtype(state.dtype, np.number):
            raise TypeError(f"state has dtype {state.dtype}, expected float64")
        state = np.ascontiguousarray(state[:, :7], dtype=np.float64)
        members: list[list[int]] = [] if groups is None else [[int(i) for i in g] for g in groups]
        obs = _obstacles(obstacles)
        if config_file is not None and config is not None:
            raise ValueError("give config_file (PySocialForce's format) or config (groupnav's), not both")
        if config_file is not None:
            text = pysocialforce_config(config_file)
            with tempfile.TemporaryDirectory() as tmp:
                translated = os.path.join(tmp, "socialforce.toml")
                with open(translated, "w") as f:
                    f.write(text)
                self._core = SimCore(state, members, obs, translated, profile, crowd)
        else:
            path = None if config is None else os.fspath(config)
            self._core = SimCore(state, members, obs, path, profile, crowd)
        self.peds = PedState(self._core, members)
        self.profile = profile
        self.crowd = crowd

    def step_once(self) -> None:
        """One step."""
        self._core.step_once()

    def step(self, n: int = 1) -> "Simulator":
        """``n`` steps; returns ``self``."""
        if n < 0:
            raise ValueError(f"n = {n}: must be >= 0")
        self._core.step(int(n))
        return self

    def compute_forces(self) -> np.ndarray:
        """The ``(n, 2)`` total force on each agent in the current state."""
        return self._core.compute_forces()

    def get_states(self):
        """``(states (frames, n, 7), group_states)``; frame 0 is the initial state."""
        return self.peds.get_states()

    def get_length(self) -> int:
        """Frames recorded (steps + 1)."""
        return self._core.length()

    def get_obstacles(self) -> list[np.ndarray]:
        """Each obstacle's sample points, ``(m, 2)``."""
        return self._core.obstacle_points()


from . import plot  # noqa: E402  (PySocialForce's `psf.plot`; needs the names above)
