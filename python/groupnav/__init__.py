"""groupnav: group-aware robot navigation in crowds, from Python.

The paper's environment as a Gymnasium environment (``groupnav/GroupCrossing-v0``,
registered on import), the scenario suite's scenes with walls (``groupnav/Scenario-v0``,
``scenario="narrow_doorway"``), a vectorised environment stepped in Rust threads
(:func:`make_vec`), the social force simulator behind PySocialForce's API
(:mod:`groupnav.socialforce`), the paper's evaluation (:func:`evaluate`) and its
trainers (:func:`train`).
See ``docs/python.md``.
"""

from gymnasium.envs.registration import register

from ._groupnav import __version__
from . import shipped
from .env import GroupCrossingEnv, ScenarioEnv
from .evaluation import evaluate
from .policy import Policy
from .training import read_log, train
from .vector import GroupCrossingVectorEnv, make_vec

__all__ = [
    "GroupCrossingEnv",
    "GroupCrossingVectorEnv",
    "Policy",
    "ScenarioEnv",
    "__version__",
    "evaluate",
    "make_vec",
    "read_log",
    "shipped",
    "train",
]

register(
    id="groupnav/GroupCrossing-v0",
    entry_point="groupnav.env:GroupCrossingEnv",
    vector_entry_point="groupnav.vector:GroupCrossingVectorEnv",
)
register(
    id="groupnav/Scenario-v0",
    entry_point="groupnav.env:ScenarioEnv",
    vector_entry_point="groupnav.vector:ScenarioVectorEnv",
)
