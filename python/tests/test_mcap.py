"""`groupnav.evaluate(..., mcap=DIR)` and `cargo xtask eval --mcap DIR`: every trial as an
MCAP file with Foxglove's schemas, read back by the `mcap` package (not our writer's code)."""

from __future__ import annotations

import json

import pytest

from conftest import ROOT, xtask
import groupnav

reader = pytest.importorskip("mcap.reader")


def read(path):
    """Schema names by topic, and every message as (topic, log time, JSON)."""
    with open(path, "rb") as f:
        r = reader.make_reader(f)
        summary = r.get_summary()
        assert summary is not None and summary.statistics is not None
        schemas = {c.topic: summary.schemas[c.schema_id].name for c in summary.channels.values()}
        messages = [(ch.topic, m.log_time, json.loads(m.data)) for _, ch, m in r.iter_messages()]
    return schemas, messages


def check_trial(path, humans: int, walls: bool) -> None:
    schemas, messages = read(path)
    assert schemas == {"/scene": "foxglove.SceneUpdate", "/robot": "foxglove.PoseInFrame",
                       "/step": "groupnav.Step"}
    times = [t for _, t, _ in messages]
    assert times == sorted(times)
    scenes = [m for topic, _, m in messages if topic == "/scene"]
    steps = [m for topic, _, m in messages if topic == "/step"]
    assert len(scenes) == len(steps) + 1  # the start and every step
    ids = {e["id"] for e in scenes[0]["entities"]}
    assert {"people", "robot", "goal", "group_hulls", "attention"} <= ids
    assert ("walls" in ids) == walls
    people = next(e for e in scenes[0]["entities"] if e["id"] == "people")
    assert len(people["cylinders"]) <= humans
    assert steps[-1]["outcome"] in {"success", "collision", "timeout"}


def test_evaluate_writes_a_recording_per_trial(tmp_path):
    out = tmp_path / "mcap"
    groupnav.evaluate(ROOT / "models/group_aware.safetensors", setting="single", humans=5, trials=2,
                      mcap=out)
    files = sorted(out.glob("*.mcap"))
    assert [f.name for f in files] == ["group-aware_single_5_trial0.mcap",
                                       "group-aware_single_5_trial1.mcap"]
    for f in files:
        check_trial(f, 5, walls=False)
    # The attention behind each action is in the scene: one weight per pedestrian.
    _, messages = read(files[0])
    first = next(m for topic, _, m in messages if topic == "/scene")
    texts = next(e for e in first["entities"] if e["id"] == "attention")["texts"]
    assert len(texts) == 5 and all(0.0 <= float(t["text"]) <= 1.0 for t in texts)


def test_a_callable_policy_and_a_scenario_with_walls(tmp_path):
    out = tmp_path / "mcap"
    groupnav.evaluate(lambda obs: [0] * len(obs), scenario="narrow_doorway", trials=1, mcap=out,
                      name="still")
    (f,) = out.glob("*.mcap")
    check_trial(f, 1000, walls=True)


def test_xtask_eval_mcap(tmp_path):
    out = tmp_path / "mcap"
    xtask("eval", "--policy", "orca", "--setting", "stochastic", "--humans", "5", "--trials", "2",
          "--out", str(tmp_path / "eval"), "--mcap", str(out))
    files = sorted(out.glob("*.mcap"))
    assert len(files) == 2
    check_trial(files[1], 5, walls=False)


def test_a_wall_aware_model_records_its_attention_on_walls(tmp_path):
    # groupnav-walls in a 2.5 m corridor: every instant but the last shows the wall pieces
    # its wall rows held behind the next action, as orange lines with their weights.
    out = tmp_path / "mcap"
    groupnav.evaluate(ROOT / "models/groupnav_walls.safetensors", scenario="group_in_corridor",
                      trials=1, mcap=out)
    (f,) = out.glob("*.mcap")
    check_trial(f, 1000, walls=True)
    _, messages = read(f)
    scenes = [m for topic, _, m in messages if topic == "/scene"]
    pieces = [next((e for e in s["entities"] if e["id"] == "wall_attention"), None) for s in scenes]
    assert all(p is not None for p in pieces[:-1]) and pieces[-1] is None
    for p in pieces[:-1]:
        assert 1 <= len(p["lines"]) <= 12 and len(p["texts"]) == len(p["lines"])
        assert all(len(line["points"]) == 2 for line in p["lines"])
        assert all(0.0 <= float(t["text"]) <= 1.0 for t in p["texts"])
