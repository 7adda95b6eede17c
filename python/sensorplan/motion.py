"""Robot motion cost f2 of a sensing plan (paper Eq. 5) and the order of visiting its viewpoints."""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike

from . import _core
from .kinematics import Robot

__all__ = ["MOTION_METRICS", "VISITING_ORDERS", "motion_cost"]

MOTION_METRICS = ("joint", "weighted", "time", "cartesian")
VISITING_ORDERS = ("genome", "shortest")


def motion_cost(
    robot: Robot, joints: ArrayLike, metric: str = "joint", order: str = "genome", weights: ArrayLike | None = None
) -> tuple[float, list[int]]:
    """f2 = sum of Psi(Q(t), Q(t+1)) over the configurations ``joints`` (n, dof), and the order used.

    ``metric``: "joint" (Euclidean joint distance, the paper's), "weighted" (with per-joint
    ``weights``), "time" (max_j |dq_j| / vmax_j, seconds, URDF velocity limits) or "cartesian"
    (camera path length in metres). ``order``: "genome" visits the rows in the given order (the
    paper); "shortest" finds the cheapest open path (exact for n <= 8).
    """
    q = np.asarray(joints, dtype=np.float64)
    if q.ndim != 2 or q.shape[1] != robot.dof:
        raise ValueError(f"joints must have shape (n, {robot.dof}), got {q.shape}")
    w = np.zeros(0) if weights is None else np.asarray(weights, dtype=np.float64)
    cost, sequence = _core.motion_cost(robot.native, q, metric, order, w)
    return float(cost), list(sequence)
