"""groupnav.sweep on a local Ray cluster: a tiny sweep (2 configs x 2 seeds x 3 iterations,
5 trials per setting) in which one worker dies mid-run; every run ends as an uninterrupted
one would, the report equals a recomputation from the runs' own evaluations, a rerun trains
nothing, and bad sweeps are refused before anything runs."""

from __future__ import annotations

import json
import math
import os
from pathlib import Path

import pytest

ray = pytest.importorskip("ray")

import groupnav  # noqa: E402
from groupnav import sweep as gsweep  # noqa: E402
from conftest import ROOT  # noqa: E402

SMALL = (
    'name = "small"\niterations = 3\n[ppo]\nn_envs = 4\nn_steps = 8\nminibatch_size = 16\n'
    "epochs = 2\n[log]\neval_every = 0\neval_trials = 1\ncheckpoint_every = 1\n"
)


def _sweep_file(tmp: Path, extra: str = "") -> Path:
    (tmp / "small.toml").write_text(SMALL)
    path = tmp / "tiny.toml"
    path.write_text(
        'name = "tiny"\nseeds = [1, 2]\niterations = 3\n'
        f'[[configs]]\nname = "aware"\nconfig = "{tmp / "small.toml"}"\n'
        f'[[configs]]\nname = "unaware"\nconfig = "{tmp / "small.toml"}"\n'
        '[configs.override]\n"world.group_reward" = 0.0\n'
        '[eval]\nsettings = ["single/5", "stochastic/5"]\ntrials = 5\nseed = 3\n'
        "[resources]\ncpus = 1\nthreads = 1\nmax_retries = 2\n" + extra
    )
    return path


def test_a_sweep_survives_a_dead_worker_and_reports_what_its_runs_measured(tmp_path, monkeypatch):
    path = _sweep_file(tmp_path)
    out = tmp_path / "out"
    sweep = gsweep.load(path, ROOT)
    assert [r.id for r in sweep.runs] == ["aware/seed1", "aware/seed2", "unaware/seed1", "unaware/seed2"]
    monkeypatch.setenv(gsweep.CRASH_ENV, "aware/seed1")
    report = gsweep.run(sweep, str(out), str(ROOT), num_cpus=2)
    assert report["failed"] == {}
    assert report["trained"] == 4
    assert (out / "runs/aware/seed1/.crashed-once").exists(), "the worker did die once"
    # Every run's weights equal an uninterrupted run's of the same config and seed.
    for r in sweep.runs:
        d = out / "runs" / r.id
        straight = tmp_path / "straight" / r.id
        groupnav.train(d / "train.toml", out=straight, root=ROOT, seed=r.seed, iterations=3,
                       progress=False)
        assert (d / "train/checkpoint.safetensors").read_bytes() == (
            straight / "checkpoint.safetensors").read_bytes(), r.id
    # The report's numbers are the runs' own evaluations, recomputed.
    saved = json.loads((out / "report.json").read_text())
    for row in saved["rows"]:
        for key, m in row["metrics"].items():
            values = []
            for seed in (1, 2):
                ev = json.loads((out / "runs" / row["config"] / f"seed{seed}" / "eval.json").read_text())
                s = next(s for s in ev["settings"] if s["setting"] == row["setting"])
                cell = s["policies"][0]["metrics"][key]
                values.append(cell["total"] if key in ("eval/success", "eval/collision",
                                                       "eval/timeout", "eval/group_intersections")
                              else cell["mean"])
            finite = [v for v in values if v is not None and math.isfinite(v)]
            if finite:
                assert m["mean"] == pytest.approx(sum(finite) / len(finite), abs=1e-12), key
            assert m["values"] == [None if v is None or not math.isfinite(v) else v for v in values]
    for f in ("report.md", "report.csv", "report.json"):
        assert (out / f).stat().st_size > 0
    try:
        import matplotlib  # noqa: F401
    except ImportError:
        pass
    else:
        assert (out / "report.png").stat().st_size > 0
    # A rerun of the finished sweep trains nothing and gives the same report.
    monkeypatch.delenv(gsweep.CRASH_ENV)
    stamp = (out / "runs/aware/seed2/train/checkpoint.safetensors").stat().st_mtime_ns
    again = gsweep.run(gsweep.load(path, ROOT), str(out), str(ROOT), num_cpus=2)
    assert again["trained"] == 0
    assert (out / "runs/aware/seed2/train/checkpoint.safetensors").stat().st_mtime_ns == stamp
    assert json.loads((out / "report.json").read_text())["rows"] == saved["rows"]


def test_bad_sweeps_are_refused_before_anything_runs(tmp_path):
    path = _sweep_file(tmp_path)
    text = path.read_text()
    path.write_text(text.replace('"world.group_reward" = 0.0', '"world.group_rewad" = 0.0'))
    with pytest.raises(gsweep.SweepError, match="group_rewad"):
        gsweep.load(path, ROOT)
    path.write_text(text + '[grid]\n"ppo.ent_coef" = []\n')
    with pytest.raises(gsweep.SweepError, match="ppo.ent_coef"):
        gsweep.load(path, ROOT)
    path.write_text(text.replace("seeds = [1, 2]", "seeds = []"))
    with pytest.raises(gsweep.SweepError, match="seeds"):
        gsweep.load(path, ROOT)
    path.write_text(text.replace("cpus = 1", "cpus = 64"))
    with pytest.raises(gsweep.SweepError, match="cpus"):
        gsweep.run(gsweep.load(path, ROOT), str(tmp_path / "o1"), str(ROOT), num_cpus=2)
    # An output folder that holds another sweep.
    path.write_text(text)
    gsweep.prepare(gsweep.load(path, ROOT), str(tmp_path / "o2"), str(ROOT))
    path.write_text(text.replace("seeds = [1, 2]", "seeds = [7]"))
    with pytest.raises(gsweep.SweepError, match="another sweep"):
        gsweep.prepare(gsweep.load(path, ROOT), str(tmp_path / "o2"), str(ROOT))
    assert not (tmp_path / "o1" / "runs").exists() or not any((tmp_path / "o1" / "runs").rglob("train"))
