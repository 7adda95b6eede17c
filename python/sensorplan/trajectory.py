"""Plans a robot can execute: one plan's joint waypoints laid out like ROS ``trajectory_msgs/JointTrajectory``.

``joint_trajectory(...)``, through ``PlanResult.trajectory(i)`` or ``RunData.trajectory(i)``, gives
a dict with ``joint_names`` and ``points`` (``positions``, ``velocities`` (zeros: the robot stops at
every view), ``time_from_start`` as ``{sec, nanosec}``): home first, then every view in visiting
order, so it loads into robot tooling without conversion. Times come from the velocity limits as the
``time`` motion metric has them: a leg takes max_j |dq_j| / vmax_j (joints without a limit do not
count). Beside the points, ``views`` gives for each view (point 1, 2, ...) the camera pose in the
world (position, quaternion x y z w, and the 4x4 matrix), its viewpoint on the sphere (and its
distance from the centre, ``distance_m``, when the distance is free) and the features it sees.
``write_trajectory`` writes it as JSON or as CSV (one row per point).
"""

from __future__ import annotations

import csv
import io
import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .kinematics import Robot

__all__ = ["FORMATS", "joint_trajectory", "leg_seconds", "trajectory_csv", "write_trajectory"]

FORMATS = ("json", "csv")


def leg_seconds(qa: NDArray[np.float64], qb: NDArray[np.float64], max_velocity: NDArray[np.float64]) -> float:
    """Seconds of the move qa -> qb with every joint at most at its velocity limit (the ``time`` metric)."""
    finite = np.isfinite(max_velocity) & (max_velocity > 0)
    if not finite.any():
        raise ValueError("the robot has no joint velocity limits: trajectory times cannot be given")
    return float(np.max(np.abs(np.asarray(qb) - np.asarray(qa))[finite] / max_velocity[finite]))


def _quaternion(R: NDArray[np.float64]) -> list[float]:
    """(x, y, z, w) of a rotation matrix, w >= 0."""
    w = math.sqrt(max(0.0, 1.0 + R[0, 0] + R[1, 1] + R[2, 2])) / 2
    x = math.copysign(math.sqrt(max(0.0, 1.0 + R[0, 0] - R[1, 1] - R[2, 2])) / 2, R[2, 1] - R[1, 2])
    y = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] + R[1, 1] - R[2, 2])) / 2, R[0, 2] - R[2, 0])
    z = math.copysign(math.sqrt(max(0.0, 1.0 - R[0, 0] - R[1, 1] + R[2, 2])) / 2, R[1, 0] - R[0, 1])
    return [x, y, z, w]


def joint_trajectory(
    robot: Robot,
    home: NDArray[np.float64],
    joints: NDArray[np.float64],
    order: NDArray[np.int64],
    camera_poses: NDArray[np.float64],
    visible: NDArray[np.bool_],
    viewpoints: NDArray[np.float64],
    plan: dict[str, Any],
    distances: NDArray[np.float64] | None = None,
) -> dict[str, Any]:
    """One plan as a JointTrajectory-like dict (module doc): ``joints`` (n, dof), ``camera_poses``
    (n, 4, 4) in the world, ``visible`` (n, m), ``viewpoints`` (n, 2) and, for a free camera
    distance, ``distances`` (n,) in genome order, visited in ``order``; ``plan`` (its index, label,
    f1, f2) is recorded as it is."""
    vmax = robot.max_velocity
    visit = [int(i) for i in order]
    waypoints = [np.asarray(home, dtype=float)] + [np.asarray(joints[i], dtype=float) for i in visit]
    points, views, t = [], [], 0.0
    for p, q in enumerate(waypoints):
        if p > 0:
            t += leg_seconds(waypoints[p - 1], q, vmax)
        sec = math.floor(t)
        points.append(
            {
                "positions": [float(v) for v in q],
                "velocities": [0.0] * robot.dof,
                "time_from_start": {"sec": int(sec), "nanosec": round((t - sec) * 1e9) % 1_000_000_000},
            }
        )
    for p, i in enumerate(visit, start=1):
        pose = np.asarray(camera_poses[i], dtype=float)
        distance = {} if distances is None else {"distance_m": float(distances[i])}
        views.append(
            {
                "point": p,
                "viewpoint": i,
                "alpha_deg": float(viewpoints[i, 0]),
                "beta_deg": float(viewpoints[i, 1]),
                **distance,
                "camera_pose": {
                    "frame_id": "world",
                    "position": [float(v) for v in pose[:3, 3]],
                    "orientation": _quaternion(pose[:3, :3]),
                    "matrix": [[float(v) for v in row] for row in pose],
                },
                "features": [int(j) for j in np.flatnonzero(visible[i])],
            }
        )
    return {
        "header": {"frame_id": robot.base_link},
        "joint_names": robot.joint_names,
        "points": points,
        "views": views,
        "plan": plan,
    }


def trajectory_csv(traj: dict[str, Any]) -> str:
    """One row per point: time [s], the joints, then the view's camera position and quaternion (and
    its distance from the sphere's centre when the distance is free) and the features it sees
    (space-separated; empty for home)."""
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    names = traj["joint_names"]
    free = any("distance_m" in v for v in traj["views"])
    camera = ["x", "y", "z", "qx", "qy", "qz", "qw", *(["distance_m"] if free else [])]
    w.writerow(["point", "time_from_start", *names, *camera, "features"])
    views = {v["point"]: v for v in traj["views"]}
    for p, pt in enumerate(traj["points"]):
        t = pt["time_from_start"]["sec"] + pt["time_from_start"]["nanosec"] * 1e-9
        v = views.get(p)
        distance = [v["distance_m"]] if v and free else []
        cam = [*v["camera_pose"]["position"], *v["camera_pose"]["orientation"], *distance] if v else [""] * len(camera)
        feats = " ".join(str(j) for j in v["features"]) if v else ""
        w.writerow([p, repr(t), *(repr(x) for x in pt["positions"]), *(repr(c) if c != "" else c for c in cam), feats])
    return out.getvalue()


def write_trajectory(traj: dict[str, Any], path: str | Path, fmt: str = "json") -> Path:
    """Write a trajectory as JSON or CSV."""
    if fmt not in FORMATS:
        raise ValueError(f"format must be one of {', '.join(FORMATS)}, got {fmt!r}")
    path = Path(path)
    text = json.dumps(traj, indent=2) + "\n" if fmt == "json" else trajectory_csv(traj)
    path.write_text(text)
    return path
