"""The Gymnasium environment: Gymnasium's checker, spaces, trial i of `cargo xtask eval`,
Gymnasium's episode rules, bad input."""

from __future__ import annotations

import json
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import groupnav
from conftest import ROOT, xtask


@pytest.mark.parametrize("kwargs", [{}, {"actions": "continuous"}, {"observation": "raw"},
                                    {"setting": "single", "humans": 5, "world": "default"}])
def test_check_env_passes_without_warnings(kwargs):
    env = gym.make("groupnav/GroupCrossing-v0", **kwargs)
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []


def test_spaces_are_the_papers():
    env = gym.make("groupnav/GroupCrossing-v0", setting="stochastic", humans=10, world="paper")
    assert env.action_space == gym.spaces.Discrete(81)
    assert env.observation_space.shape == (10, 14)
    assert env.observation_space.dtype == np.float32
    obs, info = env.reset(seed=3)
    assert obs.shape == (10, 14) and obs.dtype == np.float32
    assert (obs[:, 13] == 1.0).all()  # ten real pedestrians
    v = env.unwrapped.action_velocities()
    assert v.shape == (81, 2) and (v[0] == 0).all()
    # Index 1 + 5k + i: speed i, heading k·π/8.
    np.testing.assert_allclose(np.linalg.norm(v[25]), 1.0)
    np.testing.assert_allclose(v[25], [0.0, 1.0], atol=1e-12)
    five = gym.make("groupnav/GroupCrossing-v0", setting="single", humans=5).reset(seed=0)[0]
    assert five.shape == (10, 14) and five[:, 13].sum() == 5


def test_an_episode_is_trial_i_of_xtask_eval(tmp_path):
    # The model's trajectories from `cargo xtask eval --trajectories`, replayed through the
    # environment by their discrete actions: the same states, outcome and metrics.
    xtask("eval", "--policy", "learned=models/group_aware.safetensors", "--config",
          "configs/paper.toml", "--setting", "stochastic", "--humans", "10", "--trials", "3",
          "--seed", "7", "--trajectories", "--out", str(tmp_path))
    trials = [json.loads(l) for l in (tmp_path / "trajectories.jsonl").read_text().splitlines()]
    env = groupnav.GroupCrossingEnv(setting="stochastic", humans=10, observation="raw")
    velocities = env.action_velocities()
    assert len(trials) == 3
    for i, trial in enumerate(trials):
        obs, _ = env.reset(seed=7, options={"episode": i})
        np.testing.assert_array_equal(obs["humans"][:, :2], np.float32(trial["human_starts"]))
        for k, step in enumerate(trial["steps"]):
            a = int(np.argmin(np.linalg.norm(velocities - step["robot_velocity"], axis=1)))
            obs, reward, terminated, truncated, info = env.step(a)
            np.testing.assert_array_equal(obs["robot"][:2], np.float32(step["robot_position"]))
            np.testing.assert_array_equal(obs["humans"][:, :2], np.float32(step["human_positions"]))
            assert info["time"] == step["time"]
        assert terminated or truncated
        assert info["outcome"] == trial["outcome"].lower().replace("nonfinite", "non_finite")


def test_reset_walks_through_the_episodes_of_a_seed():
    env = groupnav.GroupCrossingEnv()
    first, _ = env.reset(seed=11)
    second, _ = env.reset()
    again, _ = env.reset(seed=11, options={"episode": 1})
    np.testing.assert_array_equal(second, again)
    assert not np.array_equal(first, second)
    assert env.reset(seed=11)[1]["trial"] == 0
    assert "episode" not in env.reset()[1]  # left to RecordEpisodeStatistics and SB3's Monitor


def test_episode_end_reports_the_trial_metrics_and_refuses_more_steps():
    env = groupnav.GroupCrossingEnv(setting="single", humans=10)
    env.reset(seed=0)
    for _ in range(200):
        obs, reward, terminated, truncated, info = env.step(0)  # stand still
        assert set(info["reward_terms"]) == {"progress", "goal", "discomfort", "collision", "group"}
        assert abs(sum(info["reward_terms"].values()) - reward) < 1e-12
        if terminated or truncated:
            break
    assert "metrics" in info and info["metrics"]["path_length_m"] == 0.0
    assert info["metrics"]["success"] == 0.0
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)


def test_bad_input_names_what_is_wrong(tmp_path):
    with pytest.raises(ValueError, match="setting"):
        groupnav.GroupCrossingEnv(setting="crowded")
    with pytest.raises(ValueError, match="world"):
        groupnav.GroupCrossingEnv(world="moon")
    with pytest.raises(FileNotFoundError, match="nowhere.toml"):
        groupnav.GroupCrossingEnv(config=str(tmp_path / "nowhere.toml"))
    bad = tmp_path / "bad.toml"
    bad.write_text("[humans]\nspeed_of_light = 3\n")
    with pytest.raises(ValueError, match="speed_of_light"):
        groupnav.GroupCrossingEnv(config=str(bad))
    with pytest.raises(ValueError, match="max_humans"):
        groupnav.GroupCrossingEnv(humans=12, max_humans=10)
    env = groupnav.GroupCrossingEnv()
    with pytest.raises(RuntimeError, match="reset"):
        env.step(0)
    env.reset(seed=0)
    with pytest.raises(ValueError, match="out of range"):
        env.step(81)
    with pytest.raises(TypeError, match="integer"):
        env.step(1.5)
    cont = groupnav.GroupCrossingEnv(actions="continuous")
    cont.reset(seed=0)
    with pytest.raises(ValueError, match="shape"):
        cont.step([1.0, 2.0, 3.0])
    obs, _, terminated, *_ = cont.step([np.nan, 0.0])
    assert terminated  # a NaN command ends the episode as an invalid action, never travels
    assert cont.unwrapped._core.info()["outcome"] == "invalid_action"


def test_rgb_array_frames_are_groupnavs_renderer(tmp_path):
    env = gym.make("groupnav/GroupCrossing-v0", setting="single", humans=5, render_mode="rgb_array")
    env.reset(seed=0)
    first = env.render()
    assert first.shape == (620, 600, 3) and first.dtype == np.uint8
    env.step(25)
    second = env.render()
    assert second.shape == first.shape and not np.array_equal(first, second)  # the robot moved
    # Mostly white background, some coloured pixels (pedestrians, robot, axes).
    assert (first == 255).all(axis=2).mean() > 0.5 and (first != 255).any()
    plain = gym.make("groupnav/GroupCrossing-v0")
    plain.reset(seed=0)
    assert plain.render() is None  # render_mode None
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("always")
        check_env(env.unwrapped)
    assert [str(w.message) for w in caught] == []
