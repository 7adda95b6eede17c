"""Motion cost from Python against direct computations."""

import itertools

import numpy as np
import pytest

import sensorplan as sp


@pytest.fixture(scope="module")
def robot():
    return sp.Robot.bundled("ur5")


def test_joint_metric_is_the_sum_of_joint_distances(robot):
    q = np.random.default_rng(0).uniform(-1, 1, size=(5, 6))
    cost, order = sp.motion_cost(robot, q)
    assert order == [0, 1, 2, 3, 4]
    assert cost == pytest.approx(sum(np.linalg.norm(q[i + 1] - q[i]) for i in range(4)), rel=1e-14)


def test_shortest_order_beats_every_permutation(robot):
    q = np.random.default_rng(1).uniform(-1, 1, size=(6, 6))
    cost, order = sp.motion_cost(robot, q, order="shortest")
    best = min(sum(np.linalg.norm(q[p[i + 1]] - q[p[i]]) for i in range(5)) for p in itertools.permutations(range(6)))
    assert sorted(order) == list(range(6))
    assert cost == pytest.approx(best, rel=1e-12)


def test_time_metric_uses_the_urdf_velocity_limits(robot):
    q = np.zeros((2, 6))
    q[1] = [0.0, 0.5, 0.0, 0.0, -1.0, 0.0]
    cost, _ = sp.motion_cost(robot, q, metric="time")
    assert cost == pytest.approx(1.0 / np.pi)  # 1 rad at the UR5's 180 deg/s


def test_cartesian_metric_is_at_least_the_straight_line(robot):
    q = np.array([[0.0, -1.0, 1.0, 0.0, 0.5, 0.0], [0.8, -1.2, 1.4, 0.3, 0.2, 0.1]])
    cost, _ = sp.motion_cost(robot, q, metric="cartesian")
    straight = np.linalg.norm(robot.fk(q[1])[:3, 3] - robot.fk(q[0])[:3, 3])
    assert straight <= cost <= 2 * straight


def test_bad_arguments(robot):
    with pytest.raises(ValueError, match="shape"):
        sp.motion_cost(robot, np.zeros((3, 5)))
    with pytest.raises(ValueError, match="motion metric"):
        sp.motion_cost(robot, np.zeros((3, 6)), metric="fast")
    with pytest.raises(ValueError, match="weights"):
        sp.motion_cost(robot, np.zeros((3, 6)), metric="weighted", weights=[1, 2])
    with pytest.raises(ValueError, match="finite"):
        sp.motion_cost(robot, np.full((3, 6), np.nan))
