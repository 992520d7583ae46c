"""Shared helpers of the Python tests: the repository root and `cargo xtask` runs."""

from __future__ import annotations

import json
import shutil
import subprocess
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def xtask(*args: str) -> str:
    """Runs `cargo xtask ARGS` in the repository (it is built by then in CI)."""
    if shutil.which("cargo") is None:
        pytest.skip("cargo is not on PATH")
    out = subprocess.run(
        ["cargo", "xtask", *args], cwd=ROOT, check=True, capture_output=True, text=True
    )
    return out.stdout


def xtask_eval(tmp_path: Path, *args: str) -> dict:
    """`cargo xtask eval ARGS --out TMP`'s results.json."""
    xtask("eval", *args, "--out", str(tmp_path))
    return json.loads((tmp_path / "results.json").read_text())
