"""Many environments stepped together in Rust threads, with the GIL released.

``make_vec(num_envs=64, setting=..., humans=..., world=...)`` is a
:class:`gymnasium.vector.VectorEnv` with Gymnasium 1.x's ``NEXT_STEP`` autoreset (the
default of ``SyncVectorEnv``): the step that ends an episode returns its final
observation, and the next ``step`` resets that environment (its action is ignored) and
returns the new episode's first observation with reward 0 and no termination.
``reset(seed=s)`` gives environment k the scene seed ``s + k``, episode 0, as
``SyncVectorEnv`` does for the single environment; each autoreset moves it to its next
episode. So it returns exactly what ``SyncVectorEnv`` over ``GroupCrossingEnv`` returns.

``infos`` carries, for the environments whose episode ended at this step, what the single
environment's info says at that point, in ``SyncVectorEnv``'s layout (an array per key,
``infos["_key"]`` its mask): ``outcome`` (the outcome's name, as the single environment
gives it), ``trial``, ``seed``, ``time`` and ``metrics`` (the trial's metrics, a dict of
arrays; ``metrics=False`` skips recording them, for speed). The key ``episode`` is left to
Gymnasium's ``RecordEpisodeStatistics``.

``gymnasium.make_vec("groupnav/GroupCrossing-v0", num_envs=N)`` builds this class (the
registration's ``vector_entry_point``); ``vectorization_mode="sync"`` or ``"async"``
builds Gymnasium's own vector of :class:`~groupnav.env.GroupCrossingEnv` instead. The
vector pickles as its arguments (its copy must be reset).
"""

from __future__ import annotations

import os

from typing import Any

import numpy as np
from gymnasium import spaces
from gymnasium.vector import AutoresetMode, VectorEnv
from gymnasium.vector.utils import batch_space

from ._groupnav import JOINT_STATE_LEN, VecCore

ROW = JOINT_STATE_LEN + 1
#: The outcome names by the core's codes (0: the episode goes on).
OUTCOMES = (None, "success", "collision", "timeout", "non_finite", "invalid_action")


class GroupCrossingVectorEnv(VectorEnv):
    """``num_envs`` group crossing environments of one setting."""

    metadata = {"autoreset_mode": AutoresetMode.NEXT_STEP, "render_modes": []}

    def __init__(
        self,
        num_envs: int = 64,
        setting: str = "stochastic",
        humans: int = 10,
        world: str = "paper",
        config: str | None = None,
        actions: str = "discrete",
        max_humans: int | None = None,
        copy: bool = True,
        metrics: bool = True,
        observation: str = "joint",
        scenario: str | None = None,
        max_walls: int = 0,
    ) -> None:
        from .env import GroupCrossingEnv, _config_path, _count

        if actions not in ("discrete", "continuous"):
            raise ValueError(f"actions = {actions!r}: expected 'discrete' or 'continuous'")
        if observation not in ("joint", "flat"):
            raise ValueError(f"observation = {observation!r}: expected 'joint' or 'flat'")
        self._kwargs = dict(
            num_envs=num_envs, setting=setting, humans=humans, world=world, config=config,
            actions=actions, max_humans=max_humans, copy=copy, metrics=metrics,
            observation=observation, scenario=scenario, max_walls=max_walls,
        )
        if _count("num_envs", num_envs) < 1:
            raise ValueError(f"num_envs = {num_envs!r}: need at least one environment")
        self._core = VecCore(
            int(num_envs),
            world=world,
            config=None if config is None else _config_path(config),
            setting=None if scenario is not None else setting,
            humans=None if scenario is not None else _count("humans", humans),
            max_humans=None if max_humans is None else _count("max_humans", max_humans),
            metrics=bool(metrics),
            scenario=None if scenario is None else os.fspath(scenario),
            max_walls=_count("max_walls", max_walls),
        )

        template = GroupCrossingEnv(
            setting=setting, humans=humans, world=world, config=config, actions=actions,
            max_humans=max_humans, observation=observation, scenario=scenario,
            max_walls=max_walls,
        )
        self.num_envs = int(num_envs)
        self.single_observation_space = template.observation_space
        self.single_action_space = template.action_space
        self.observation_space = batch_space(self.single_observation_space, self.num_envs)
        self.action_space = batch_space(self.single_action_space, self.num_envs)
        self._discrete = isinstance(self.single_action_space, spaces.Discrete)
        self._copy = copy
        n, rows = self.num_envs, self._core.rows + self._core.wall_rows
        self._obs = np.zeros((n, rows, ROW), dtype=np.float32)
        # What the caller sees: the core's array itself, or a flat view of it (no copy).
        self._view = self._obs if observation == "joint" else self._obs.reshape(n, rows * ROW)
        self._rewards = np.zeros(n, dtype=np.float64)
        self._terminated = np.zeros(n, dtype=np.bool_)
        self._truncated = np.zeros(n, dtype=np.bool_)
        self._outcomes = np.zeros(n, dtype=np.int8)
        self._reset_done = False

    def reset(self, *, seed: int | list[int] | None = None, options: dict[str, Any] | None = None):
        # Gymnasium's own seeding takes one integer: a list (one seed per environment, as
        # SyncVectorEnv takes) seeds it with its first.
        first = seed if seed is None or isinstance(seed, int) else (int(seed[0]) if len(seed) else None)
        super().reset(seed=first)
        if options:
            raise ValueError(f"unknown reset options {sorted(options)}")
        if seed is None:
            seeds = [int(s) for s in self.np_random.integers(2**62, size=self.num_envs)]
        elif isinstance(seed, int):
            seeds = [seed + k for k in range(self.num_envs)]
        else:
            seeds = [int(s) for s in seed]
            if len(seeds) != self.num_envs:
                raise ValueError(f"{len(seeds)} seeds for {self.num_envs} environments")
        if any(s < 0 for s in seeds):
            raise ValueError("seeds must be >= 0")
        self._core.reset(seeds, self._obs)
        self._reset_done = True
        return (self._view.copy() if self._copy else self._view), {}

    def step(self, actions):
        if not self._reset_done:
            raise RuntimeError("call reset() before step()")
        if self._discrete:
            a = np.asarray(actions)
            if a.shape != (self.num_envs,) or not np.issubdtype(a.dtype, np.integer):
                raise TypeError(
                    f"actions: expected {self.num_envs} integers, got {a.dtype} of shape {a.shape}"
                )
            self._core.step(
                np.ascontiguousarray(a, dtype=np.int64), self._obs, self._rewards,
                self._terminated, self._truncated, self._outcomes,
            )
        else:
            a = np.ascontiguousarray(actions, dtype=np.float64)
            if a.shape != (self.num_envs, 2):
                raise ValueError(f"actions have shape {a.shape}, expected ({self.num_envs}, 2)")
            self._core.step(
                a, self._obs, self._rewards, self._terminated, self._truncated, self._outcomes
            )
        infos: dict[str, Any] = {}
        for k in np.flatnonzero(self._outcomes > 0):
            info = self._core.ended_info(int(k))
            if info is not None:
                infos = self._add_info(infos, info, int(k))
        if self._copy:
            return (
                self._view.copy(), self._rewards.copy(), self._terminated.copy(),
                self._truncated.copy(), infos,
            )
        return self._view, self._rewards, self._terminated, self._truncated, infos


    def __getstate__(self) -> dict[str, Any]:
        return {"kwargs": self._kwargs}

    def __setstate__(self, state: dict[str, Any]) -> None:
        GroupCrossingVectorEnv.__init__(self, **state["kwargs"])


class ScenarioVectorEnv(GroupCrossingVectorEnv):
    """``num_envs`` environments of one scenario of the suite (``groupnav/Scenario-v0``'s
    vector entry point): ``scenario`` as :class:`groupnav.ScenarioEnv`'s."""

    def __init__(self, num_envs: int = 64, scenario: str = "narrow_doorway", **kwargs: Any) -> None:
        super().__init__(num_envs=num_envs, scenario=scenario, **kwargs)

    def __setstate__(self, state: dict[str, Any]) -> None:
        GroupCrossingVectorEnv.__init__(self, **state["kwargs"])


def make_vec(num_envs: int = 64, **kwargs: Any) -> GroupCrossingVectorEnv:
    """``num_envs`` environments stepped in Rust threads (see :class:`GroupCrossingVectorEnv`)."""
    return GroupCrossingVectorEnv(num_envs=num_envs, **kwargs)
