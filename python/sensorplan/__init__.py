"""sensorplan: multi-objective sensor planning for an eye-on-hand camera.

Plans where a robot-mounted camera should take its pictures so that the 3-D reconstruction of an
object is accurate and the robot moves little (Dunn & Olague, 2004). The answer is a Pareto front of
sensing plans.
"""

from __future__ import annotations

from . import _core
from .kinematics import Robot, bundled_robots
from .motion import motion_cost
from .scenario import Scenario, ScenarioError

__version__: str = _core.__version__

__all__ = ["Robot", "Scenario", "ScenarioError", "__version__", "bundled_robots", "motion_cost"]


# Camera model and reconstruction uncertainty (camera.hpp, uncertainty.hpp).
from ._core import Camera, Intrinsics, NoiseModel, look_at_pose, viewing_sphere_point  # noqa: E402
from ._core import accuracy, image_noise, incidence_angle, point_covariance, triangulate  # noqa: E402

__all__ += ["Camera", "Intrinsics", "NoiseModel", "look_at_pose", "viewing_sphere_point"]
__all__ += ["accuracy", "image_noise", "incidence_angle", "point_covariance", "triangulate"]
