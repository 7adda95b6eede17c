"""Robot descriptions as they ship: the UR5 and the Franka Panda of example-robot-data (vendored under
tests/data/example-robot-data with their licences), meshes referenced as ``package://``.

Loaded every way a user points at the package folder; FK checked against pinocchio (an independent
URDF implementation) on random configurations; planned (a short run), with every plan's joints
checked by FK against the camera poses the plan reports."""

from __future__ import annotations

import itertools
import os
import shutil
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sensorplan as sp

DATA = Path(__file__).resolve().parents[1] / "data"
ERD = DATA / "example-robot-data" / "robots"
UR5 = ERD / "ur_description" / "urdf" / "ur5_robot.urdf"
PANDA = ERD / "panda_description" / "urdf" / "panda.urdf"

#: (urdf, base link, tip link, a home configuration within the limits)
ROBOTS = {
    "ur5": (UR5, "base_link", "tool0", [0.0, -1.57, 1.2, -1.2, -1.57, 0.0]),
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
    assert "package_dirs" in msg
    assert "'example-robot-data/'" in msg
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
    with pytest.raises(sp.ScenarioError, match=r"robot\.package_dirs: not a directory"):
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


def real_robot_scenario(name: str, **extra: Any) -> sp.Scenario:
    urdf, base, tip, home = ROBOTS[name]
    # the arm stands beside the default cell's table, on a pedestal as high as the table top
    pedestal = {"xyz": [0.0, 0.0, 0.35], "rpy": [0.0, 0.0, 0.0]}
    robot = {"urdf": str(urdf), "base_link": base, "tip_link": tip, "home": home, "base_pose": pedestal}
    robot.update(extra.pop("robot", {}))
    constraints = {"self_collision": True, **extra.pop("constraints", {})}  # a real cell
    return sp.Scenario.from_dict(
        {
            "name": name,
            "robot": robot,
            "constraints": constraints,
            "nsga2": {"population": 12, "generations": 4},
            **extra,
        },
        source=f"<{name}>",
    )


@pytest.mark.parametrize("name", sorted(ROBOTS))
def test_plans_and_every_view_is_where_fk_puts_the_camera(name: str) -> None:
    result = sp.plan(real_robot_scenario(name), threads=1)
    assert len(result) >= 1
    robot = result.context.robot
    # the real cell checks the arm against itself, at the views and along the paths
    ctx = result.context
    check = sp.RobotCollision(robot, ctx.scene, ctx.base_pose, self_collision=True)
    home = np.asarray(result.scenario.robot.home, dtype=float)
    for k in range(len(result)):
        q = [home] + [result.joints[k, i] for i in result.order[k]]
        assert not any(check.in_collision(v) for v in q[1:])
        assert not any(check.path_collides(a, b) for a, b in itertools.pairwise(q))
    assert result.joints.shape[2] == robot.dof
    traj = result.trajectory(0)  # 6 or 7 joints alike
    assert traj["joint_names"] == robot.joint_names
    assert all(len(p["positions"]) == robot.dof for p in traj["points"])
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


def _pinocchio_tip(urdf: Path, base: str, tip: str, q: np.ndarray) -> np.ndarray:
    return _pinocchio_fk(urdf, base, tip, q[None])[0]


def test_off_axis_mount_plans_and_fk_is_the_mounted_camera() -> None:
    """An off-axis camera on the UR5's tool0 (and a body): every view's configuration puts the
    camera, by pinocchio's FK of tool0 times the mount, exactly where the plan says it is."""
    mount = {"parent": "tool0", "xyz": [0.08, -0.02, 0.03], "rpy": [0.1, -0.15, 1.2]}
    body = {"size": [0.09, 0.03, 0.03], "offset": [0.0, 0.0, -0.02]}
    scn = real_robot_scenario("ur5", camera={"mount": mount, "body": body})
    result = sp.plan(scn, threads=1)
    assert len(result) >= 1
    robot = result.context.robot
    assert robot.tip_link == "mounted_camera"
    assert (
        robot.native.n_collision_shapes == sp.Robot.from_urdf(UR5, "base_link", "tool0").native.n_collision_shapes + 1
    )
    T_mount = scn.camera.mount.matrix()
    urdf, base, tip, _ = ROBOTS["ur5"]
    for k in range(len(result)):
        for i in range(result.joints.shape[1]):
            q = result.joints[k, i]
            expected = result.context.base_pose @ _pinocchio_tip(urdf, base, tip, q) @ T_mount
            np.testing.assert_allclose(result.camera_poses[k, i], expected, atol=1e-9)
            c, r = result.context.sphere_center, scn.sphere.radius
            to_center = c - expected[:3, 3]
            assert abs(np.linalg.norm(to_center) - r) < 1e-4
            assert float(expected[:3, 2] @ to_center) / r > 1 - 1e-6


def test_mount_rotation_forms_and_errors() -> None:
    rpy = sp.Scenario.from_dict({"camera": {"mount": {"xyz": [0, 0, 0.1], "rpy": [0.3, -0.2, 0.9]}}})
    # the same rotation as a quaternion (x, y, z, w), from URDF fixed-axis rpy: q = qz(y) qy(p) qx(r)
    r, p, y = 0.3, -0.2, 0.9
    cr, sr, cp, sp_, cy, sy = np.cos(r / 2), np.sin(r / 2), np.cos(p / 2), np.sin(p / 2), np.cos(y / 2), np.sin(y / 2)
    quat = [
        sr * cp * cy - cr * sp_ * sy,
        cr * sp_ * cy + sr * cp * sy,
        cr * cp * sy - sr * sp_ * cy,
        cr * cp * cy + sr * sp_ * sy,
    ]
    q = sp.Scenario.from_dict({"camera": {"mount": {"xyz": [0, 0, 0.1], "quat_xyzw": quat}}})
    np.testing.assert_allclose(rpy.camera.mount.matrix(), q.camera.mount.matrix(), atol=1e-12)
    with pytest.raises(sp.ScenarioError, match="rpy or as quat_xyzw, not both"):
        sp.Scenario.from_dict({"camera": {"mount": {"rpy": [0, 0, 0], "quat_xyzw": [0, 0, 0, 1]}}})
    with pytest.raises(sp.ScenarioError, match="unit quaternion"):
        sp.Scenario.from_dict({"camera": {"mount": {"quat_xyzw": [0, 0, 0, 2]}}})
    with pytest.raises(sp.ScenarioError, match=r"camera\.mount: .*'nowhere' is not a link of the chain"):
        sp.plan(sp.Scenario.from_dict({"camera": {"mount": {"parent": "nowhere"}}}))
    assert "mount" not in sp.Scenario.default().to_dict()["camera"]


def test_srdf_pairs_replace_the_sampling() -> None:
    from sensorplan.planner import build_problem

    srdf = ERD / "ur_description" / "srdf" / "ur5.srdf"
    sampled, _ = build_problem(real_robot_scenario("ur5"))
    from_srdf, _ = build_problem(real_robot_scenario("ur5", robot={**_ur5_robot(), "srdf": str(srdf)}))
    m = from_srdf.self_collision()
    assert m["samples"] == 0
    # the SRDF's 10 pairs: 6 of them adjacent here anyway, the other 4 disabled
    assert m["disabled"] + m["adjacent"] >= 10
    checked = {frozenset(p) for p in m["checked"]}
    for a, b in [("base_link", "shoulder_link"), ("forearm_link", "wrist_3_link"), ("wrist_1_link", "wrist_3_link")]:
        assert frozenset((a, b)) not in checked
    assert sampled.self_collision()["samples"] == 2000


def _ur5_robot() -> dict[str, object]:
    urdf, base, tip, home = ROBOTS["ur5"]
    return {
        "urdf": str(urdf),
        "base_link": base,
        "tip_link": tip,
        "home": home,
        "base_pose": {"xyz": [0, 0, 0.35], "rpy": [0, 0, 0]},
    }


def test_collision_meshes_for_the_figures() -> None:
    """The triangles drawn for the arm: closed primitives of the right volume (divergence theorem),
    and the STL meshes as assimp loads them."""
    puma = sp.Robot.bundled("puma560")
    shapes = puma.native.collision_shapes
    meshes = puma.collision_meshes()
    assert len(meshes) == len(shapes)
    for shape, (link, V, F) in zip(shapes, meshes, strict=True):
        assert link == shape["link"]
        T = np.asarray(shape["origin"])
        local = (V - T[:3, 3]) @ T[:3, :3]  # back in the shape's own frame
        a, b, c = local[F[:, 0]], local[F[:, 1]], local[F[:, 2]]
        volume = float(np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6)
        size = np.asarray(shape["size"])
        if shape["kind"] == "box":
            expected = float(np.prod(size))
        elif shape["kind"] == "cylinder":
            n = 16  # the triangulation's sides: a regular 16-gon prism
            expected = 0.5 * n * size[0] ** 2 * np.sin(2 * np.pi / n) * size[1]
        else:
            continue
        assert volume == pytest.approx(expected, rel=1e-9)
    ur5 = sp.Robot.from_urdf(UR5, "base_link", "tool0")
    first = ur5.collision_meshes()[0]
    stl = sp.Mesh.load(str(ERD / "ur_description" / "meshes" / "ur5" / "collision" / "base.stl"))
    assert len(first[2]) == stl.num_triangles
