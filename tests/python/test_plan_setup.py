"""What `sp.plan` builds before the engine runs, made once where it can be: the survey grid shared by the
survey repair and the survey seeds, and a bundled object read and posed once per process."""

from __future__ import annotations

import numpy as np
import pytest

import sensorplan as sp
from sensorplan import planner
from sensorplan.scene import OBJECTS_DIR, Mesh
from sensorplan.transforms import pose_matrix


def _problem(repair: str):
    problem, _ = planner.build_problem(sp.Scenario.default().with_overrides(constraints={"repair": repair}))
    return problem


@pytest.mark.parametrize("seed", [1, 7])
def test_survey_seeds_are_the_same_from_the_repairs_grid_and_from_their_own(seed):
    # The survey repair decodes the grid when the problem is built and the seeds read that; under the
    # paper's repair the seeds decode it themselves. The grid is decoded from home without repair either way.
    from_repair = _problem("survey").survey_seeds(30, seed)
    own = _problem("paper").survey_seeds(30, seed)
    np.testing.assert_array_equal(from_repair, own)


def test_survey_seeds_cluster_about_a_grid_viewpoint_that_sees_the_most(grid_centres):
    # The seeds' cameras lie within half a grid step of one viewpoint that sees as many features as any.
    problem = _problem("survey")
    step = planner.PREFLIGHT_STEP
    centres = np.array(grid_centres(problem, step))
    X = problem.survey_seeds(40, 3)
    for row in X.reshape(len(X), -1, 2):
        da = np.abs((row[:, None, 0] - centres[None, :, 0] + 180.0) % 360.0 - 180.0)
        db = np.abs(row[:, None, 1] - centres[None, :, 1])
        near = (da <= step / 2 + 1e-9) & (db <= step / 2 + 1e-9)
        assert near.all(axis=0).any(), row


def test_a_bundled_object_is_read_once_and_posed_as_read_fresh():
    scn = sp.Scenario.default()
    _, first = planner.build_problem(scn)
    _, second = planner.build_problem(scn)
    assert second.object_mesh is first.object_mesh
    o = scn.object
    fresh = Mesh.load(OBJECTS_DIR / f"{o.mesh}.obj").transformed(pose_matrix(o.pose.xyz, o.pose.rpy))
    np.testing.assert_array_equal(np.asarray(first.object_mesh.vertices), np.asarray(fresh.vertices))
    np.testing.assert_array_equal(np.asarray(first.object_mesh.faces), np.asarray(fresh.faces))
    # Another pose is posed anew, not taken from the cache.
    moved = scn.with_overrides(object={"pose": {"xyz": [0.62, 0.0, 0.35], "rpy": [0.0, 0.0, 3.141592653589793]}})
    _, other = planner.build_problem(moved)
    shift = np.asarray(other.object_mesh.vertices) - np.asarray(first.object_mesh.vertices)
    np.testing.assert_allclose(shift, np.tile([0.02, 0.0, 0.0], (len(shift), 1)), atol=1e-12)


def _settings(ctx, **changes):
    s = ctx.settings
    for k, v in changes.items():
        setattr(s, k, v)
    return s


def test_a_copy_of_an_evaluated_plan_gets_that_plans_answer_and_counts():
    # The engine's evaluations of whole plans are kept by their genes: a copy answers as a fresh
    # evaluation of it, with the caches off (cache_entries = 0), would, and is counted as one.
    from sensorplan import _core

    problem, ctx = planner.build_problem(sp.Scenario.default())
    rng = np.random.default_rng(11)
    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    X = lo + rng.random((30, problem.n_var)) * (hi - lo)
    copies = X[[4, 0, 17, 4, 29, 11]]
    F, V = problem.evaluate(np.vstack([X, copies]), 1)
    uncached = _core.PlanningProblem(ctx.robot.native, ctx.scene, _settings(ctx, cache_entries=0))
    for i, x in enumerate(np.vstack([X, copies])):
        f, v = uncached.evaluate(x[None, :], 1)
        np.testing.assert_array_equal(F[i], f[0])
        assert V[i] == v[0]
    a, b = problem.statistics(), uncached.statistics()
    for key in ("evaluations", "infeasible", "repaired_viewpoints", "lost_viewpoints"):
        assert a[key] == b[key], key
    assert a["evaluations"] == 36
    # The copies reached neither the viewpoint nor the sight cache: the same hits as the 30 plans alone.
    alone, _ = planner.build_problem(sp.Scenario.default())
    alone.evaluate(X, 1)
    assert problem.statistics()["cache_hits"] == alone.statistics()["cache_hits"]
