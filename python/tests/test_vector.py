"""The vectorised environment equals SyncVectorEnv over the single one (NEXT_STEP)."""

from __future__ import annotations

import numpy as np
import pytest
from gymnasium.vector import SyncVectorEnv

import groupnav


@pytest.mark.parametrize("actions", ["discrete", "continuous"])
def test_equals_sync_vector_env_on_the_same_seeds(actions):
    kwargs = dict(setting="stochastic", humans=10, actions=actions)
    n = 6
    ours = groupnav.make_vec(num_envs=n, **kwargs)
    sync = SyncVectorEnv([lambda: groupnav.GroupCrossingEnv(**kwargs) for _ in range(n)])
    a, _ = ours.reset(seed=5)
    b, _ = sync.reset(seed=5)
    np.testing.assert_array_equal(a, b)
    rng = np.random.default_rng(0)
    ends = 0
    for _ in range(300):
        if actions == "discrete":
            act = rng.integers(0, 81, size=n)
        else:
            act = rng.uniform(-1.2, 1.2, size=(n, 2))
        a = ours.step(act)
        b = sync.step(act)
        for x, y in zip(a[:4], b[:4]):
            np.testing.assert_array_equal(x, y)
        ends += int(a[2].sum() + a[3].sum())
    assert ends > 5  # episodes ended and were reset along the way


def test_bad_input():
    with pytest.raises(ValueError, match="num_envs"):
        groupnav.make_vec(num_envs=0)
    env = groupnav.make_vec(num_envs=2)
    with pytest.raises(RuntimeError, match="reset"):
        env.step(np.zeros(2, dtype=np.int64))
    env.reset(seed=0)
    with pytest.raises(TypeError, match="2 integers"):
        env.step(np.zeros(3, dtype=np.int64))
    with pytest.raises(ValueError, match="out of range"):
        env.step(np.array([0, 99]))
