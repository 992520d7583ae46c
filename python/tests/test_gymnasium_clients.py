"""The environments under clients nobody here wrote: Gymnasium's registry and vector API,
its wrappers, ``AsyncVectorEnv`` in subprocesses, pickling, and (where installed)
Stable-Baselines3's env checker, ``Monitor``, ``SubprocVecEnv`` and PPO."""

from __future__ import annotations

import pickle
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AsyncVectorEnv, SyncVectorEnv
from gymnasium.wrappers import FlattenObservation, RecordEpisodeStatistics
from gymnasium.wrappers.vector import RecordEpisodeStatistics as VecRecordEpisodeStatistics

import groupnav

ID = "groupnav/GroupCrossing-v0"


def test_make_vec_builds_the_rust_vector_env_by_default_and_by_its_mode():
    default = gym.make_vec(ID, num_envs=3)
    assert isinstance(default, groupnav.GroupCrossingVectorEnv)
    named = gym.make_vec(ID, num_envs=3, vectorization_mode="vector_entry_point", humans=5)
    assert isinstance(named, groupnav.GroupCrossingVectorEnv)
    assert named.single_observation_space.shape == (10, 14)
    sync = gym.make_vec(ID, num_envs=2, vectorization_mode="sync")
    assert isinstance(sync, SyncVectorEnv)
    # The same seeds give the same observations either way.
    a, _ = gym.make_vec(ID, num_envs=2).reset(seed=3)
    b, _ = sync.reset(seed=3)
    np.testing.assert_array_equal(a, b)


def _run_to_ends(env, steps=400, seed=1):
    """Steps a vector env with a fixed action sequence; the infos of the steps where an
    episode ended, with the step's termination arrays."""
    env.reset(seed=seed)
    rng = np.random.default_rng(7)
    ended = []
    for _ in range(steps):
        _, _, term, trunc, infos = env.step(rng.integers(0, 81, size=env.num_envs))
        if (term | trunc).any():
            ended.append((term | trunc, infos))
    return ended


def test_vector_infos_carry_the_single_envs_outcome_and_metrics():
    kwargs = dict(setting="single", humans=5)
    ours = _run_to_ends(groupnav.make_vec(num_envs=3, **kwargs))
    sync = _run_to_ends(SyncVectorEnv([lambda: groupnav.GroupCrossingEnv(**kwargs)] * 3))
    assert len(ours) == len(sync) and len(ours) >= 3
    for (done_a, a), (done_b, b) in zip(ours, sync):
        np.testing.assert_array_equal(done_a, done_b)
        np.testing.assert_array_equal(a["_outcome"], done_a)
        for k in np.flatnonzero(done_a):
            # One outcome type: the name, as the single environment gives it.
            assert a["outcome"][k] == b["outcome"][k]
            assert isinstance(a["outcome"][k], str)
            assert a["trial"][k] == b["trial"][k]
            for key, values in b["metrics"].items():
                if key.startswith("_"):
                    continue
                np.testing.assert_equal(a["metrics"][key][k], values[k], err_msg=key)
        assert "episode" not in a


def test_record_episode_statistics_and_flatten_observation_work_unchanged():
    env = FlattenObservation(RecordEpisodeStatistics(gym.make(ID, setting="single", humans=5)))
    obs, _ = env.reset(seed=0)
    assert obs.shape == (10 * 14,)
    assert env.observation_space.contains(obs)
    total, steps = 0.0, 0
    while True:
        obs, reward, term, trunc, info = env.step(env.action_space.sample())
        total += reward
        steps += 1
        if term or trunc:
            break
    assert info["episode"]["l"] == steps
    assert np.isclose(info["episode"]["r"], total)
    assert info["outcome"] in ("success", "collision", "timeout")

    venv = VecRecordEpisodeStatistics(groupnav.make_vec(num_envs=4, setting="single", humans=5))
    ended = _run_to_ends(venv, steps=200)
    assert ended
    _, infos = ended[0]
    assert (infos["episode"]["l"][infos["_episode"]] > 0).all()


def _make(**kwargs):
    # "module:id" makes Gymnasium import groupnav (which registers the id) in a fresh
    # subprocess, as the "spawn" and "forkserver" start methods need.
    return lambda: gym.make(f"groupnav:{ID}", **kwargs)


def test_async_vector_env_in_subprocesses_equals_the_rust_vector_env():
    kwargs = dict(setting="stochastic", humans=5)
    for context in ("fork", "spawn"):
        env = AsyncVectorEnv([_make(**kwargs)] * 2, context=context)
        ours = groupnav.make_vec(num_envs=2, **kwargs)
        a, _ = env.reset(seed=4)
        b, _ = ours.reset(seed=4)
        np.testing.assert_array_equal(a, b)
        for t in range(30):
            act = np.array([t % 81, (3 * t) % 81])
            x, y = env.step(act), ours.step(act)
            for p, q in zip(x[:4], y[:4]):
                np.testing.assert_array_equal(p, q)
        env.close()


def test_the_flat_observation_is_the_joint_one_as_a_vector():
    joint = groupnav.GroupCrossingEnv(setting="single", humans=5)
    flat = groupnav.GroupCrossingEnv(setting="single", humans=5, observation="flat")
    assert flat.observation_space.shape == (140,)
    np.testing.assert_array_equal(flat.reset(seed=3)[0], joint.reset(seed=3)[0].reshape(-1))
    np.testing.assert_array_equal(flat.step(7)[0], joint.step(7)[0].reshape(-1))
    venv = groupnav.make_vec(num_envs=3, setting="single", humans=5, observation="flat")
    assert venv.single_observation_space == flat.observation_space
    obs, _ = venv.reset(seed=3)
    assert obs.shape == (3, 140) and venv.observation_space.contains(obs)
    np.testing.assert_array_equal(obs[0], flat.reset(seed=3)[0])


def test_environments_pickle_as_their_arguments():
    env = groupnav.GroupCrossingEnv(setting="single", humans=7, actions="continuous")
    env.reset(seed=9)
    copy = pickle.loads(pickle.dumps(env))
    assert copy.setting == env.setting
    assert copy.action_space == env.action_space
    # The copy goes on from the same place in its seed's episodes.
    np.testing.assert_array_equal(copy.reset()[0], env.reset()[0])
    venv = groupnav.make_vec(num_envs=2, humans=5)
    vcopy = pickle.loads(pickle.dumps(venv))
    np.testing.assert_array_equal(vcopy.reset(seed=2)[0], venv.reset(seed=2)[0])


def test_bad_arguments_name_themselves():
    with pytest.raises(ValueError, match="humans = -1"):
        groupnav.GroupCrossingEnv(humans=-1)
    with pytest.raises(ValueError, match="max_humans = -3"):
        groupnav.GroupCrossingEnv(max_humans=-3)
    with pytest.raises(ValueError, match="humans = -1"):
        groupnav.make_vec(num_envs=2, humans=-1)
    with pytest.raises(ValueError, match="num_envs = -2"):
        groupnav.make_vec(num_envs=-2)
    with pytest.raises(TypeError, match="config"):
        groupnav.GroupCrossingEnv(config=3.5)


def test_stable_baselines3_ppo_trains_through_subproc_vec_env(tmp_path):
    """Runs where Stable-Baselines3 is installed (``pip install stable-baselines3``; see
    docs/python.md): its env checker raises no warning, and its PPO trains a few thousand
    steps over ``make_vec_env`` with ``SubprocVecEnv`` and ``Monitor``."""
    pytest.importorskip("stable_baselines3")
    from stable_baselines3 import PPO
    from stable_baselines3.common.env_checker import check_env
    from stable_baselines3.common.env_util import make_vec_env
    from stable_baselines3.common.vec_env import SubprocVecEnv

    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(groupnav.GroupCrossingEnv(setting="single", humans=5, observation="flat"))
    venv = make_vec_env(
        f"groupnav:{ID}", n_envs=2, seed=0, vec_env_cls=SubprocVecEnv,
        env_kwargs=dict(humans=5, observation="flat"),
        monitor_dir=str(tmp_path),
    )
    model = PPO("MlpPolicy", venv, n_steps=512, batch_size=256, n_epochs=1, seed=0, verbose=0)
    model.learn(total_timesteps=2048)
    assert model.num_timesteps >= 2048
    assert len(model.ep_info_buffer) > 0  # Monitor's episode statistics reached the logger
    venv.close()
