"""The configs and Table I's models that ship inside the package, reachable from any
directory after ``pip install``.

They are embedded in the extension and written once, with the checkout's layout
(``configs/…``, ``models/…``), into a cache folder (``$GROUPNAV_DATA``, else
``$XDG_CACHE_HOME/groupnav/<version>``, else ``~/.cache/groupnav/<version>``), so the paths
inside the configs (``world.env_config = "configs/paper.toml"``, SocialNCE's
``data.expert``) resolve there as they do in a checkout::

    groupnav.train(groupnav.shipped.config("train/group_aware"), out="runs/mine")
    policy = groupnav.Policy.load(groupnav.shipped.model("group_aware"))
    groupnav.shipped.scenarios()  # the scenario suite's names (configs/scenarios/NAME.toml)
"""

from __future__ import annotations

import functools
import os
from pathlib import Path

from ._groupnav import __version__, scenario_names, shipped_files


@functools.lru_cache(maxsize=None)
def _written(base: Path) -> Path:
    """Writes the shipped files under `base` where one is missing or differs (each
    atomically), once per process and folder."""
    for rel, data in shipped_files():
        path = base / rel
        if path.is_file() and path.stat().st_size == len(data) and path.read_bytes() == data:
            continue
        path.parent.mkdir(parents=True, exist_ok=True)
        tmp = path.with_name(f".{path.name}.tmp")
        tmp.write_bytes(data)
        os.replace(tmp, path)
    return base


def root() -> Path:
    """The folder holding the shipped files (written, or rewritten where one differs, on
    first use in a process)."""
    env = os.environ.get("GROUPNAV_DATA")
    if env:
        return _written(Path(env))
    cache = os.environ.get("XDG_CACHE_HOME") or os.path.join(Path.home(), ".cache")
    return _written(Path(cache) / "groupnav" / __version__)


@functools.lru_cache(maxsize=None)
def _names() -> tuple[str, ...]:
    return tuple(rel for rel, _ in shipped_files())


def names() -> list[str]:
    """Every shipped file's path in the checkout's layout."""
    return list(_names())


def config(name: str) -> Path:
    """A shipped config by its name under ``configs/`` without ``.toml``, e.g.
    ``"paper"`` or ``"train/group_aware"``."""
    rel = f"configs/{name}.toml"
    if rel not in names():
        known = sorted(n[len("configs/"):-len(".toml")] for n in names() if n.startswith("configs/"))
        raise ValueError(f"config = {name!r}: not shipped; the shipped configs are {known}")
    return root() / rel


def model(name: str) -> Path:
    """A shipped model by its name under ``models/`` without ``.safetensors``, e.g.
    ``"group_aware"`` (Table I's six rows ship)."""
    rel = f"models/{name}.safetensors"
    if rel not in names():
        known = sorted(n[len("models/"):-len(".safetensors")] for n in names() if n.startswith("models/"))
        raise ValueError(f"model = {name!r}: not shipped; the shipped models are {known}")
    return root() / rel


def scenarios() -> list[str]:
    """The scenario suite's names, in its order (Francis et al. 2023's, then groupnav's
    group stressors); ``config("scenarios/" + name)`` is each one's file."""
    return list(scenario_names())
