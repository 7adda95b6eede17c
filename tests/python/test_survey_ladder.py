"""The survey seeds' ladder (`[nsga2] survey_ladder = true`), checked independently of the seeds'
own code: every seed lies within its rung's spread of a grid viewpoint that sees the most features
(found by decoding the grid one viewpoint at a time), the last rung's cameras stand within a few
coincidence radii of each other, and every seed, down to the tightest, decodes to a plan whose
cameras pass data sufficiency when it is re-derived from their poses and sight (distinct positions
per feature)."""

from __future__ import annotations

import math

import numpy as np
import pytest

import sensorplan as sp
from sensorplan import planner

COINCIDENT = 1e-6  # m: cameras nearer than this are one viewpoint for data sufficiency
FLOOR = 4.0  # coincidence radii across the last rung's cluster
STEP = 5.0  # deg: the survey grid's (repair_grid)
COUNT = 20  # the "auto" seeds at the paper's population


@pytest.fixture(scope="module")
def paper(grid_centres) -> tuple[object, object, list[tuple[float, float]]]:
    problem, ctx = planner.build_problem(sp.Scenario.default())
    return problem, ctx, grid_centres(problem, STEP)


def rung_spreads(count: int, radius: float) -> np.ndarray:
    """The ladder's spreads (deg), from the grid step down to FLOOR coincidence radii across at radius."""
    last = FLOOR * COINCIDENT / radius * 180.0 / math.pi
    return STEP * (last / STEP) ** (np.arange(count) / (count - 1))


def distinct_views(positions: np.ndarray, visible: np.ndarray) -> np.ndarray:
    """Per feature, the number of distinct camera positions (clusters within COINCIDENT) that see it."""
    counts = np.zeros(visible.shape[1], dtype=int)
    for j in range(visible.shape[1]):
        kept: list[np.ndarray] = []
        for p in positions[visible[:, j]]:
            if all(np.linalg.norm(p - q) > COINCIDENT for q in kept):
                kept.append(p)
        counts[j] = len(kept)
    return counts


@pytest.mark.parametrize("seed", [1, 6])
def test_each_seed_lies_within_its_rung_of_a_grid_viewpoint_that_sees_the_most(paper, seed):
    problem, _, centres = paper
    C = np.array(centres)
    spreads = rung_spreads(COUNT, 0.45)
    X = problem.survey_seeds(COUNT, seed, ladder=True)
    for r, row in enumerate(X.reshape(COUNT, -1, 2)):
        da = np.abs((row[:, None, 0] - C[None, :, 0] + 180.0) % 360.0 - 180.0)
        db = np.abs(row[:, None, 1] - C[None, :, 1])
        near = (da <= spreads[r] / 2 * (1 + 1e-9)) & (db <= spreads[r] / 2 * (1 + 1e-9))
        assert near.all(axis=0).any(), (r, row)


@pytest.mark.parametrize("seed", [1, 6])
def test_every_seed_passes_data_sufficiency_down_to_a_few_coincidence_radii(paper, seed):
    problem, ctx, _ = paper
    X = problem.survey_seeds(COUNT, seed, ladder=True)
    f2 = []
    for r, x in enumerate(X):
        e = problem.evaluate_plan(x)
        views = e["viewpoints"]
        assert all(v["valid"] and not v["repaired"] for v in views), r
        P = np.array([v["camera_pose"][:3, 3] for v in views])
        # Independently of the seeds: the camera stands on the sphere at its genes.
        for v, p in zip(views, P, strict=True):
            expected = sp.viewing_sphere_point(v["alpha"], v["beta"], ctx.sphere_center, 0.45)
            np.testing.assert_allclose(p, expected, atol=1e-7)
        counts = distinct_views(P, np.array([v["visible"] for v in views]))
        assert counts.min() >= 2, (r, counts)
        assert e["feasible"]
        f2.append(e["f2"])
        if r == COUNT - 1:
            # The last rung: a square FLOOR coincidence radii on a side (its diagonal, and the IK's
            # position tolerance), yet at least two distinct positions.
            d = np.linalg.norm(P[:, None] - P[None], axis=2)
            assert COINCIDENT < d.max() <= math.sqrt(2) * FLOOR * COINCIDENT + 2e-7
    # The motion falls with the rung by orders of magnitude (tens of milliradians to tens of microradians).
    assert max(f2[-3:]) < 1e-3 * max(f2[:3])


def test_the_flat_seeds_stay_one_grid_step_across(paper):
    problem, _, centres = paper
    C = np.array(centres)
    X = problem.survey_seeds(COUNT, 2, ladder=False)
    spans = []
    for row in X.reshape(COUNT, -1, 2):
        da = np.abs((row[:, None, 0] - C[None, :, 0] + 180.0) % 360.0 - 180.0)
        db = np.abs(row[:, None, 1] - C[None, :, 1])
        assert ((da <= STEP / 2 + 1e-9) & (db <= STEP / 2 + 1e-9)).all(axis=0).any()
        spans.append(np.ptp(row[:, 1]))
    assert np.median(spans) > STEP / 4  # not shrunk: four uniform draws span half the step (median)


def test_the_ladder_is_an_option_and_starts_the_run_from_its_seeds():
    scn = sp.Scenario.default().with_overrides(nsga2={"population": 20, "generations": 1})
    assert scn.nsga2.survey_ladder is False
    problem, _ = planner.build_problem(scn)
    for ladder in (True, False):
        first: list[np.ndarray] = []

        def keep(generation, evaluations, feasible, F, into=first):
            if generation == 0:
                into.append(np.asarray(F))
            return False

        sp.plan(scn.with_overrides(nsga2={"survey_ladder": ladder}), seed=5, callback=keep)
        # Generation 0's feasible plans hold every seed of this kind, as evaluated on its own.
        rows = {tuple(f) for f in first[0]}
        for x in problem.survey_seeds(4, 5, ladder=ladder):
            e = problem.evaluate_plan(x)
            assert (e["f1"], e["f2"]) in rows, ladder
        tightest = problem.evaluate_plan(problem.survey_seeds(4, 5, ladder=True)[-1])
        assert ((tightest["f1"], tightest["f2"]) in rows) == ladder
    with pytest.raises(sp.ScenarioError, match=r"nsga2\.survey_ladder"):
        scn.with_overrides(nsga2={"survey_ladder": "maybe"})
