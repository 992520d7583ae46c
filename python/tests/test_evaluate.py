"""`groupnav.evaluate` equals `cargo xtask eval`; a Python callable is scored by the same
code as the environment it would see."""

from __future__ import annotations

import numpy as np
import pytest

import groupnav
from conftest import ROOT, xtask_eval


@pytest.mark.parametrize("policy", ["orca", "models/group_aware.safetensors", "models/sarl.safetensors"])
def test_equals_xtask_eval(tmp_path, policy):
    spec = policy if not policy.endswith(".safetensors") else f"learned={policy}"
    want = xtask_eval(tmp_path, "--policy", spec, "--config", "configs/paper.toml",
                      "--trials", "4", "--seed", "3", "--humans", "10")
    path = policy if not policy.endswith(".safetensors") else str(ROOT / policy)
    got = groupnav.evaluate(path, setting="all", humans=10, trials=4, seed=3)
    strip = lambda s: {k: v for k, v in s.items() if k != "env_config"}
    assert [strip(s) for s in got["settings"]] == [strip(s) for s in want["settings"]]
    assert [s["env_config"]["humans"] for s in got["settings"]] == [
        s["env_config"]["humans"] for s in want["settings"]]


def test_a_callable_is_scored_on_the_scenes_the_env_gives():
    # A deterministic policy of the observation; the single environment run over the same
    # trials gives the same outcomes.
    def policy(obs):
        return (np.abs(obs[:, :, 7]).sum(axis=1) * 1000).astype(np.int64) % 81

    report = groupnav.evaluate(policy, setting="single", humans=5, trials=6, seed=2)
    summary = report["settings"][0]["policies"][0]
    assert summary["policy"] == "python"
    env = groupnav.GroupCrossingEnv(setting="single", humans=5)
    for i in range(6):
        obs, _ = env.reset(seed=2, options={"episode": i})
        while True:
            obs, _, terminated, truncated, info = env.step(int(policy(obs[None])[0]))
            if terminated or truncated:
                break
        # Every metric of trial i, as the environment reports it at the episode's end.
        for key, value in info["metrics"].items():
            want = summary["metrics"]["eval/" + key]["values"][i]
            assert (value is None and want is None) or value == want, (i, key, value, want)


def test_bad_input(tmp_path):
    with pytest.raises(FileNotFoundError, match="missing.safetensors"):
        groupnav.evaluate(str(tmp_path / "missing.safetensors"), trials=1)
    corrupt = tmp_path / "corrupt.safetensors"
    corrupt.write_bytes(b"not a model")
    with pytest.raises(ValueError, match="corrupt.safetensors"):
        groupnav.evaluate(str(corrupt), trials=1)
    with pytest.raises(ValueError, match="setting"):
        groupnav.evaluate("orca", setting="crowded", trials=1)
    with pytest.raises(TypeError, match="action indices"):
        groupnav.evaluate(lambda obs: np.zeros(len(obs)), setting="single", humans=5, trials=2)


def test_trajectories_equal_xtask_eval_trajectories(tmp_path):
    import json

    from conftest import xtask

    xtask("eval", "--policy", "learned=models/group_aware.safetensors", "--config",
          "configs/paper.toml", "--trials", "3", "--seed", "5", "--setting", "single",
          "--humans", "5", "--trajectories", "--out", str(tmp_path))
    want = [json.loads(l) for l in (tmp_path / "trajectories.jsonl").read_text().splitlines()]
    got = groupnav.evaluate(str(ROOT / "models/group_aware.safetensors"), setting="single",
                            humans=5, trials=3, seed=5, trajectories=True)
    assert got["trajectories"] == want
    assert "trajectories" not in groupnav.evaluate("straight", setting="single", humans=5,
                                                   trials=1, seed=5)
    # A callable's trials come back too, one per trial, with the actions it chose.
    report = groupnav.evaluate(lambda obs: np.zeros(len(obs), dtype=np.int64), setting="single",
                               humans=5, trials=2, seed=5, trajectories=True)
    assert len(report["trajectories"]) == 2
    assert all(set(a for a in t["actions"]) == {0} for t in report["trajectories"])
