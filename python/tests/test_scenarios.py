"""The scenario suite from Python: Gymnasium's checker and vector API on a scene with walls,
walls in the raw observation and the info, what a collision hit, the suite's evaluation,
and a model that cannot see walls refused where there are some."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env

import groupnav


def test_the_suite_is_shipped():
    names = groupnav.shipped.scenarios()
    assert len(names) == 23 and names[0] == "frontal_approach" and "groups_in_plaza" in names
    for name in names:
        assert groupnav.shipped.config(f"scenarios/{name}").is_file()


@pytest.mark.parametrize("observation", ["joint", "flat", "raw"])
def test_check_env_is_clean_on_a_doorway(observation):
    env = gym.make("groupnav/Scenario-v0", scenario="narrow_doorway", observation=observation)
    check_env(env.unwrapped, skip_render_check=True)
    obs, info = env.reset(seed=3)
    assert env.unwrapped.setting == "narrow_doorway"
    assert info["walls"] == env.unwrapped.walls.tolist() or np.allclose(info["walls"], env.unwrapped.walls)
    if observation == "raw":
        assert obs["walls"].shape == (2, 4)
        assert np.allclose(obs["walls"], env.unwrapped.walls)


def test_a_straight_robot_hits_the_blind_corner():
    env = groupnav.ScenarioEnv(scenario="blind_corner", actions="continuous")
    env.reset(seed=0)
    for _ in range(200):
        robot, goal, _ = env.world_state()
        d = np.array(goal) - np.array(robot[:2])
        _, _, terminated, truncated, info = env.step(d / max(np.linalg.norm(d), 1e-9))
        if terminated or truncated:
            break
    assert info["outcome"] == "collision" and info["hit"] == "wall"
    assert info["metrics"]["collision_wall"] == 1.0 and info["metrics"]["collision_pedestrian"] == 0.0


def test_vector_envs_of_a_scenario():
    venv = groupnav.make_vec(4, scenario="crowd_navigation")
    obs, _ = venv.reset(seed=1)
    assert obs.shape[0] == 4
    for _ in range(5):
        obs, rewards, terminated, truncated, _ = venv.step(np.zeros(4, dtype=np.int64))
        assert np.isfinite(obs).all() and np.isfinite(rewards).all()
    gvec = gym.make_vec("groupnav/Scenario-v0", num_envs=2, vectorization_mode="vector_entry_point",
                        scenario="narrow_hallway")
    obs, _ = gvec.reset(seed=0)
    assert obs.shape[0] == 2


def test_the_suite_evaluation():
    result = groupnav.evaluate("orca", scenario=["narrow_doorway", "blind_corner"], trials=3)
    assert [s["setting"] for s in result["settings"]] == ["narrow_doorway", "blind_corner"]
    metrics = result["settings"][0]["policies"][0]["metrics"]
    assert "eval/collision_wall" in metrics and metrics["eval/success"]["n"] == 3

    def stop(obs):
        return np.zeros(len(obs), dtype=np.int64)

    mine = groupnav.evaluate(stop, scenario="frontal_approach", trials=2, name="stop")
    assert mine["settings"][0]["setting"] == "frontal_approach"


def test_a_model_that_cannot_see_walls_is_refused():
    with pytest.raises(ValueError, match="cannot see walls"):
        groupnav.evaluate(str(groupnav.shipped.model("groupnav")), scenario="narrow_doorway", trials=1)
    with pytest.raises(ValueError, match="not in the suite"):
        groupnav.ScenarioEnv(scenario="no_such_scene")


def test_scenario_envs_pickle_and_run_in_async_vectors():
    import pickle

    env = groupnav.ScenarioEnv(scenario="narrow_doorway")
    copy = pickle.loads(pickle.dumps(env))
    assert copy.setting == "narrow_doorway"
    copy.reset(seed=1)
    venv = gym.make_vec("groupnav/Scenario-v0", num_envs=2, vectorization_mode="async",
                        scenario="blind_corner")
    try:
        obs, _ = venv.reset(seed=0)
        obs, *_ = venv.step(np.zeros(2, dtype=np.int64))
        assert obs.shape[0] == 2 and np.isfinite(obs).all()
    finally:
        venv.close()


def test_wall_rows_in_the_observation():
    # wall-rows/1: the nearest pedestrians' rows, then wall pieces within 4 m, with masks.
    env = groupnav.ScenarioEnv(scenario="group_in_corridor", max_walls=12, max_humans=4)
    check_env(env, skip_render_check=True)
    obs, _ = env.reset(seed=2)
    assert obs.shape == (16, 14) and env.observation_space.shape == (16, 14)
    walls = obs[4:]
    real = walls[:, 13] == 1.0
    assert real.any(), "a 2.5 m corridor has walls within 4 m"
    # A wall row's clearance (its 13th feature) is within the sensing range.
    assert (walls[real, 12] <= 4.0 + 1e-5).all()
    # The raw observation keeps every pedestrian slot.
    raw = groupnav.ScenarioEnv(scenario="group_in_corridor", observation="raw", max_walls=12, max_humans=4)
    robs, _ = raw.reset(seed=2)
    assert robs["humans"].shape[0] == raw._core.slots
    plain, _ = groupnav.ScenarioEnv(scenario="group_in_corridor").reset(seed=2)
    assert plain.shape[0] == raw._core.slots


def test_vector_wall_rows_match_the_single_environment():
    venv = groupnav.make_vec(2, scenario="narrow_doorway", max_walls=12)
    obs, _ = venv.reset(seed=[4, 5])
    assert obs.shape == (2, 22, 14)
    for k, seed in enumerate([4, 5]):
        one, _ = groupnav.ScenarioEnv(scenario="narrow_doorway", max_walls=12).reset(seed=seed)
        assert np.array_equal(obs[k], one)
