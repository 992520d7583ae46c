"""Shared helpers of the Python tests: the repository root and `cargo xtask` runs."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
from pathlib import Path

# Before numpy is imported: on a processor with AVX-512, numpy 2 computes `exp`, `arctan2`
# and the like with its own vector code, whose last bits differ from the C library's, so
# PySocialForce gives other bits there than elsewhere (a 1-ulp change can flip PySocialForce's
# sign(θ) and its force by 6e-4: docs/socialforce.md). The tests that hold groupnav's
# bit-exact profile against the package run it on the C library's bits.
os.environ.setdefault("NPY_DISABLE_CPU_FEATURES", "X86_V4 AVX512_ICL AVX512_SPR")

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
