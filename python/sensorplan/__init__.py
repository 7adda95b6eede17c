"""sensorplan: multi-objective sensor planning for an eye-on-hand camera.

Plans where a robot-mounted camera should take its pictures so that the 3-D reconstruction of an
object is accurate and the robot moves little (Dunn & Olague, 2004). The answer is a Pareto front of
sensing plans.
"""

from __future__ import annotations

from types import ModuleType as _ModuleType

from . import _core, problems
from ._core import (
    Camera,
    Intrinsics,
    NoiseModel,
    accuracy,
    image_noise,
    incidence_angle,
    look_at_pose,
    point_covariance,
    triangulate,
    viewing_sphere_point,
)
from .evolution import (
    GenerationRecord,
    Nsga2Result,
    Problem,
    crowding_distance,
    hypervolume,
    non_dominated_sort,
    nsga2,
)
from .kinematics import Robot, bundled_robots
from .motion import motion_cost
from .planner import PlanResult, plan
from .scenario import InfeasibleScenario, Scenario, ScenarioError
from .scene import Box, Environment, Features, Mesh, RobotCollision, Scene, bundled_object, bundled_objects

__version__: str = _core.__version__

__all__ = [
    "Box",
    "Camera",
    "Environment",
    "Features",
    "GenerationRecord",
    "InfeasibleScenario",
    "Intrinsics",
    "Mesh",
    "NoiseModel",
    "Nsga2Result",
    "PlanResult",
    "Problem",
    "Robot",
    "RobotCollision",
    "Scenario",
    "ScenarioError",
    "Scene",
    "__version__",
    "accuracy",
    "bundled_object",
    "bundled_objects",
    "bundled_robots",
    "crowding_distance",
    "hypervolume",
    "image_noise",
    "incidence_angle",
    "look_at_pose",
    "motion_cost",
    "non_dominated_sort",
    "nsga2",
    "plan",
    "point_covariance",
    "problems",
    "sweep",
    "triangulate",
    "viewing_sphere_point",
]


def __getattr__(name: str) -> _ModuleType:
    """``sensorplan.sweep``, imported on first use: `sensorplan run` needs none of it (its models,
    its analysis and moocore's data helpers) and starts faster without (docs/benchmarks.md)."""
    if name == "sweep":
        import importlib

        return importlib.import_module(".sweep", __name__)
    raise AttributeError(f"module {__name__!r} has no attribute {name!r}")
