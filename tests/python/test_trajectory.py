"""Plans a robot can execute: PlanResult.trajectory and `sensorplan export`, checked against the
plan's own numbers (joints in visiting order, camera poses, visibility) and times recomputed from
the URDF velocity limits."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.cli import main
from sensorplan.results import read_results


def _quat_matrix(x: float, y: float, z: float, w: float) -> np.ndarray:
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)],
            [2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)],
            [2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)],
        ]
    )


def test_trajectory_is_the_plan_in_visiting_order(small_plan: sp.PlanResult) -> None:
    robot = small_plan.context.robot
    home = np.asarray(small_plan.scenario.robot.home)
    vmax = robot.max_velocity
    for i in range(len(small_plan)):
        traj = small_plan.trajectory(i)
        assert traj["joint_names"] == robot.joint_names
        assert traj["header"]["frame_id"] == robot.base_link
        points = traj["points"]
        order = small_plan.order[i]
        assert len(points) == len(order) + 1
        np.testing.assert_array_equal(points[0]["positions"], home)
        expected_t = 0.0
        previous = home
        for p, k in enumerate(order, start=1):
            q = small_plan.joints[i, k]
            np.testing.assert_array_equal(points[p]["positions"], q)
            expected_t += max(abs(q[j] - previous[j]) / vmax[j] for j in range(robot.dof))
            t = points[p]["time_from_start"]
            assert 0 <= t["nanosec"] < 1_000_000_000
            assert t["sec"] + t["nanosec"] * 1e-9 == pytest.approx(expected_t, abs=1e-9)
            assert points[p]["velocities"] == [0.0] * robot.dof
            previous = q
            view = traj["views"][p - 1]
            assert view["point"] == p
            assert view["viewpoint"] == k
            pose = small_plan.camera_poses[i, k]
            cam = view["camera_pose"]
            np.testing.assert_allclose(cam["matrix"], pose)
            np.testing.assert_allclose(cam["position"], pose[:3, 3])
            np.testing.assert_allclose(_quat_matrix(*cam["orientation"]), pose[:3, :3], atol=1e-12)
            # the features it sees: the scene's visibility of that camera
            vis = small_plan.context.scene.visibility(
                pose[None],
                np.array([[800.0, 0, 320], [0, 800.0, 240], [0, 0, 1]]),
                640,
                480,
            )[0][0]
            assert view["features"] == [int(j) for j in np.flatnonzero(vis)]
        json.dumps(traj)  # plain data
    with pytest.raises(IndexError):
        small_plan.trajectory(len(small_plan))


def test_export_json_and_csv(small_scenario: Path, tmp_path: Path) -> None:
    out = tmp_path / "run"
    assert main(["run", str(small_scenario), "-o", str(out), "--threads", "1"]) == 0
    data = read_results(out)
    assert main(["export", str(out), "--plan", "A"]) == 0
    traj = json.loads((out / "trajectory_A.json").read_text())
    a = next(i for i, label in data.labels.items() if label == "A")
    order = data.order[a]
    assert len(traj["points"]) == len(order) + 1
    np.testing.assert_array_equal(traj["points"][-1]["positions"], data.joints[a, order[-1]])
    target = tmp_path / "a.csv"
    assert main(["export", str(out), "--plan", "A", "--format", "csv", "-o", str(target)]) == 0
    rows = list(csv.DictReader(target.read_text().splitlines()))
    assert len(rows) == len(traj["points"])
    for row, point in zip(rows, traj["points"], strict=True):
        for name, value in zip(traj["joint_names"], point["positions"], strict=True):
            assert float(row[name]) == value
    assert rows[0]["features"] == ""
    assert rows[1]["features"] == " ".join(map(str, traj["views"][0]["features"]))
    assert main(["export", str(out), "--plan", "Z"]) == 2  # a clear error, not a crash
