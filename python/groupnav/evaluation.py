"""The paper's evaluation from Python: ``evaluate(policy, ...)`` scores a policy on the
paper's metrics over the paper's scenes (or, with ``scenario=``, over scenes of the
scenario suite) and returns ``results.json``'s structure.

``policy`` is a model file path (any shipped kind), a built-in robot name (``straight``,
``orca``, ``social-force``), or a callable from an observation batch
``(k, max_humans, 14)`` float32 to ``k`` discrete action indices (an SB3 or PyTorch agent
wrapped in a function). For a model path or a name it equals ``cargo xtask eval`` exactly.
"""

from __future__ import annotations

import json
import os
from typing import Any, Callable, Sequence

import numpy as np

from ._groupnav import JOINT_STATE_LEN, TrialBatch, evaluate_named, evaluate_scenarios_named

_BUILT_IN = ("straight", "orca", "social-force")


def _settings(
    setting: str | Sequence[str], humans: int | Sequence[int] | str
) -> list[tuple[str, int]]:
    groupings = ["single", "stochastic"] if setting == "all" else (
        [setting] if isinstance(setting, str) else list(setting)
    )
    if isinstance(humans, str):
        if humans != "all":
            raise ValueError(f"humans = {humans!r}: expected a count, counts or 'all'")
        counts: list[int] = [5, 10]
    else:
        counts = [humans] if isinstance(humans, int) else list(humans)
    return [(g, int(n)) for g in groupings for n in counts]


def evaluate(
    policy: str | os.PathLike | Callable[[np.ndarray], Any],
    setting: str | Sequence[str] = "all",
    humans: int | Sequence[int] | str = "all",
    trials: int = 250,
    seed: int = 0,
    world: str = "paper",
    config: str | None = None,
    name: str = "python",
    trajectories: bool = False,
    scenario: str | Sequence[str] | None = None,
    mcap: str | os.PathLike | None = None,
) -> dict[str, Any]:
    """Evaluates ``policy`` (see the module doc); returns ``{"seed", "trials", "policies",
    "reference", "settings": [...]}`` as ``results.json`` has it. With ``trajectories``,
    also ``"trajectories"``: every trial (setting by setting, in trial order) as a dict,
    the lines of ``cargo xtask eval --trajectories`` (``docs/trajectories.md``).
    ``scenario``: a suite name, a scenario file, a list of them, or ``"all"``, in place of
    the settings (``cargo xtask eval --scenario``: one entry per scenario); a model that
    cannot see walls is refused in a scene with walls. ``mcap``: a folder that receives
    every trial as an MCAP recording with Foxglove's schemas (``docs/deploy.md``)."""
    if trials < 1:
        raise ValueError(f"trials = {trials}: need at least one")
    if scenario is not None:
        return _evaluate_scenarios(policy, scenario, trials, seed, name, trajectories, mcap)
    settings = _settings(setting, humans)
    if callable(policy):
        runs = [
            _evaluate_callable(policy, g, n, trials, seed, world, config, name, trajectories,
                               mcap=mcap)
            for g, n in settings
        ]
        reports = [r for r, _ in runs]
        lines = "".join(t for _, t in runs) if trajectories else None
        label, names = name, [name]
    else:
        text = os.fspath(policy)
        if text in _BUILT_IN:
            spec = text
        else:
            if not os.path.exists(text):
                raise FileNotFoundError(f"model file {text} does not exist")
            spec = f"learned={text}"
        text, lines = evaluate_named(
            [spec], settings, trials, seed, "group-aware", world=world,
            config=None if config is None else str(config), trajectories=trajectories,
            mcap=None if mcap is None else os.fspath(mcap),
        )
        reports = json.loads(text)
        label = reports[0]["reference"] if reports else text
        names = [spec]
    result = {
        "seed": seed,
        "trials": trials,
        "policies": names,
        "reference": label,
        "settings": reports,
    }
    if trajectories:
        result["trajectories"] = [json.loads(line) for line in (lines or "").splitlines()]
    return result


def _spec(policy: str | os.PathLike) -> str:
    text = os.fspath(policy)
    if text in _BUILT_IN:
        return text
    if not os.path.exists(text):
        raise FileNotFoundError(f"model file {text} does not exist")
    return f"learned={text}"


def _evaluate_scenarios(policy, scenario, trials, seed, name, trajectories, mcap) -> dict[str, Any]:
    from .shipped import scenarios as suite

    given = suite() if scenario == "all" else (
        [scenario] if isinstance(scenario, (str, os.PathLike)) else list(scenario)
    )
    names: list[str] = [str(os.fspath(n)) for n in given]
    if callable(policy):
        runs = [
            _evaluate_callable(policy, "stochastic", 1, trials, seed, "default", None, name,
                               trajectories, scenario=s, mcap=mcap)
            for s in names
        ]
        reports = [r for r, _ in runs]
        lines = "".join(t for _, t in runs) if trajectories else None
        label, policies = name, [name]
    else:
        spec = _spec(policy)
        text, lines = evaluate_scenarios_named([spec], names, trials, seed, "group-aware",
                                               trajectories=trajectories,
                                               mcap=None if mcap is None else os.fspath(mcap))
        reports = json.loads(text)
        label = reports[0]["reference"] if reports else spec
        policies = [spec]
    result = {"seed": seed, "trials": trials, "policies": policies, "reference": label,
              "scenarios": names, "settings": reports}
    if trajectories:
        result["trajectories"] = [json.loads(line) for line in (lines or "").splitlines()]
    return result


def _evaluate_callable(policy, grouping, n, trials, seed, world, config, name, trajectories,
                       scenario=None, mcap=None):
    batch = TrialBatch(name, grouping, n, trials, seed, world=world,
                       config=None if config is None else str(config), scenario=scenario)
    rows = batch.rows
    while not batch.finished():
        k = len(batch.active())
        obs = np.empty((k, rows, JOINT_STATE_LEN + 1), dtype=np.float32)
        batch.observe(obs)
        actions = np.asarray(policy(obs))
        if actions.shape != (k,) or not np.issubdtype(actions.dtype, np.integer):
            raise TypeError(
                f"the policy returned {actions.dtype} of shape {actions.shape}; expected {k} action indices"
            )
        batch.step(np.ascontiguousarray(actions, dtype=np.int64))
    if mcap is not None:
        batch.write_mcap(os.fspath(mcap))
    return json.loads(batch.report()), batch.trajectories() if trajectories else ""
