"""PySocialForce 1.1.2's ``Simulator`` on groupnav's simulator: change one import line.

    # import pysocialforce as psf
    from groupnav import socialforce as psf
    sim = psf.Simulator(state, groups=groups, obstacles=obstacles)
    sim.step(50)
    states, group_states = sim.get_states()

``profile="pysocialforce"`` (the default) computes what PySocialForce 1.1.2 computes,
quirks included (``docs/socialforce.md``); ``profile="corrected"`` fixes them.
Differences: ``config_file`` is a groupnav simulator config (``configs/socialforce.toml``'s
format), not PySocialForce's TOML; the caller's state array is never modified in place.
"""

from __future__ import annotations

from typing import Sequence

import numpy as np

from ._groupnav import SimCore

__all__ = ["PedState", "Simulator"]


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


class Simulator:
    """A social force simulation with PySocialForce 1.1.2's public methods and shapes."""

    def __init__(
        self,
        state,
        groups: Sequence[Sequence[int]] | None = None,
        obstacles: Sequence[Sequence[float]] | None = None,
        config_file: str | None = None,
        profile: str = "pysocialforce",
    ) -> None:
        state = np.asarray(state)
        if state.ndim != 2 or state.shape[1] < 6:
            raise ValueError(
                f"state has shape {state.shape}, expected (n, 6) or (n, 7): px, py, vx, vy, gx, gy[, tau]"
            )
        if not np.issubdtype(state.dtype, np.number):
            raise TypeError(f"state has dtype {state.dtype}, expected float64")
        state = np.ascontiguousarray(state[:, :7], dtype=np.float64)
        groups = [] if groups is None else [[int(i) for i in g] for g in groups]
        obs = []
        for k, o in enumerate(obstacles or []):
            o = tuple(float(x) for x in o)
            if len(o) != 4:
                raise ValueError(
                    f"obstacles[{k}] has {len(o)} values, expected 4: (startx, endx, starty, endy)"
                )
            obs.append(o)
        self._core = SimCore(
            state, groups, obs, None if config_file is None else str(config_file), profile
        )
        self.peds = PedState(self._core, groups)
        self.profile = profile

    def step_once(self) -> None:
        """One step."""
        self._core.step(1)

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
