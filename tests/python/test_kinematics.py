"""Robot kinematics from Python: FK against the published DH tables, IK round trips, bad input."""

import json
import math

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.kinematics import data_path


def rx(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[1, 0, 0, 0], [0, c, -s, 0], [0, s, c, 0], [0, 0, 0, 1.0]])


def ry(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, 0, s, 0], [0, 1, 0, 0], [-s, 0, c, 0], [0, 0, 0, 1.0]])


def rz(a):
    c, s = math.cos(a), math.sin(a)
    return np.array([[c, -s, 0, 0], [s, c, 0, 0], [0, 0, 1, 0], [0, 0, 0, 1.0]])


def trans(x, y, z):
    t = np.eye(4)
    t[:3, 3] = (x, y, z)
    return t


def dh_reference(spec, q):
    """Camera optical pose from the robot's published DH table (the JSON), independently of the URDF."""
    r, p, y = spec["base"]["rpy"]
    T = trans(*spec["base"]["xyz"]) @ rz(y) @ ry(p) @ rx(r)
    for qi, row in zip(q, spec["joints"], strict=True):
        T = T @ rz(qi + row["theta_offset"]) @ trans(0, 0, row["d"]) @ trans(row["a"], 0, 0) @ rx(row["alpha"])
    T = T @ trans(*spec["flange"]["xyz"])
    # camera body: x forward along the flange z; optical frame: OpenCV axes, z along the flange z
    T = T @ trans(*spec["camera"]["xyz"]) @ ry(-math.pi / 2) @ rz(-math.pi / 2) @ rx(-math.pi / 2)
    return T


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_bundled_fk_matches_published_dh(name):
    spec = json.loads(data_path("robots", f"{name}.json").read_text())
    robot = sp.Robot.bundled(name)
    lower = np.radians([j["lower_deg"] for j in spec["joints"]])
    upper = np.radians([j["upper_deg"] for j in spec["joints"]])
    np.testing.assert_allclose(robot.lower, lower, atol=1e-15)
    np.testing.assert_allclose(robot.upper, upper, atol=1e-15)
    np.testing.assert_allclose(robot.max_velocity, [j["velocity"] for j in spec["joints"]])
    rng = np.random.default_rng(0)
    for q in rng.uniform(lower, upper, size=(100, 6)):
        np.testing.assert_allclose(robot.fk(q), dh_reference(spec, q), atol=1e-12)


def test_optical_axis_is_the_flange_z_axis():
    robot = sp.Robot.bundled("puma560")
    q = np.array([0.3, 0.5, -0.4, 0.2, 0.7, -1.0])
    frames = robot.link_frames(q)
    flange = frames[robot.link_names.index("flange")]
    np.testing.assert_allclose(robot.fk(q)[:3, 2], flange[:3, 2], atol=1e-12)
    np.testing.assert_allclose(frames[-1], robot.fk(q), atol=1e-15)


def test_from_dh_matches_dh_formula():
    a, alpha, d, off = [0.1, 0.4, 0.0], [1.2, -0.7, math.pi / 2], [0.3, 0.0, 0.25], [0.2, -0.4, 0.0]
    tool = trans(0.01, 0.02, 0.1) @ rz(0.4)
    robot = sp.Robot.from_dh(a, alpha, d, theta_offset=off, tool=tool)
    assert robot.dof == 3
    for q in np.random.default_rng(1).uniform(-3, 3, size=(50, 3)):
        T = np.eye(4)
        for i in range(3):
            T = T @ rz(q[i] + off[i]) @ trans(0, 0, d[i]) @ trans(a[i], 0, 0) @ rx(alpha[i])
        np.testing.assert_allclose(robot.fk(q), T @ tool, atol=1e-12)


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_ik_round_trip_with_free_roll(name):
    robot = sp.Robot.bundled(name)
    rng = np.random.default_rng(2)
    n, solved = 300, 0
    for q_true in rng.uniform(robot.lower, robot.upper, size=(n, robot.dof)):
        goal = robot.fk(q_true) @ rz(rng.uniform(-math.pi, math.pi))  # any roll about the optical axis
        q = robot.ik(goal)
        if q is None:
            continue
        solved += 1
        reached = robot.fk(q)
        assert np.linalg.norm(reached[:3, 3] - goal[:3, 3]) <= 1e-6
        cos_axis = np.clip(reached[:3, 2] @ goal[:3, 2], -1, 1)
        assert math.acos(cos_axis) <= 1e-6 + 1e-8  # acos loses precision near 1
        assert robot.within_limits(q)
        assert np.all(q >= robot.lower - 1e-12)
        assert np.all(q <= robot.upper + 1e-12)
    assert solved >= 0.995 * n


def test_ik_is_deterministic_and_unreachable_is_none():
    robot = sp.Robot.bundled("ur5")
    goal = robot.fk([0.1, -1.0, 1.2, 0.3, 0.5, 0.0])
    assert np.array_equal(robot.ik(goal, seed=np.full(6, 0.5)), robot.ik(goal, seed=np.full(6, 0.5)))
    assert robot.ik(trans(3.0, 0.0, 0.5)) is None


def test_missing_and_malformed_files(tmp_path):
    with pytest.raises(FileNotFoundError, match=r"nope\.urdf"):
        sp.Robot.from_urdf(tmp_path / "nope.urdf")
    bad = tmp_path / "bad.urdf"
    bad.write_text("<robot name='x'><link name='a'>")
    with pytest.raises(ValueError, match=r"bad\.urdf"):
        sp.Robot.from_urdf(bad)
    floating = tmp_path / "floating.urdf"
    floating.write_text(
        "<robot name='x'><link name='a'/><link name='b'/><joint name='free' type='floating'>"
        "<parent link='a'/><child link='b'/></joint></robot>"
    )
    with pytest.raises(ValueError, match=r"floating\.urdf.*'free'.*floating"):
        sp.Robot.from_urdf(floating)
    with pytest.raises(ValueError, match="tip_link 'hand'"):
        sp.Robot.from_urdf(sp.Robot.bundled("ur5").urdf_path, "base_link", "hand")
    with pytest.raises(ValueError, match="unknown bundled robot"):
        sp.Robot.bundled("r2d2")


def test_bad_arguments_raise_value_error():
    robot = sp.Robot.bundled("puma560")
    with pytest.raises(ValueError, match="shape"):
        robot.fk(np.zeros(5))
    with pytest.raises(ValueError, match="finite"):
        robot.fk([0, 0, np.nan, 0, 0, 0])
    with pytest.raises(ValueError, match="4x4"):
        robot.ik(np.eye(3))
    with pytest.raises(ValueError, match="finite"):
        robot.ik(np.full((4, 4), np.nan))
    with pytest.raises(ValueError, match="rotation"):
        robot.ik(np.diag([2.0, 1, 1, 1]))
    with pytest.raises(ValueError, match="lower limit must be below"):
        sp.Robot.from_dh([0.1], [0.0], [0.0], lower=[1.0], upper=[0.0])


def test_ik_solver_is_detected_from_the_geometry_and_can_be_forced():
    # The bundled robots fit the closed forms; a DH chain that is a PUMA with its wrist axes no longer
    # meeting (d5 = 1 cm) does not.
    assert sp.Robot.bundled("puma560").ik_solver == "opw"
    assert sp.Robot.bundled("ur5").ik_solver == "ur"
    a, alpha = [0.0, 0.4318, 0.0203, 0.0, 0.0, 0.0], [math.pi / 2, 0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, 0.0]
    d = [0.0, 0.0, 0.15005, 0.4318, 0.0, 0.0]
    assert sp.Robot.from_dh(a, alpha, d).ik_solver == "opw"
    assert sp.Robot.from_dh(a, alpha, [*d[:4], 0.01, 0.0]).ik_solver == "numeric"
    numeric = sp.Robot.bundled("puma560").with_ik_solver("numeric")
    assert numeric.ik_solver == "numeric"
    assert numeric.with_ik_solver("auto").ik_solver == "opw"
    with pytest.raises(ValueError, match="auto"):
        numeric.with_ik_solver("fast")


@pytest.mark.parametrize("name", ["puma560", "ur5"])
def test_closed_form_solves_what_the_numeric_solver_solves(name):
    closed = sp.Robot.bundled(name)
    numeric = closed.with_ik_solver("numeric")
    rng = np.random.default_rng(4)
    for q_true in rng.uniform(closed.lower, closed.upper, size=(100, closed.dof)):
        goal = closed.fk(q_true) @ rz(rng.uniform(-math.pi, math.pi))
        seed = rng.uniform(closed.lower, closed.upper)
        q = closed.ik(goal, seed=seed)
        assert q is not None  # every goal is reachable (an FK pose)
        if numeric.ik(goal, seed=seed) is None:
            continue
        reached = closed.fk(q)
        assert np.linalg.norm(reached[:3, 3] - goal[:3, 3]) <= 1e-9
        assert np.linalg.norm(np.cross(reached[:3, 2], goal[:3, 2])) <= 1e-9
        # Seeded at the configuration that made the goal, the closed form gives it back.
        np.testing.assert_allclose(closed.ik(closed.fk(q_true), seed=q_true), q_true, atol=1e-6)


def test_scenario_ik_key_picks_the_solver(tmp_path):
    from sensorplan.planner import robot_of

    f = tmp_path / "s.toml"
    f.write_text('[robot]\nik = "numeric"\n')
    assert robot_of(sp.Scenario.load(f)).ik_solver == "numeric"
    assert robot_of(sp.Scenario.default()).ik_solver == "opw"
    f.write_text('[robot]\nmodel = "ur5"\nik = "numeric"\n[camera]\nmount = { xyz = [0, 0, 0.1], rpy = [0, 0, 0] }\n')
    assert robot_of(sp.Scenario.load(f)).ik_solver == "numeric"  # kept through the camera mount
