"""sensorplan: multi-objective sensor planning for an eye-on-hand camera.

Plans where a robot-mounted camera should take its pictures so that the 3-D reconstruction of an
object is accurate and the robot moves little (Dunn & Olague, 2004). The answer is a Pareto front of
sensing plans.
"""

from __future__ import annotations

from . import _core

__version__: str = _core.__version__

__all__ = ["__version__"]

from . import problems
from .evolution import (
    GenerationRecord,
    Nsga2Result,
    Problem,
    crowding_distance,
    hypervolume,
    non_dominated_sort,
    nsga2,
)

__all__ += [
    "GenerationRecord",
    "Nsga2Result",
    "Problem",
    "crowding_distance",
    "hypervolume",
    "non_dominated_sort",
    "nsga2",
    "problems",
]
