"""The path check (self-collision and the cell, along straight joint paths) against an independent
reference: the viewpoint check of every link pair that is not adjacent (not only the pairs the
self-collision matrix keeps: a pair wrongly proved never to touch would show here), applied densely
along the same paths, so that no point of the arm moves more than 0.5 mm between two samples by a
crude bound (2.5 m per radian of any joint: no point of these arms is farther than that from any
joint axis).

The path check promises the answer of the exact check at its grid t_k = k / n (no point moving more
than 5 mm from one to the next), each item tested only where a clearance bound cannot prove it free.
The dense samples include that grid (their count is a multiple of n, so t_k is the same double), so:
the path check's answer must be exactly "some grid point collides" by the reference, and wherever the
reference finds a collision that lasts at least one stride, the path check must say so. Only a
contact shorter than a stride (a graze) may be missed; those are counted.

On random short paths, short paths from free configurations, paths through self-colliding ones, and
near misses (paths through the border between a free and a self-colliding configuration) of the
PUMA 560 and the bundled UR5 in the default cell, and the real UR5 and Panda (example-robot-data)
beside it."""

from __future__ import annotations

from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.planner import build_problem

ERD = Path(__file__).resolve().parents[1] / "data" / "example-robot-data" / "robots"
REAL: dict[str, tuple[Path, str, str, list[float]]] = {
    "real_ur5": (
        ERD / "ur_description" / "urdf" / "ur5_robot.urdf",
        "base_link",
        "tool0",
        [0.0, -1.57, 1.2, -1.2, -1.57, 0.0],
    ),
    "panda": (
        ERD / "panda_description" / "urdf" / "panda.urdf",
        "panda_link0",
        "panda_hand_tcp",
        [0.0, -0.785, 0.0, -2.356, 0.0, 1.571, 0.785],
    ),
}
DENSE = 0.0005  # m between dense samples, by the crude bound
REACH = 2.5  # m per radian: a bound on any point's distance from any joint axis


def _scenario(name: str) -> sp.Scenario:
    if name in ("puma560", "ur5"):
        return sp.Scenario.from_dict({"robot": {"model": name}, "constraints": {"self_collision": True}})
    urdf, base, tip, home = REAL[name]
    robot: dict[str, Any] = {
        "urdf": str(urdf),
        "base_link": base,
        "tip_link": tip,
        "home": home,
        "base_pose": {"xyz": [0.0, 0.0, 0.35], "rpy": [0.0, 0.0, 0.0]},
    }
    return sp.Scenario.from_dict({"robot": robot, "constraints": {"self_collision": True}}, source=f"<{name}>")


def _dense(check: sp.RobotCollision, qa: np.ndarray, qb: np.ndarray, strides: int) -> tuple[np.ndarray, int]:
    """Reference flags at t = i / (n m), i = 0 .. n m (m samples per stride of the path check's n)."""
    per = max(1, int(np.ceil(np.abs(qb - qa).sum() * REACH / DENSE / strides)))
    total = strides * per
    t = np.arange(total + 1) / total
    return np.asarray(check.in_collision(qa + t[:, None] * (qb - qa))), per


@pytest.mark.parametrize("name", ["puma560", "ur5", "real_ur5", "panda"])
def test_path_check_agrees_with_dense_sampling_of_every_pair(name: str) -> None:
    _, ctx = build_problem(_scenario(name))
    robot = ctx.robot
    fast = sp.RobotCollision(robot, ctx.scene, ctx.base_pose, self_collision=True)
    matrix = fast.self_collision_matrix
    assert matrix is not None
    # The reference: every pair but the adjacent ones and those in contact in every sample (which the
    # arm's design makes overlap, like meshes cut at a joint); no sampling, no proof of "never".
    always = [tuple(p) for p in matrix["always_pairs"]]
    reference = sp.RobotCollision(robot, ctx.scene, ctx.base_pose, self_collision=always)
    assert reference.self_collision_matrix is not None
    assert len(reference.self_collision_matrix["checked"]) >= len(matrix["checked"])
    rng = np.random.default_rng(14)
    lo, hi = robot.lower, robot.upper

    def random_q() -> np.ndarray:
        return lo + (hi - lo) * rng.random(robot.dof)

    def self_only(q: np.ndarray) -> bool:
        c = reference.first_contact(q)
        return c is not None and str(c["obstacle"]).startswith("link ")

    legs: list[tuple[str, np.ndarray, np.ndarray]] = []
    while len(legs) < 8:  # random short paths
        qa = random_q()
        d = rng.normal(size=robot.dof)
        legs.append(("random", qa, np.clip(qa + 0.5 * d / np.abs(d).sum(), lo, hi)))
    selfhit: list[np.ndarray] = []
    free: list[np.ndarray] = []
    for _ in range(20000):
        if len(selfhit) >= 4 and len(free) >= 4:
            break
        q = random_q()
        if self_only(q):
            selfhit.append(q)
        elif not reference.in_collision(q) and len(free) < 4:
            free.append(q)
    assert len(selfhit) >= 3, "no self-colliding configuration found"
    for qc, qf in zip(selfhit, free, strict=False):
        d = rng.normal(size=robot.dof)
        d *= 0.2 / np.abs(d).sum()
        legs.append(("through", np.clip(qc - d, lo, hi), np.clip(qc + d, lo, hi)))
        legs.append(("from free", qf, np.clip(qf + 0.5 * d, lo, hi)))
        # The border between qf and qc, to 1e-6 of the way, then paths across and along it.
        a, b = 0.0, 1.0
        while b - a > 1e-6:
            m = 0.5 * (a + b)
            a, b = (m, b) if not reference.in_collision(qf + m * (qc - qf)) else (a, m)
        border = qf + a * (qc - qf)
        for _ in range(2):
            d = rng.normal(size=robot.dof)
            d *= 0.1 / np.abs(d).sum()
            legs.append(("near miss", np.clip(border - d, lo, hi), np.clip(border + d, lo, hi)))

    tally = {"colliding": 0, "free": 0, "grazes": 0}
    for kind, qa, qb in legs:
        check = fast.path_check(qa, qb, 0.005)
        hit, strides = check["collides"], check["strides"]
        flags, per = _dense(reference, qa, qb, strides)
        on_grid = bool(flags[::per].any())
        assert hit == on_grid, f"{name} {kind} leg {qa} -> {qb}: path check {hit}, reference on its grid {on_grid}"
        if flags.any() and not hit:
            # missed only if every colliding stretch is shorter than a stride: a graze
            runs = np.diff(np.flatnonzero(np.diff(np.r_[0, flags.astype(int), 0])))[::2]
            assert runs.max() <= per, f"{name} {kind}: a collision of {runs.max()} samples missed"
            tally["grazes"] += 1
        tally["colliding" if hit else "free"] += 1
    print(name, tally)
    assert tally["colliding"] >= 3, tally
    assert tally["free"] >= 3, tally
    assert tally["grazes"] <= tally["colliding"], tally
