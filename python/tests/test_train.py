"""groupnav.train: the same run folder as `cargo xtask train` (bit for bit), a stopped and
resumed run ends the same, the log comes back, and bad input is a clear error."""

from __future__ import annotations

from pathlib import Path

import pytest

import groupnav
from conftest import ROOT, xtask

SMALL = (
    'name = "small"\niterations = 3\n[ppo]\nn_envs = 4\nn_steps = 8\nminibatch_size = 16\n'
    "epochs = 2\n[log]\neval_every = 2\neval_trials = 1\ncheckpoint_every = 1\n"
)


@pytest.fixture()
def small(tmp_path: Path) -> Path:
    path = tmp_path / "small.toml"
    path.write_text(SMALL)
    return path


def _rows(log):
    assert isinstance(log, list) and all(isinstance(r, dict) for r in log)  # one return type
    return log


def test_a_checkout_config_trains_from_any_directory(tmp_path: Path, monkeypatch) -> None:
    # The shipped config names `configs/paper.toml`: found from the config file upward,
    # not from the working directory (here a temporary folder outside the checkout).
    monkeypatch.chdir(tmp_path)
    log = _rows(groupnav.train(ROOT / "configs/train/group_aware.toml", out="run",
                               iterations=1, stop_after=1, progress=False))
    assert len(log) == 1 and (tmp_path / "run" / "checkpoint.safetensors").exists()


def test_train_equals_cargo_xtask_train(tmp_path: Path, small: Path) -> None:
    log = _rows(groupnav.train(small, out=tmp_path / "py", root=ROOT, progress=False))
    assert [r["iteration"] for r in log] == [1, 2, 3]
    assert log[0]["eval_success_rate"] is None and log[2]["eval_success_rate"] is not None
    for f in ("config.toml", "run.json", "log.csv", "checkpoint.safetensors",
              "model.safetensors", "curve.png"):
        assert (tmp_path / "py" / f).stat().st_size > 0, f
    xtask("train", "--config", str(small), "--out", str(tmp_path / "rs"))
    assert (tmp_path / "py" / "checkpoint.safetensors").read_bytes() == (
        tmp_path / "rs" / "checkpoint.safetensors"
    ).read_bytes()
    # The model's weights too (its metadata names the config file it came from, the same).
    policy_py = groupnav.Policy.load(tmp_path / "py" / "model.safetensors")
    policy_rs = groupnav.Policy.load(tmp_path / "rs" / "model.safetensors")
    import numpy as np

    obs = np.zeros((1, 10, 14), dtype=np.float32)
    obs[0, :3, -1] = 1.0
    obs[0, :3, :13] = np.linspace(-1, 1, 39, dtype=np.float32).reshape(3, 13)
    np.testing.assert_array_equal(policy_py.forward(obs)[0], policy_rs.forward(obs)[0])


def test_a_stopped_run_resumes_to_the_same_end(tmp_path: Path, small: Path) -> None:
    groupnav.train(small, out=tmp_path / "a", root=ROOT, progress=False)
    part = _rows(groupnav.train(small, out=tmp_path / "b", root=ROOT, stop_after=1, progress=False))
    assert len(part) == 1
    full = _rows(groupnav.train(small, out=tmp_path / "b", root=ROOT, resume=True, progress=False))
    assert len(full) == 3
    assert (tmp_path / "a" / "checkpoint.safetensors").read_bytes() == (
        tmp_path / "b" / "checkpoint.safetensors"
    ).read_bytes()


def test_bad_input_is_a_clear_error(tmp_path: Path, small: Path) -> None:
    with pytest.raises(FileNotFoundError, match="nope.toml"):
        groupnav.train(tmp_path / "nope.toml", root=ROOT)
    bad = tmp_path / "bad.toml"
    bad.write_text("[ppo]\nn_envs = 0\n")
    with pytest.raises(ValueError, match="n_envs"):
        groupnav.train(bad, out=tmp_path / "bad", root=ROOT, progress=False)
    with pytest.raises(ValueError, match="no checkpoint"):
        groupnav.train(small, out=tmp_path / "none", root=ROOT, resume=True, progress=False)
    with pytest.raises(ValueError, match="iterations"):
        groupnav.train(small, iterations=-1, root=ROOT)
    groupnav.train(small, out=tmp_path / "done", root=ROOT, progress=False)
    with pytest.raises(ValueError, match="already holds a run"):
        groupnav.train(small, out=tmp_path / "done", root=ROOT, progress=False)


def test_ctrl_c_stops_after_the_unit_with_the_checkpoint_kept(tmp_path: Path) -> None:
    import signal
    import subprocess
    import sys
    import time

    cfg = tmp_path / "long.toml"
    cfg.write_text(SMALL.replace("iterations = 3", "iterations = 200").replace(
        "eval_every = 2", "eval_every = 0"))
    out = tmp_path / "run"
    # Python raises KeyboardInterrupt on SIGINT unless it started with SIGINT ignored (a
    # background job of a non-interactive shell, as CI may be): install the handler a
    # terminal session has.
    code = ("import signal; signal.signal(signal.SIGINT, signal.default_int_handler); "
            f"import groupnav; log = groupnav.train({str(cfg)!r}, out={str(out)!r}, "
            f"root={str(ROOT)!r}, progress=False); print('returned', len(log))")
    proc = subprocess.Popen([sys.executable, "-c", code], stdout=subprocess.PIPE,
                            stderr=subprocess.PIPE, text=True)
    log = out / "log.csv"
    deadline = time.time() + 120
    while time.time() < deadline and proc.poll() is None:
        if log.exists() and len(log.read_text().splitlines()) >= 3:
            break
        time.sleep(0.02)
    proc.send_signal(signal.SIGINT)
    stdout, stderr = proc.communicate(timeout=120)
    assert proc.returncode == 0, stderr
    assert "interrupted at unit" in stderr, (stdout, stderr)
    done = int(stdout.split()[-1])
    assert 2 <= done < 200, stdout
    assert len(log.read_text().splitlines()) == done + 1
    # The checkpoint holds exactly the units the log does: the run resumes to its end.
    rows = _rows(groupnav.train(cfg, out=out, root=ROOT, resume=True, progress=False))
    assert [r["iteration"] for r in rows] == list(range(1, 201))


def test_the_shipped_files_are_the_checkouts_and_train_from_anywhere(tmp_path, monkeypatch):
    monkeypatch.setenv("GROUPNAV_DATA", str(tmp_path / "data"))
    for rel in groupnav.shipped.names():
        assert (groupnav.shipped.root() / rel).read_bytes() == (ROOT / rel).read_bytes(), rel
    assert "models/group_aware.safetensors" in groupnav.shipped.names()
    with pytest.raises(ValueError, match="not shipped"):
        groupnav.shipped.model("nonexistent")
    policy = groupnav.Policy.load(groupnav.shipped.model("group_aware"))
    assert policy.name == "group-aware"
    # The default config is the shipped one, and its world resolves in the cache folder.
    monkeypatch.chdir(tmp_path)
    log = _rows(groupnav.train(out="run", iterations=1, stop_after=1, progress=False))
    assert len(log) == 1
