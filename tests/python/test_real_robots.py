"""Robot descriptions as they ship: the UR5 and the Franka Panda of example-robot-data (vendored under
tests/data/example-robot-data with their licences), meshes referenced as ``package://``.

Loaded every way a user points at the package folder; FK checked against pinocchio (an independent
URDF implementation) on random configurations; planned (a short run), with every plan's joints
checked by FK against the camera poses the plan reports."""

from __future__ import annotations

import os
import shutil
from pathlib import Path

import numpy as np
import pytest

import sensorplan as sp

DATA = Path(__file__).resolve().parents[1] / "data"
ERD = DATA / "example-robot-data" / "robots"
UR5 = ERD / "ur_description" / "urdf" / "ur5_robot.urdf"
PANDA = ERD / "panda_description" / "urdf" / "panda.urdf"

#: (urdf, base link, tip link, a home configuration within the limits)
ROBOTS = {
    "ur5": (UR5, "base_link", "tool0", [0.0, -1.2, 1.4, -1.8, -1.57, 0.0]),
    "panda": (PANDA, "panda_link0", "panda_hand_tcp", [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785]),
}


@pytest.fixture(autouse=True)
def _no_ros_environment(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.delenv("ROS_PACKAGE_PATH", raising=False)
    monkeypatch.delenv("AMENT_PREFIX_PATH", raising=False)


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_loads_as_shipped_through_its_own_folders(name: str) -> None:
    """Without any setting: the URDF's parents hold the package folder example-robot-data/."""
    urdf, base, tip, _ = ROBOTS[name]
    robot = sp.Robot.from_urdf(urdf, base, tip)
    assert robot.dof == (6 if name == "ur5" else 7)
    assert robot.native.n_collision_shapes >= robot.dof


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_package_dirs_and_environment(name: str, tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A URDF copied away from its package finds its meshes only through package_dirs, ROS_PACKAGE_PATH
    or AMENT_PREFIX_PATH; without them the error names the URI, the places tried and the key."""
    urdf, base, tip, _ = ROBOTS[name]
    copy = tmp_path / "elsewhere" / urdf.name
    copy.parent.mkdir()
    shutil.copy(urdf, copy)
    with pytest.raises(FileNotFoundError) as info:
        sp.Robot.from_urdf(copy, base, tip)
    msg = str(info.value)
    assert "package://example-robot-data/robots/" in msg
    assert "package_dirs" in msg and "'example-robot-data/'" in msg
    assert str(copy.parent / "example-robot-data") in msg  # the URDF's folder was tried

    reference = sp.Robot.from_urdf(urdf, base, tip)
    q = np.linspace(-0.5, 0.5, reference.dof)
    by_dirs = sp.Robot.from_urdf(copy, base, tip, package_dirs=[tmp_path / "none", DATA])
    np.testing.assert_array_equal(by_dirs.fk(q), reference.fk(q))

    monkeypatch.setenv("ROS_PACKAGE_PATH", f"{tmp_path}:{DATA}")
    assert sp.Robot.from_urdf(copy, base, tip).dof == reference.dof

    monkeypatch.delenv("ROS_PACKAGE_PATH")
    prefix = tmp_path / "install"
    (prefix / "share").mkdir(parents=True)
    (prefix / "share" / "example-robot-data").symlink_to(DATA / "example-robot-data")
    monkeypatch.setenv("AMENT_PREFIX_PATH", str(prefix))
    assert sp.Robot.from_urdf(copy, base, tip).dof == reference.dof


def test_scenario_package_dirs_are_relative_to_the_file(tmp_path: Path) -> None:
    urdf, base, tip, home = ROBOTS["ur5"]
    shutil.copy(urdf, tmp_path / "ur5.urdf")
    rel = Path(os.path.relpath(DATA, tmp_path))
    path = tmp_path / "cell.toml"
    path.write_text(
        f'[robot]\nurdf = "ur5.urdf"\nbase_link = "{base}"\ntip_link = "{tip}"\nhome = {home}\n'
        f'package_dirs = ["{rel.as_posix()}"]\n'
    )
    scn = sp.Scenario.load(path)
    assert scn.robot.package_dirs == [str(DATA)]
    assert scn.to_dict()["robot"]["package_dirs"] == [str(DATA)]
    assert "package_dirs" not in sp.Scenario.default().to_dict()["robot"]  # the default run records as before
    path.write_text(f'[robot]\nurdf = "ur5.urdf"\npackage_dirs = ["{tmp_path / "nope"}"]\n')
    with pytest.raises(sp.ScenarioError, match="robot.package_dirs: not a directory"):
        sp.Scenario.load(path)


def _pinocchio_fk(urdf: Path, base: str, tip: str, qs: np.ndarray) -> list[np.ndarray]:
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    out = []
    for q in qs:
        qp = pin.neutral(model)
        qp[: len(q)] = q  # the arm's joints come first in both URDFs (the Panda's fingers after)
        pin.framesForwardKinematics(model, data, qp)
        base_pose = data.oMf[model.getFrameId(base)].homogeneous
        tip_pose = data.oMf[model.getFrameId(tip)].homogeneous
        out.append(np.linalg.solve(base_pose, tip_pose))
    return out


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_fk_matches_pinocchio(name: str) -> None:
    urdf, base, tip, _ = ROBOTS[name]
    robot = sp.Robot.from_urdf(urdf, base, tip)
    rng = np.random.default_rng(14)
    qs = rng.uniform(robot.lower, robot.upper, size=(200, robot.dof))
    for q, expected in zip(qs, _pinocchio_fk(urdf, base, tip, qs), strict=True):
        np.testing.assert_allclose(robot.fk(q), expected, atol=1e-10)
    # and every link frame of the chain
    pin = pytest.importorskip("pinocchio")
    model = pin.buildModelFromUrdf(str(urdf))
    data = model.createData()
    qp = pin.neutral(model)
    qp[: robot.dof] = qs[0]
    pin.framesForwardKinematics(model, data, qp)
    base_pose = data.oMf[model.getFrameId(base)].homogeneous
    for link, frame in zip(robot.link_names, robot.link_frames(qs[0]), strict=True):
        expected = np.linalg.solve(base_pose, data.oMf[model.getFrameId(link)].homogeneous)
        np.testing.assert_allclose(frame, expected, atol=1e-10, err_msg=link)


def real_robot_scenario(name: str, **extra: str) -> sp.Scenario:
    urdf, base, tip, home = ROBOTS[name]
    robot = {"urdf": str(urdf), "base_link": base, "tip_link": tip, "home": home}
    return sp.Scenario.from_dict(
        {"name": name, "robot": robot, "nsga2": {"population": 12, "generations": 4}, **extra}, source=f"<{name}>"
    )


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_plans_and_every_view_is_where_fk_puts_the_camera(name: str) -> None:
    result = sp.plan(real_robot_scenario(name), threads=1)
    assert len(result) >= 1
    robot = result.context.robot
    assert result.joints.shape[2] == robot.dof
    base = result.context.base_pose
    for k in range(len(result)):
        for i in range(result.joints.shape[1]):
            q = result.joints[k, i]
            assert robot.within_limits(q)
            pose = base @ robot.fk(q)
            np.testing.assert_allclose(pose, result.camera_poses[k, i], atol=1e-9)
            # the camera is on the viewing sphere and looks at its centre (optical axis = z)
            c, r = result.context.sphere_center, result.context.scenario.sphere.radius
            to_center = c - pose[:3, 3]
            assert abs(np.linalg.norm(to_center) - r) < 1e-4
            assert float(pose[:3, 2] @ to_center) / r > 1 - 1e-6
