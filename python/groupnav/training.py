"""Training from Python: ``train(config=...)`` runs groupnav's Rust trainers (PPO, SARL,
SocialNCE: the config's ``algorithm``) with the GIL released and leaves the same run folder
as ``cargo xtask train`` (``config.toml``, ``run.json``, ``log.csv``,
``checkpoint.safetensors``, ``model.safetensors``, ``curve.png``).

The config and ``out`` are read relative to ``root`` (the current directory unless given);
a path inside the config (``world.env_config``, ``data.expert``) relative to the config
file's folder or the nearest folder above it where it exists, so a checkout's config runs
from any directory. Ctrl-C stops the run after
the current unit of work with its checkpoint kept; ``resume=True`` continues it, bit-identical
to a run that was never interrupted.
"""

from __future__ import annotations

import csv
import os
import sys
import warnings
from typing import Any

from ._groupnav import train as _train


def _cell(text: str) -> Any:
    if text == "":
        return None
    for kind in (int, float):
        try:
            return kind(text)
        except ValueError:
            pass
    return text


def read_log(path: str | os.PathLike) -> list[dict[str, Any]]:
    """A run's ``log.csv`` as a list of dicts (numbers parsed, empty cells ``None``)."""
    with open(path, newline="") as f:
        return [{k: _cell(v) for k, v in row.items()} for row in csv.DictReader(f)]


def train(
    config: str | os.PathLike | None = None,
    out: str | os.PathLike | None = None,
    iterations: int | None = None,
    seed: int | None = None,
    resume: bool = False,
    stop_after: int | None = None,
    root: str | os.PathLike | None = None,
    progress: bool = True,
) -> list[dict[str, Any]]:
    """Trains ``config`` into ``out`` (default ``root/runs/<config name>``); without a
    config, the shipped group-aware one (:func:`groupnav.shipped.config`).

    ``iterations`` replaces the config's length (PPO iterations, SARL reinforcement
    episodes, SocialNCE epochs) and ``seed`` its master seed, as the command line's flags
    do; ``stop_after`` stops after that many units of this call (resumable). Returns the
    run's log, one dict per unit of work (:func:`read_log`; ``pandas.DataFrame(log)``
    makes a table of it). Raises ``FileNotFoundError`` for a missing config,
    ``ValueError`` for a bad config or run folder (naming the file and field) and
    ``RuntimeError`` if the trainer stops (a non-finite loss; the last checkpoint is kept).
    """
    for name, value in (("iterations", iterations), ("seed", seed), ("stop_after", stop_after)):
        if value is not None and (not isinstance(value, int) or value < 0):
            raise ValueError(f"{name} = {value!r}: expected a non-negative integer")
    root = os.getcwd() if root is None else os.fspath(root)
    if config is None:
        from .shipped import config as shipped_config

        config = shipped_config("train/group_aware")
    out_dir, done, total, finished, interrupted, _wall = _train(
        os.fspath(config),
        root,
        out=None if out is None else os.fspath(out),
        iterations=iterations,
        seed=seed,
        resume=resume,
        stop_after=stop_after,
        progress=progress and sys.stderr is not None,
    )
    if interrupted:
        warnings.warn(
            f"groupnav.train: interrupted at unit {done} of {total}; the checkpoint in "
            f"{out_dir} is kept (resume=True continues it)",
            stacklevel=2,
        )
    return read_log(os.path.join(out_dir, "log.csv"))
