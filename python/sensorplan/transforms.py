"""Rigid transforms as the scenario states them: a translation and URDF roll-pitch-yaw angles, as a 4x4
homogeneous matrix or its rotation. One place for the convention, for the planner that builds the
scene and for the figures that draw it."""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["pose_matrix", "quaternion_rotation", "rpy_rotation"]


def pose_matrix(xyz: Any, rpy: Any) -> NDArray[np.float64]:
    """4x4 transform from a translation and URDF roll-pitch-yaw (R = Rz(yaw) Ry(pitch) Rx(roll))."""
    r, p, y = (float(v) for v in rpy)
    cr, sr, cp, sp_, cy, sy = math.cos(r), math.sin(r), math.cos(p), math.sin(p), math.cos(y), math.sin(y)
    T = np.eye(4)
    T[:3, :3] = [
        [cy * cp, cy * sp_ * sr - sy * cr, cy * sp_ * cr + sy * sr],
        [sy * cp, sy * sp_ * sr + cy * cr, sy * sp_ * cr - cy * sr],
        [-sp_, cp * sr, cp * cr],
    ]
    T[:3, 3] = [float(v) for v in xyz]
    return T


def rpy_rotation(rpy: Any) -> NDArray[np.float64]:
    """3x3 rotation of URDF roll-pitch-yaw angles (as in :func:`pose_matrix`)."""
    return pose_matrix([0, 0, 0], rpy)[:3, :3]


def quaternion_rotation(xyzw: Any) -> NDArray[np.float64]:
    """3x3 rotation of a unit quaternion (x, y, z, w), as ROS and URDF tools write it."""
    x, y, z, w = (float(v) for v in xyzw)
    n = math.sqrt(x * x + y * y + z * z + w * w)
    x, y, z, w = x / n, y / n, z / n, w / n
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )
