"""`groupnav.Policy`: every shipped kind loads; `act`/`forward` on observations;
`command` from world-frame states equals what `cargo xtask eval` did in the same states."""

from __future__ import annotations

import json

import numpy as np
import pytest

import groupnav
from conftest import ROOT, xtask
from groupnav.deploy import Controller
from groupnav.policy import polylines


def replay(tmp_path, model: str, continuous: bool, trials: int = 2, shield: bool = False):
    """Drives the env by `command` on its own world state over trials of `cargo xtask
    eval --trajectories`, checking each command against the recorded robot velocity."""
    spec = f"learned={model}+shield" if shield else f"learned={model}"
    xtask("eval", "--policy", spec, "--config", "configs/paper.toml",
          "--setting", "single", "--humans", "10", "--trials", str(trials), "--seed", "4",
          "--trajectories", "--out", str(tmp_path))
    recorded = [json.loads(l) for l in (tmp_path / "trajectories.jsonl").read_text().splitlines()]
    policy = groupnav.Policy.load(ROOT / model, shield=shield)
    env = groupnav.GroupCrossingEnv(setting="single", humans=10,
                                    actions="continuous" if continuous else "discrete")
    table = env.action_velocities()
    for i, trial in enumerate(recorded):
        env.reset(seed=4, options={"episode": i})
        for step in trial["steps"]:
            robot, goal, peds = env.world_state()
            v = np.array(policy.command(robot, goal, peds))
            if continuous:
                np.testing.assert_allclose(v, step["robot_velocity"], atol=1e-9)
                env.step(v)
            else:
                np.testing.assert_array_equal(v, step["robot_velocity"])
                env.step(int(np.argmin(np.linalg.norm(table - v, axis=1))))
        assert env.done
    return policy


def test_the_actor_critic_commands_what_the_evaluation_did(tmp_path):
    policy = replay(tmp_path, "models/group_aware.safetensors", continuous=False)
    assert (policy.name, policy.kind) == ("group-aware", "actor-critic")
    assert policy.config["train_config"]["name"] == "group-aware"


def test_a_shielded_policy_commands_what_the_evaluation_did(tmp_path):
    policy = replay(tmp_path, "models/groupnav.safetensors", continuous=False, trials=4, shield=True)
    assert policy.name == "groupnav+shield"
    with pytest.raises(TypeError, match="shield"):
        policy.act(np.zeros((1, 10, 14), dtype=np.float32))


def test_socialnce_commands_what_the_evaluation_did(tmp_path):
    policy = replay(tmp_path, "models/socialnce.safetensors", continuous=True)
    assert policy.kind == "socialnce"


def test_act_and_forward_agree_with_the_environment():
    policy = groupnav.Policy.load(ROOT / "models/group_aware.safetensors")
    env = groupnav.GroupCrossingEnv(setting="stochastic", humans=10)
    obs = np.stack([env.reset(seed=1, options={"episode": i})[0] for i in range(5)])
    logits, values, attention = policy.forward(obs)
    assert logits.shape == (5, 81) and values.shape == (5,) and attention.shape == (5, 10)
    np.testing.assert_allclose(attention.sum(axis=1), 1.0, rtol=1e-5)
    actions = policy.act(obs)
    np.testing.assert_array_equal(actions, logits.argmax(axis=1))
    # One observation's command is the action the batch gives it.
    env.reset(seed=1, options={"episode": 3})
    robot, goal, peds = env.unwrapped._core.world_state()
    np.testing.assert_array_equal(policy.command(robot, goal, peds), env.action_velocities()[actions[3]])


def test_sarl_loads_and_acts_from_the_world_state():
    policy = groupnav.Policy.load(ROOT / "models/sarl.safetensors")
    assert policy.kind == "sarl"
    assert policy.config["acting"]["kind"] == "value-lookahead"
    vx, vy = policy.command((0.0, -4.0, 0.0, 0.0), (0.0, 4.0), np.array([[5.0, 5.0, 0.0, 0.0]]))
    assert np.hypot(vx, vy) <= 1.0 + 1e-12
    with pytest.raises(TypeError, match="command"):
        policy.act(np.zeros((1, 10, 14), dtype=np.float32))


def test_bad_input(tmp_path):
    with pytest.raises(FileNotFoundError, match="nothing.safetensors"):
        groupnav.Policy.load(tmp_path / "nothing.safetensors")
    bad = tmp_path / "bad.safetensors"
    bad.write_bytes(b"\x00" * 16)
    with pytest.raises(ValueError, match="bad.safetensors"):
        groupnav.Policy.load(bad)
    policy = groupnav.Policy.load(ROOT / "models/group_aware.safetensors")
    with pytest.raises(TypeError, match="float32"):
        policy.act(np.zeros((1, 10, 14)))
    with pytest.raises(ValueError, match=r"\[1, 10, 14\]"):
        policy.act(np.zeros((1, 9, 14), dtype=np.float32))
    with pytest.raises(ValueError, match="reads 10 rows"):
        policy.command((0, 0, 0, 0), (0, 4), np.zeros((12, 4)))
    with pytest.raises(ValueError, match=r"\(k, 4\)"):
        policy.command((0, 0, 0, 0), (0, 4), np.zeros((3, 2)))


def test_trajectories_carry_actions_and_outputs(tmp_path):
    # `--trajectories` lines: each step's action index and what the policy computed; the
    # actor-critic's logits give its action, SARL's values give its action.
    xtask("eval", "--policy", "learned=models/group_aware.safetensors", "--policy",
          "learned=models/sarl.safetensors", "--policy", "orca", "--config", "configs/paper.toml",
          "--setting", "single", "--humans", "5", "--trials", "2", "--trajectories",
          "--out", str(tmp_path))
    lines = [json.loads(l) for l in (tmp_path / "trajectories.jsonl").read_text().splitlines()]
    seen = set()
    for t in lines:
        assert len(t["actions"]) == len(t["steps"]) and t["robot_start_velocity"] == [0.0, 0.0]
        if t["policy"] == "group-aware":
            assert [int(np.argmax(l)) for l in t["logits"]] == t["actions"]
        elif t["policy"] == "sarl":
            # Its values are over its own candidates; where those are not the world's (the
            # fork's exponential speeds in the paper's world) it acts by velocity.
            assert all(len(v) == 81 for v in t["action_values"])
            if set(t["actions"]) != {None}:
                assert [int(np.argmax(v)) for v in t["action_values"]] == t["actions"]
        else:
            assert set(t["actions"]) == {None} and "logits" not in t
        seen.add(t["policy"])
    assert seen == {"group-aware", "sarl", "orca"}


def test_value_is_the_value_head():
    policy = groupnav.Policy.load(ROOT / "models/group_aware.safetensors")
    env = groupnav.GroupCrossingEnv(setting="single", humans=10)
    obs, _ = env.reset(seed=0)
    robot, goal, peds = env.unwrapped._core.world_state()
    _, values, _ = policy.forward(obs)
    assert policy.value(robot, goal, peds) == pytest.approx(float(values[0]), abs=1e-6)


def test_a_non_finite_observation_is_refused_by_name():
    policy = groupnav.Policy.load(ROOT / "models/group_aware.safetensors")
    obs = np.zeros((2, 10, 14), dtype=np.float32)
    obs[1, 3, 5] = np.nan
    for call in (policy.act, policy.forward):
        with pytest.raises(ValueError, match=r"obs\[1, 3, 5\] = NaN"):
            call(obs)
    assert policy.act(obs[:1]).shape == (1,)


def test_walls_reach_only_a_model_that_sees_them():
    env = groupnav.GroupCrossingEnv(scenario="narrow_doorway", observation="raw")
    _, info = env.reset(seed=0)
    robot, goal, peds = env.unwrapped._core.world_state()
    segments = info["walls"]
    policy = groupnav.Policy.load(ROOT / "models/groupnav.safetensors")
    assert (policy.rows, policy.wall_rows, policy.sees_walls) == (10, 0, False)
    with pytest.raises(ValueError, match="cannot see walls"):
        policy.command(robot, goal, peds, walls=segments)
    with pytest.raises(ValueError, match="cannot see walls"):
        Controller(policy, goal, walls=segments)
    # Every form of a map is the same walls.
    as_segments = polylines(segments)
    as_polylines = polylines([np.asarray(p) for p, _ in as_segments])
    as_dicts = polylines([{"points": p, "closed": c} for p, c in as_segments])
    assert as_segments == as_polylines == as_dicts and len(as_segments) == len(segments)
    with pytest.raises(ValueError, match=r"walls\[0\] has shape"):
        polylines([[1.0, 2.0, 3.0]])


def test_the_wall_model_acts_alike_from_rows_and_from_a_map():
    # groupnav-walls on the environment's wall-rows/1 observation, and from world-frame
    # states with the scene's walls as a static map: the same action at every step.
    # In the scene's own world (its robot, pedestrians' radius and time step).
    scene = groupnav.shipped.config("scenarios/group_at_doorway")
    policy = groupnav.Policy.load(groupnav.shipped.model("groupnav_walls"), config=scene)
    assert (policy.name, policy.rows, policy.wall_rows, policy.sees_walls) == ("groupnav-walls", 10, 12, True)
    env = groupnav.ScenarioEnv(scenario="group_at_doorway", max_walls=12)
    obs, _ = env.reset(seed=3)
    velocities = env.action_velocities()
    steps = 0
    for _ in range(60):
        action = int(policy.act(obs[None])[0])
        robot, goal, peds = env.world_state()
        command = policy.command(robot, goal, peds, walls=env.walls)
        assert np.allclose(command, velocities[action], atol=1e-9), steps
        obs, _, terminated, truncated, _ = env.step(action)
        steps += 1
        if terminated or truncated:
            break
    assert steps > 10
