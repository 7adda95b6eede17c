"""Data sufficiency counts viewpoints, not cameras: cameras at one position count once.

Two cameras at the same place see a feature along one ray and cannot triangulate it (the paper's §2
"seen by at least two cameras" means two viewpoints). The counts are recomputed here independently:
the scene's visibility of the returned camera poses (sp.Scene.visibility), the cameras grouped by
their positions in numpy.
"""

from __future__ import annotations

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.planner import build_problem


def distinct_view_counts(ctx, poses: np.ndarray, valid: np.ndarray) -> np.ndarray:
    """Per feature, the number of distinct camera positions (1e-6 m apart) among the valid cameras
    that see it."""
    cameras = [sp.Camera(ctx.settings.intrinsics, pose) for pose in poses[valid]]
    visible, _ = ctx.scene.visibility(cameras)
    positions = poses[valid][:, :3, 3]
    counts = np.zeros(visible.shape[1], dtype=int)
    for j in range(visible.shape[1]):
        seen = positions[visible[:, j]]
        groups: list[np.ndarray] = []
        for p in seen:
            if not any(np.linalg.norm(p - g) <= 1e-6 for g in groups):
                groups.append(p)
        counts[j] = len(groups)
    return counts


def violation_of(ctx, e: dict, min_views: int) -> float:
    poses = np.array([v["camera_pose"] for v in e["viewpoints"]])
    valid = np.array([v["valid"] for v in e["viewpoints"]])
    counts = distinct_view_counts(ctx, poses, valid)
    np.testing.assert_array_equal(e["view_counts"], counts)
    return float(np.maximum(0, min_views - counts).sum() + e["lost"] + e["colliding_legs"])


@pytest.fixture(scope="module")
def paper_problem():
    scn = sp.Scenario.default().with_overrides(constraints={"repair_tries": 0})
    problem, ctx = build_problem(scn)
    grid = [(a, b) for b in range(0, 91, 10) for a in range(-180, 180, 10) if problem.decode_viewpoint(a, b)["valid"]]
    return problem, ctx, grid, scn.network.min_views


def test_four_cameras_at_one_viewpoint_are_one_view(paper_problem):
    problem, ctx, grid, min_views = paper_problem
    checked = 0
    for a, b in grid[::7]:
        e = problem.evaluate_plan(np.array([a, b] * 4, dtype=float))
        if e["lost"]:
            continue
        checked += 1
        single = np.asarray(e["viewpoints"][0]["visible"], dtype=int)
        np.testing.assert_array_equal(e["view_counts"], single)  # each feature seen from one place
        assert e["violation"] == pytest.approx(violation_of(ctx, e, min_views))
        assert e["violation"] >= min_views * len(single) - single.sum() > 0
        assert not e["feasible"]
    assert checked >= 5


def test_two_pairs_of_coincident_cameras_are_two_views(paper_problem):
    # (v, v, w, w): each feature seen from v and from w counts 2, not 4; a plan of four distinct
    # viewpoints is counted camera by camera as before.
    problem, ctx, grid, min_views = paper_problem
    grid = [(a, b) for a, b in grid if b < 90]  # the pole is one position whatever the azimuth
    rng = np.random.default_rng(7)
    checked = 0
    while checked < 15:
        i, j = rng.choice(len(grid), 2, replace=False)
        (a, b), (c, d) = grid[i], grid[j]
        e = problem.evaluate_plan(np.array([a, b, a, b, c, d, c, d], dtype=float))
        if e["lost"]:
            continue
        checked += 1
        v, w = (np.asarray(e["viewpoints"][k]["visible"], dtype=int) for k in (0, 2))
        np.testing.assert_array_equal(e["view_counts"], v + w)
        assert e["violation"] == pytest.approx(violation_of(ctx, e, min_views))
    distinct = [grid[k] for k in rng.choice(len(grid), 4, replace=False)]
    e = problem.evaluate_plan(np.array(distinct, dtype=float).ravel())
    visible = np.array([v["visible"] for v in e["viewpoints"] if v["valid"]], dtype=int)
    np.testing.assert_array_equal(e["view_counts"], visible.sum(axis=0))


def test_cameras_at_the_pole_are_one_position_whatever_their_azimuth(paper_problem):
    # At beta = 90 every alpha is the same point of the sphere: distinct genes, one position.
    problem, ctx, _, min_views = paper_problem
    poles = [a for a in range(-180, 180, 15) if problem.decode_viewpoint(a, 90.0)["valid"]]
    assert len(poles) >= 2, "the paper scenario reaches the pole from at least two azimuths"
    x = np.array([[poles[k % len(poles)], 90.0] for k in range(4)]).ravel()
    e = problem.evaluate_plan(x)
    assert e["view_counts"].max() <= 1
    assert e["violation"] == pytest.approx(violation_of(ctx, e, min_views))
    assert not e["feasible"]


def test_ur5_fronts_have_no_plan_of_coincident_cameras():
    # The survey repair can send every camera of a plan to one grid viewpoint (f2 = 0): such a plan
    # is not data-sufficient and never on the front.
    up = [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0]  # the PUMA's home folds a UR5 into its base
    scn = sp.Scenario.default().with_overrides(robot={"model": "ur5", "home": up})
    res = sp.plan(scn, seed=3, generations=20, population=40, threads=2)
    assert len(res) >= 1
    for k in range(len(res)):
        counts = distinct_view_counts(res.context, res.camera_poses[k], np.ones(len(res.camera_poses[k]), bool))
        np.testing.assert_array_equal(res.view_counts[k], counts)
        assert counts.min() >= scn.network.min_views
    assert np.all(res.F[:, 1] > 0)
