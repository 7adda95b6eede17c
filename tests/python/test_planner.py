"""The planner on the paper's experiment (sp.Scenario.default(), §5), re-checked independently.

One default run (module fixture, 2 threads) serves most tests; its plans are re-checked through
other parts of the library: FK (sp.Robot.fk), visibility (sp.Scene.visibility with sp.Camera built
from the returned poses), covariance (sp.point_covariance) and motion (the joint distances).
"""

from __future__ import annotations

import itertools
from pathlib import Path

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.planner import build_problem
from sensorplan.scene import OBJECTS_DIR


@pytest.fixture(scope="module")
def default_run() -> sp.PlanResult:
    return sp.plan(sp.Scenario.default(), seed=1, threads=2)


def mean_pairwise_angle(poses: np.ndarray) -> float:
    """Mean angle (deg) between the viewing directions (optical axes) of a plan's cameras."""
    axes = poses[:, :3, 2]
    angles = [np.degrees(np.arccos(np.clip(a @ b, -1.0, 1.0))) for a, b in itertools.combinations(axes, 2)]
    return float(np.mean(angles))


# ------------------------------------------------------------------------------ the paper's result


def test_front_has_many_distinct_non_dominated_plans(default_run):
    F = default_run.F
    assert len(default_run) >= 15
    assert len(np.unique(F, axis=0)) == len(F)
    # Brute force: no returned plan is weakly dominated by another.
    for i, j in itertools.permutations(range(len(F)), 2):
        assert not (np.all(F[j] <= F[i]) and np.any(F[j] < F[i])), (i, j)
    assert np.all(np.diff(F[:, 0]) > 0)
    assert np.all(np.diff(F[:, 1]) < 0)


def test_both_objectives_span_an_order_of_magnitude(default_run):
    # Fig. 2's asymptotes: accuracy bought with motion at one end, motion saved at the other.
    f1, f2 = default_run.F[:, 0], default_run.F[:, 1]
    assert f1.max() / f1.min() >= 10
    assert f2.max() / f2.min() >= 10


def test_front_is_convex(default_run):
    # Normalised to [0, 1]^2, a convex front lies below the chord between its extremes and its
    # attainment region covers more than the half a straight front would (the paper's Fig. 2 shape).
    # A found front is convex up to small kinks next to its extremes (seed 1 has one plan 0.04%
    # above the chord, beside the least accurate plan): allow 1%.
    F = default_run.F
    G = (F - F.min(axis=0)) / (F.max(axis=0) - F.min(axis=0))
    assert np.all(G[1:-1].sum(axis=1) < 1.01)
    assert np.mean(G[1:-1].sum(axis=1)) < 0.5
    assert sp.hypervolume(G, [1.0, 1.0]) > 0.7


def test_most_accurate_plan_spreads_cameras_and_most_efficient_clusters_them(default_run):
    # Seed 1: the most accurate plan's mean pairwise angle is 48 deg, the most efficient one's 4.7 deg
    # (the paper's Fig. 3 A vs F: a network around the object vs cameras next to each other).
    accurate = mean_pairwise_angle(default_run.camera_poses[0])
    efficient = mean_pairwise_angle(default_run.camera_poses[-1])
    assert accurate > 35.0
    assert efficient < 15.0
    assert accurate > 3 * efficient


def test_statistics_and_history(default_run):
    s = default_run.statistics
    assert s["evaluations"] == 100 * 101  # N + N per generation, 100 generations
    assert 0 <= s["infeasible"] <= s["evaluations"]
    assert s["repaired_viewpoints"] > 0
    assert s["front_size"] == len(default_run)
    h = default_run.history
    assert [r["generation"] for r in h] == list(range(101))
    assert h[-1]["evaluations"] == s["evaluations"]
    assert h[-1]["hypervolume"] > h[0]["hypervolume"]
    assert h[-1]["feasible_fraction"] == 1.0


def test_pick_takes_the_extremes_and_plans_between(default_run):
    chosen = default_run.pick(6)
    assert len(chosen) == 6
    assert len(set(chosen)) == 6
    assert chosen == sorted(chosen)
    assert chosen[0] == 0
    assert chosen[-1] == len(default_run) - 1


# ---------------------------------------------------------------------- independent re-checks


def test_fk_of_each_configuration_reaches_its_viewpoint_and_looks_at_the_centre(default_run):
    ctx = default_run.context
    robot, radius = ctx.robot, default_run.scenario.sphere.radius
    for k in range(len(default_run)):
        for i, q in enumerate(default_run.joints[k]):
            assert robot.within_limits(q)
            T = ctx.base_pose @ robot.fk(q)
            alpha, beta = default_run.viewpoints[k, i]
            expected = sp.viewing_sphere_point(alpha, beta, ctx.sphere_center, radius)
            np.testing.assert_allclose(T[:3, 3], expected, atol=1e-4)
            to_centre = (ctx.sphere_center - T[:3, 3]) / radius
            assert np.degrees(np.arccos(np.clip(T[:3, 2] @ to_centre, -1, 1))) < 0.1
            np.testing.assert_allclose(T, default_run.camera_poses[k, i], atol=1e-9)


def test_view_counts_match_the_scene_visibility_of_the_returned_cameras(default_run):
    ctx = default_run.context
    intrinsics = ctx.settings.intrinsics
    for k in range(len(default_run)):
        cameras = [sp.Camera(intrinsics, pose) for pose in default_run.camera_poses[k]]
        visible, _ = ctx.scene.visibility(cameras)
        np.testing.assert_array_equal(visible.sum(axis=0), default_run.view_counts[k])
        assert np.all(default_run.view_counts[k] >= default_run.scenario.network.min_views)


def test_f1_recomputed_from_point_covariance(default_run):
    ctx = default_run.context
    points, normals = np.asarray(ctx.features.points), np.asarray(ctx.features.normals)
    max_incidence = default_run.scenario.network.max_incidence
    for k in range(len(default_run)):
        cameras = [sp.Camera(ctx.settings.intrinsics, pose) for pose in default_run.camera_poses[k]]
        visible, _ = ctx.scene.visibility(cameras)
        worst = 0.0
        for j, (p, n) in enumerate(zip(points, normals, strict=True)):
            seeing = [c for c, v in zip(cameras, visible[:, j], strict=True) if v]
            for c in seeing:
                assert sp.incidence_angle(c.position, p, n) <= max_incidence
            cov = sp.point_covariance(seeing, p, n)
            np.testing.assert_allclose(default_run.covariances[k, j], cov, rtol=1e-9, atol=0)
            worst = max(worst, float(np.max(np.diag(cov))))  # Eq. 3, max_diagonal
        # rel 1e-9 as for the covariances above, whose largest diagonal f1 is: the planner takes the
        # incidences from the viewpoint's sight lines, this from the FK camera positions (3e-16 m
        # apart), and the worst plans' covariances amplify that to ~1e-10 (main's front stayed
        # within pytest.approx's absolute 1e-12 only through its smaller f1).
        assert default_run.F[k, 0] == pytest.approx(worst, rel=1e-9)


def test_f2_recomputed_from_the_joint_distances(default_run):
    for k in range(len(default_run)):
        q = default_run.joints[k][default_run.order[k]]
        f2 = np.linalg.norm(np.diff(q, axis=0), axis=1).sum()  # Eq. 5, Psi = joint distance
        assert default_run.F[k, 1] == pytest.approx(f2, rel=1e-12)
        np.testing.assert_array_equal(default_run.order[k], np.arange(4))  # the genome's order


def test_result_is_bit_identical_for_one_and_two_threads(default_run):
    one = sp.plan(sp.Scenario.default(), seed=1, threads=1)
    np.testing.assert_array_equal(one.F, default_run.F)
    np.testing.assert_array_equal(one.X, default_run.X)


# -------------------------------------------------------------------- repair and constraints


def test_repair_is_deterministic():
    problem, _ = build_problem(sp.Scenario.default())
    again, _ = build_problem(sp.Scenario.default())
    invalid = next(
        (a, b) for b in range(0, 91, 10) for a in range(-180, 180, 10) if problem.decode_viewpoint(a, b)["repaired"]
    )
    r1 = problem.decode_viewpoint(*invalid)
    r2 = again.decode_viewpoint(*invalid)
    assert r1["valid"]
    assert (r1["alpha"], r1["beta"]) != invalid
    assert (r1["alpha"], r1["beta"]) == (r2["alpha"], r2["beta"])
    np.testing.assert_array_equal(r1["joints"], r2["joints"])


def test_penalty_mode_runs_and_returns_only_sufficient_plans():
    scn = sp.Scenario.default().with_overrides(constraints={"handling": "penalty"})
    res = sp.plan(scn, seed=2, generations=15, population=40)
    assert len(res) >= 1
    assert not np.any(res.F == scn.constraints.penalty)
    assert np.all(res.view_counts >= scn.network.min_views)


def test_write_back_puts_the_repairs_into_the_genome():
    scn = sp.Scenario.default().with_overrides(constraints={"write_back": True})
    res = sp.plan(scn, seed=2, generations=15, population=40)
    assert len(res) >= 1
    assert res.statistics["repaired_viewpoints"] > 0
    assert not res.repaired.any()  # the genes are their own repairs now
    np.testing.assert_array_equal(res.X.reshape(len(res), -1, 2), res.viewpoints)


def test_survey_repair_gives_sufficient_plans_the_same_for_any_thread_count():
    scn = sp.Scenario.default().with_overrides(constraints={"repair": "survey"})
    one = sp.plan(scn, seed=2, generations=15, population=40, threads=1)
    two = sp.plan(scn, seed=2, generations=15, population=40, threads=2)
    assert len(one) >= 1
    assert one.statistics["repaired_viewpoints"] > 0
    assert np.all(one.view_counts >= scn.network.min_views)
    np.testing.assert_array_equal(one.F, two.F)
    np.testing.assert_array_equal(one.X, two.X)
    # The paper's repair of the same genes gives another evaluation (it draws elsewhere).
    paper = sp.plan(scn.with_overrides(constraints={"repair": "paper"}), seed=2, generations=15, population=40)
    assert not np.array_equal(paper.F, one.F)


def test_survey_repair_lands_next_to_the_invalid_viewpoint():
    # From home, an invalid viewpoint's survey repair is no farther from it than the nearest valid
    # viewpoint of the 5-degree grid (decoded one by one here, no repair); the paper's lands anywhere.
    survey, _ = build_problem(sp.Scenario.default().with_overrides(constraints={"repair": "survey"}))
    probe, _ = build_problem(sp.Scenario.default().with_overrides(constraints={"repair_tries": 0}))
    grid = [(a, b) for b in range(0, 91, 5) for a in range(-180, 180, 5) if probe.decode_viewpoint(a, b)["valid"]]

    def unit(a: float, b: float) -> np.ndarray:
        a, b = np.radians(a), np.radians(b)
        return np.array([np.cos(b) * np.cos(a), np.cos(b) * np.sin(a), np.sin(b)])

    G = np.array([unit(a, b) for a, b in grid])
    rng = np.random.default_rng(4)
    checked = 0
    while checked < 20:
        a, b = rng.uniform(-180, 180), rng.uniform(0, 90)
        if probe.decode_viewpoint(a, b)["valid"]:
            continue
        checked += 1
        r = survey.decode_viewpoint(a, b)
        assert r["valid"]
        assert r["repaired"]
        assert probe.decode_viewpoint(r["alpha"], r["beta"])["valid"]
        nearest = np.arccos(np.clip(G @ unit(a, b), -1, 1)).min()
        assert np.arccos(np.clip(unit(r["alpha"], r["beta"]) @ unit(a, b), -1, 1)) <= nearest + 1e-12


def test_survey_seeds_cluster_around_a_viewpoint_that_sees_every_feature():
    # Independently: the 5-degree grid viewpoints valid from home that see all 41 features (decoded
    # one by one); every camera of a seed plan lies within half a step of one of them, and all the
    # cameras of a plan around the same one; most such plans meet data sufficiency.
    problem, ctx = build_problem(sp.Scenario.default())
    m = len(ctx.features)
    centres = []
    for b in range(0, 91, 5):
        for a in range(-180, 180, 5):
            v = problem.decode_viewpoint(a, b)
            if v["valid"] and not v["repaired"] and int(np.sum(v["visible"])) == m:
                centres.append((a, b))
    assert len(centres) > 5
    X = problem.survey_seeds(30, 7)
    np.testing.assert_array_equal(X, problem.survey_seeds(30, 7))
    C = np.array(centres, dtype=float)
    feasible = 0
    for x in X:
        views = x.reshape(-1, 2)
        da = np.abs((views[:, None, 0] - C[None, :, 0] + 180) % 360 - 180)
        db = np.abs(views[:, None, 1] - C[None, :, 1])
        near = (da <= 2.5 + 1e-9) & (db <= 2.5 + 1e-9)  # (camera, centre)
        assert near.all(axis=0).any(), views
        feasible += problem.evaluate_plan(x)["feasible"]
    assert feasible >= 20


def test_survey_seeds_open_the_run_and_must_fit_the_population():
    scn = sp.Scenario.default().with_overrides(nsga2={"survey_seeds": 10, "population": 20, "generations": 2})
    res = sp.plan(scn, seed=3)
    problem, _ = build_problem(scn)
    seeds_feasible = sum(problem.evaluate_plan(x)["feasible"] for x in problem.survey_seeds(10, 3))
    assert seeds_feasible > 0
    # The initial population holds the seeds (and its random rest may add feasible plans).
    assert res.history[0]["feasible_fraction"] >= seeds_feasible / 20
    with pytest.raises(sp.ScenarioError, match="survey_seeds"):
        scn.with_overrides(nsga2={"survey_seeds": 21})


def test_an_unknown_repair_scheme_is_a_scenario_error():
    with pytest.raises(sp.ScenarioError, match=r"constraints\.repair"):
        sp.Scenario.default().with_overrides(constraints={"repair": "magic"})


def test_unreachable_sphere_fails_early_with_a_clear_error():
    scn = sp.Scenario.default().with_overrides(sphere={"radius": 3.0})
    with pytest.raises(sp.InfeasibleScenario, match="no viewpoint on the viewing sphere is reachable") as e:
        sp.plan(scn, seed=1)
    assert isinstance(e.value, sp.ScenarioError)
    assert isinstance(e.value, ValueError)


def test_a_feature_no_camera_can_see_fails_early(tmp_path: Path):
    text = (OBJECTS_DIR / "bracket_features.csv").read_text()
    unseen = len(text.strip().splitlines()) - 1  # after the header: the index of the added feature
    # At the object's base, facing straight down: every camera above the sphere's equator is behind it.
    csv = tmp_path / "features.csv"
    csv.write_text(text.rstrip("\n") + "\n0.0,0.0,0.0,0.0,0.0,-1.0\n")
    scn = sp.Scenario.from_dict({"object": {"features": str(csv)}}, source="down.toml")
    with pytest.raises(sp.InfeasibleScenario, match=rf"down.toml: feature {unseen} \(.*\) is seen from no viewpoint"):
        sp.plan(scn, seed=1)


def test_a_run_without_a_feasible_plan_raises_infeasible_scenario():
    # Every feature in all four cameras, from four random plans, one generation: none meets it.
    scn = sp.Scenario.default().with_overrides(network={"min_views": 4}, nsga2={"population": 4, "generations": 1})
    fractions: list[float] = []
    with pytest.raises(
        sp.InfeasibleScenario,
        match=r"<default>: no plan meets data sufficiency .*"
        r"network.min_views = 4 cameras\) after 1 generations",
    ):
        sp.plan(scn, callback=lambda g, e, feasible, F: fractions.append(feasible))
    assert fractions
    assert max(fractions) == 0.0
