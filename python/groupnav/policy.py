"""Shipped models from Python: ``groupnav.Policy.load(path)``.

Every kind loads: the attention actor-critic (``kind == "actor-critic"``), SARL
(``"sarl"``) and SocialNCE's students (``"socialnce"``).

- ``act(obs)``: greedy discrete actions of the actor-critic for a batch ``(B, rows, 14)``
  (``rows + wall_rows`` rows for a wall-aware model).
- ``forward(obs)``: its ``(logits (B, 81), values (B,), attention (B, rows))``.
- ``command(robot, goal, pedestrians, walls=None)``: the velocity command ``(vx, vy)`` in
  m/s for a world-frame state: the robot's ``(px, py, vx, vy)``, its goal and each
  pedestrian's ``(px, py, vx, vy)`` (``(k, 4)``, what a tracker gives), and for a model
  that sees walls (``sees_walls``: ``groupnav-walls``, or a built-in robot) the static map
  (``walls``: an ``(n, 4)`` array of segments ``[x1, y1, x2, y2]`` as the environment's
  ``info["walls"]``, or a list of polylines, each an ``(m, 2)`` array or
  ``{"points": ..., "closed": bool}``); for every kind, by the code the evaluation acts
  with, so it equals the environment's action in the same state.
  SARL's lookahead propagates pedestrians as its model file records: at constant velocity
  (the authors' fork, exact from a tracker) or, for models trained with the simulator's
  propagation, by the simulator with goals straight ahead (a tracker knows no goals).
"""

from __future__ import annotations

import json
import os
from typing import Any

import numpy as np

from ._groupnav import PolicyCore


class Policy:
    """A loaded model (see the module doc)."""

    def __init__(self, core: PolicyCore) -> None:
        self._core = core

    @classmethod
    def load(cls, path: str | os.PathLike, world: str = "paper", config: str | None = None,
             shield: bool | tuple[float, float] = False) -> "Policy":
        """Loads a model file of any shipped kind, to act in ``world`` (or ``config``).
        ``shield``: behind the safety layer (``True``: its defaults; or ``(horizon_s,
        margin_m)``), which ``command`` applies (``act(obs)`` has no world state to check)."""
        params = None
        if shield is True:
            params = ""
        elif shield:
            horizon, margin = shield  # type: ignore[misc]
            params = f"={float(horizon)},{float(margin)}"
        return cls(PolicyCore(os.fspath(path), world=world, config=None if config is None else str(config),
                              shield=params))

    @property
    def name(self) -> str:
        """The model's name (its Table I row)."""
        return self._core.name

    @property
    def kind(self) -> str:
        """``actor-critic``, ``sarl`` or ``socialnce``."""
        return self._core.kind

    @property
    def config(self) -> dict[str, Any]:
        """The file's metadata: the training config and how the model acts."""
        return json.loads(self._core.metadata_json())

    @property
    def rows(self) -> int:
        """Pedestrian rows the network reads."""
        return self._core.rows

    @property
    def wall_rows(self) -> int:
        """Wall rows it reads after them (0: it cannot see walls)."""
        return self._core.wall_rows

    @property
    def sees_walls(self) -> bool:
        """Whether it sees walls (a wall-aware network, or a built-in robot)."""
        return self._core.sees_walls

    def act(self, obs: np.ndarray) -> np.ndarray:
        """Greedy discrete actions for a batch of observations ``(B, rows + wall_rows, 14)``."""
        return self._core.act(_batch(obs))

    def forward(self, obs: np.ndarray):
        """``(logits, values, attention)`` of the attention network for
        ``(B, rows + wall_rows, 14)``."""
        return self._core.forward(_batch(obs))

    def command(self, robot, goal, pedestrians, walls=None) -> tuple[float, float]:
        """The velocity command for a world-frame state (see the module doc)."""
        r, g, p = _world(robot, goal, pedestrians)
        return self._core.command(r, g, p, polylines(walls))

    def value(self, robot, goal, pedestrians, walls=None) -> float:
        """V(s) of the value head (the actor-critic's critic, SARL's value network) for a
        world-frame state (``command``'s arguments)."""
        r, g, p = _world(robot, goal, pedestrians)
        return self._core.value(r, g, p, polylines(walls))


def polylines(walls) -> list[tuple[list[tuple[float, float]], bool]]:
    """A static map as ``(points, closed)`` polylines: ``None`` (no walls), an ``(n, 4)``
    array of segments ``[x1, y1, x2, y2]``, or a list of polylines (``(m, 2)`` arrays, or
    ``{"points": ..., "closed": bool}`` as a ``[[scene.walls]]`` entry)."""
    if walls is None:
        return []
    try:
        table = np.asarray(walls, dtype=np.float64)
    except (ValueError, TypeError):  # ragged polylines, or dicts
        table = None
    if table is not None and table.ndim == 2 and table.shape[1] == 4:
        return [([(float(a), float(b)), (float(c), float(d))], False) for a, b, c, d in table]
    out = []
    for k, wall in enumerate(walls):
        closed = False
        if isinstance(wall, dict):
            closed = bool(wall.get("closed", False))
            wall = wall["points"]
        pts = np.asarray(wall, dtype=np.float64)
        if pts.ndim != 2 or pts.shape[1] != 2:
            raise ValueError(f"walls[{k}] has shape {pts.shape}, expected (m, 2) points")
        out.append(([(float(x), float(y)) for x, y in pts], closed))
    return out


def _world(robot, goal, pedestrians):
    robot = tuple(float(x) for x in np.asarray(robot, dtype=np.float64).reshape(-1))
    goal = tuple(float(x) for x in np.asarray(goal, dtype=np.float64).reshape(-1))
    if len(robot) != 4:
        raise ValueError(f"robot has {len(robot)} values, expected 4: (px, py, vx, vy)")
    if len(goal) != 2:
        raise ValueError(f"goal has {len(goal)} values, expected 2: (gx, gy)")
    peds = np.ascontiguousarray(pedestrians, dtype=np.float64)
    if peds.ndim != 2 or peds.shape[1] != 4:
        raise ValueError(f"pedestrians have shape {peds.shape}, expected (k, 4): px, py, vx, vy")
    return robot, goal, peds


def _batch(obs: np.ndarray) -> np.ndarray:
    a = np.asarray(obs)
    if a.dtype != np.float32:
        raise TypeError(f"obs has dtype {a.dtype}, expected float32")
    if a.ndim == 2:
        a = a[None]
    return np.ascontiguousarray(a)
