"""Free camera distance (``[sphere] radius = [r_min, r_max]``, #18 §3): a third gene per camera.

Checked against independent numbers: the covariance of one feature seen by two cameras at distance r
and 2r at the same angles (the closed form of Eq. 1 for two orthogonal views, and Monte Carlo
triangulation under Eq. 2's noise); the returned cameras against their genes and the FK of their
joints; a scenario whose fixed sphere leaves features unseen that a range reaches; thread counts and
a resumed checkpoint; the files, the figures and a sweep over the radius setting.
"""

from __future__ import annotations

import csv
import io
import json
from pathlib import Path

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.planner import build_problem
from sensorplan.report import payload
from sensorplan.results import read_results, write_results
from sensorplan.run_data import RunData

F = 800.0
K = np.array([[F, 0.0, 320.0], [0.0, F, 240.0], [0.0, 0.0, 1.0]])
RANGE = [0.35, 0.6]


def eq2(x: float) -> float:
    """Eq. 2 written out (alpha 79.74, beta 1.31e-3, gamma 8e-3)."""
    return float(1.31e-3 * (np.exp(79.74 / (90 - x)) + np.exp(79.74 / (90 + x))) + 8e-3)


def free(scn: sp.Scenario, radius: list[float] = RANGE, **nsga2: object) -> sp.Scenario:
    return scn.with_overrides(sphere={"radius": radius}, nsga2=nsga2 or {})


@pytest.fixture(scope="module")
def free_plan() -> sp.PlanResult:
    scn = free(sp.Scenario.default(), population=12, generations=6)
    result = sp.plan(scn, threads=1)
    assert len(result) > 1, f"the free-distance front is too thin to test: {result!r}"
    return result


# -- (a) resolution against distance in f1 ---------------------------------------------------------
def two_views(distance: float) -> list[sp.Camera]:
    """Two cameras looking at the origin along +x and +y from ``distance`` (the angles fixed)."""
    return [sp.Camera(K, sp.look_at_pose(alpha, 0.0, np.zeros(3), distance), 640, 480) for alpha in (0.0, 90.0)]


@pytest.mark.parametrize("r", [0.3, 0.45, 0.8])
def test_covariance_grows_with_the_square_of_the_distance_at_the_same_angles(r: float) -> None:
    point, normal = np.zeros(3), np.array([1.0, 1.0, 0.0]) / np.sqrt(2)  # 45 degrees from both cameras
    y = eq2(45.0)  # Lambda_p = diag(y, y) for each view (Eq. 2)
    near, far = (sp.point_covariance(two_views(d), point, normal) for d in (r, 2 * r))
    # Eq. 1 by hand: J_i = (f / d) P_i (P_i the two image axes of camera i at the principal point), so
    # Lambda_P^-1 = sum f^2 / (d^2 y) (I - z_i z_i^T) = f^2 / (d^2 y) diag(1, 1, 2) for axes x and y.
    for d, cov in ((r, near), (2 * r, far)):
        np.testing.assert_allclose(cov, y * d**2 / F**2 * np.diag([1.0, 1.0, 0.5]), rtol=1e-9, atol=1e-18)
    np.testing.assert_allclose(far, 4.0 * near, rtol=1e-9, atol=1e-18)


def test_monte_carlo_triangulation_at_twice_the_distance_has_four_times_the_variance() -> None:
    rng = np.random.default_rng(8)
    point, normal = np.array([0.01, -0.02, 0.03]), np.array([1.0, 1.0, 0.2]) / np.linalg.norm([1.0, 1.0, 0.2])
    empirical = []
    for d in (0.4, 0.8):
        cameras = [sp.Camera(K, sp.look_at_pose(a, 10.0, point, d), 640, 480) for a in (-5.0, 95.0)]
        var = np.array([sp.image_noise(sp.incidence_angle(c.position, point, normal)) for c in cameras])
        pixels = np.array([c.project(point) for c in cameras])
        noise = rng.normal(size=(20_000, 2, 2)) * np.sqrt(var)[None, :, None]
        empirical.append(np.cov(sp.triangulate(cameras, pixels + noise, var), rowvar=False))
    ratio = np.diag(empirical[1]) / np.diag(empirical[0])
    np.testing.assert_allclose(ratio, 4.0, rtol=0.06)


# -- the scenario key -------------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("radius", "reason"),
    [
        ([0.6, 0.35], "r_min < r_max"),
        ([0.4, 0.4], "r_min < r_max"),
        ([0.0, 0.5], "greater than 0"),
        ([-0.1, 0.5], "greater than 0"),
        ([0.3, float("inf")], "finite"),
        ([0.3], r"\[r_min, r_max\]"),
        ([0.3, 0.4, 0.5], r"\[r_min, r_max\]"),
        ("far", "greater than 0"),
    ],
)
def test_a_bad_radius_range_names_the_file_the_key_and_the_reason(tmp_path: Path, radius: object, reason: str) -> None:
    path = tmp_path / "bad.toml"
    value = json.dumps(radius).replace("Infinity", "inf")
    path.write_text(f"[sphere]\nradius = {value}\n")
    with pytest.raises(sp.ScenarioError, match=rf"bad\.toml: sphere\.radius: .*{reason}"):
        sp.Scenario.load(path)


def test_a_single_radius_stays_the_papers_fixed_sphere() -> None:
    scn = sp.Scenario.default()
    assert scn.sphere.radius == 0.45
    assert scn.sphere.radius_range is None
    problem, ctx = build_problem(scn)
    assert problem.n_var == 2 * scn.network.cameras
    assert not ctx.settings.free_distance
    ranged = free(scn)
    assert ranged.sphere.radius_range == (0.35, 0.6)
    problem, ctx = build_problem(ranged)
    assert problem.n_var == 3 * scn.network.cameras
    assert (ctx.settings.radius_min, ctx.settings.radius_max) == (0.35, 0.6)


# -- (b) the returned cameras -------------------------------------------------------------------------
def test_returned_cameras_stand_at_their_distance_within_the_range_as_the_joints_hold_them(
    free_plan: sp.PlanResult,
) -> None:
    r = free_plan
    ctx = r.context
    n = r.scenario.network.cameras
    assert r.X.shape == (len(r), 3 * n)
    assert r.distances.shape == (len(r), n)
    assert np.all((r.distances >= RANGE[0]) & (r.distances <= RANGE[1]))
    assert len(np.unique(np.round(r.distances, 6))) > 2, "the distances vary over the plans"
    for a in range(len(r)):
        for b in range(n):
            alpha, beta = r.viewpoints[a, b]
            d = r.distances[a, b]
            if not r.repaired[a, b]:
                np.testing.assert_array_equal(r.X[a, 3 * b : 3 * b + 3], [alpha, beta, d])
            # the decoded gene: at distance d along (alpha, beta) from the centre, looking at it
            ea, eb = np.radians(alpha), np.radians(beta)
            eye = ctx.sphere_center + d * np.array([np.cos(eb) * np.cos(ea), np.cos(eb) * np.sin(ea), np.sin(eb)])
            held = ctx.base_pose @ ctx.robot.fk(r.joints[a, b])
            np.testing.assert_allclose(held, r.camera_poses[a, b], atol=1e-9)
            np.testing.assert_allclose(held[:3, 3], eye, atol=1e-6)
            axis = (ctx.sphere_center - eye) / d
            np.testing.assert_allclose(held[:3, 2], axis, atol=1e-6)


# -- (c) a range sees what the fixed sphere cannot ---------------------------------------------------
def test_a_range_makes_features_visible_that_the_fixed_sphere_cannot_see() -> None:
    # A 2x lens (fx = fy = 1600 px) on a 0.3 m sphere: the image spans about +-0.06 x 0.045 m at the
    # centre, and the bracket's +y faces fall outside it from every viewpoint that faces them (the
    # frustum); from 0.45 m they are in view. The range [0.3, 0.6] m reaches them.
    zoom = sp.Scenario.default().with_overrides(camera={"fx": 1600.0, "fy": 1600.0})
    fixed = zoom.with_overrides(sphere={"radius": 0.3})
    problem, _ = build_problem(fixed)
    seen = np.asarray(problem.survey(5.0, 0)["seen_from"])
    unseen = np.flatnonzero(seen == 0)
    assert len(unseen) >= 5, f"the fixed 0.3 m sphere must leave some features unseen, got {unseen}"
    with pytest.raises(sp.InfeasibleScenario, match="is seen from no viewpoint of the sphere"):
        sp.plan(fixed.with_overrides(nsga2={"generations": 1, "population": 8}))
    ranged = zoom.with_overrides(sphere={"radius": [0.3, 0.6]})
    problem, _ = build_problem(ranged)
    survey = problem.survey(5.0, 0)
    assert survey["distances"] == pytest.approx([0.3, 0.45, 0.6], abs=1e-12)
    assert np.all(np.asarray(survey["seen_from"]) > 0)
    # and the plans see them: every feature by two cameras, those features from beyond 0.3 m
    result = sp.plan(ranged.with_overrides(nsga2={"generations": 8, "population": 16}), threads=2)
    assert len(result) > 0
    assert np.all(result.view_counts[:, unseen] >= 2)
    visible = RunData.from_result(result).ensure_geometry().visible  # (k, n, m)
    for a in range(len(result)):
        for j in unseen:
            assert result.distances[a, visible[a, :, j]].max() > 0.3


# -- (d) determinism ----------------------------------------------------------------------------------
def test_a_free_distance_run_is_the_same_for_any_thread_count(free_plan: sp.PlanResult) -> None:
    again = sp.plan(free_plan.scenario, threads=2)
    np.testing.assert_array_equal(again.F, free_plan.F)
    np.testing.assert_array_equal(again.X, free_plan.X)
    np.testing.assert_array_equal(again.distances, free_plan.distances)


def test_a_resumed_checkpoint_of_the_3n_genome_ends_where_the_whole_run_ends(tmp_path: Path) -> None:
    scn = free(sp.Scenario.default(), population=12, generations=4)
    whole = sp.plan(scn, threads=1)
    path = tmp_path / "checkpoint.bin"
    sp.plan(scn, threads=2, generations=2, checkpoint_path=path, checkpoint_every=1)
    resumed = sp.plan(scn, threads=2, checkpoint_path=path, checkpoint_every=1, resume=True)
    assert resumed.statistics["generations"] == 4
    np.testing.assert_array_equal(resumed.F, whole.F)
    np.testing.assert_array_equal(resumed.X, whole.X)
    # a checkpoint of the fixed sphere is another scenario's: refused
    with pytest.raises(ValueError, match="checkpoint"):
        sp.plan(sp.Scenario.default(), generations=4, checkpoint_path=path, resume=True)


# -- the files and figures ---------------------------------------------------------------------------
def test_the_files_give_every_cameras_distance_and_read_back(free_plan: sp.PlanResult, tmp_path: Path) -> None:
    write_results(free_plan, tmp_path, figures=False)
    d = json.loads((tmp_path / "plans.json").read_text())
    n = free_plan.scenario.network.cameras
    assert d["scenario"]["sphere"]["radius"] == RANGE
    for a, p in enumerate(d["plans"]):
        assert len(p["genes"]) == 3 * n
        assert [v["distance"] for v in p["viewpoints"]] == free_plan.distances[a].tolist()
        assert list(p["viewpoints"][0])[:3] == ["alpha", "beta", "distance"]
    rows = list(csv.reader(io.StringIO((tmp_path / "front.csv").read_text())))
    genes = rows[0][4:]
    assert genes[:3] == ["gene_alpha_1_deg", "gene_beta_1_deg", "gene_distance_1_m"]
    assert len(genes) == 3 * n
    np.testing.assert_array_equal(np.array(rows[1:], dtype=object)[:, 4:].astype(float), free_plan.X)
    back = read_results(tmp_path)
    np.testing.assert_array_equal(back.X, free_plan.X)
    np.testing.assert_array_equal(back.distances, free_plan.distances)
    assert back.free_distance


def test_a_fixed_sphere_writes_no_distance(small_plan: sp.PlanResult) -> None:
    data = RunData.from_result(small_plan)
    assert not data.free_distance
    assert "distance" not in data.to_json()["plans"][0]["viewpoints"][0]
    assert "distance" not in data.front_csv().splitlines()[0]
    np.testing.assert_array_equal(small_plan.distances, 0.45)
    assert "distance_m" not in small_plan.trajectory(0)["views"][0]


def test_the_trajectory_gives_each_views_distance(free_plan: sp.PlanResult) -> None:
    from sensorplan.trajectory import trajectory_csv

    traj = free_plan.trajectory(0)
    for view in traj["views"]:
        b = view["viewpoint"]
        assert view["distance_m"] == free_plan.distances[0, b]
        position = np.asarray(view["camera_pose"]["position"])
        assert np.linalg.norm(position - free_plan.context.sphere_center) == pytest.approx(view["distance_m"], abs=1e-6)
    rows = list(csv.reader(io.StringIO(trajectory_csv(traj))))
    col = rows[0].index("distance_m")
    assert [float(r[col]) for r in rows[2:]] == [v["distance_m"] for v in traj["views"]]


def test_the_figures_draw_the_shell_and_the_cameras_at_their_distance(free_plan: sp.PlanResult) -> None:
    from sensorplan.cli import summary_table
    from sensorplan.plotting import plot_networks, sphere_radii

    data = RunData.from_result(free_plan)
    geo = data.ensure_geometry()
    assert sphere_radii(geo) == RANGE
    page = payload(data)
    xyz = np.array([[v for v in c if v is not None] for c in page["scene"]["sphere"]], dtype=float).T
    radii = np.linalg.norm(xyz - geo.sphere_center, axis=1)  # (the page rounds to 0.1 mm)
    inner, outer = np.abs(radii - RANGE[0]) < 1e-3, np.abs(radii - RANGE[1]) < 1e-3
    assert inner.any()
    assert outer.any()
    assert np.all(inner | outer), "the two spheres of the shell, nothing else"
    fig = plot_networks(data)
    assert any("the viewing shell (camera distance 0.35-0.6 m)" in t.get_text() for t in fig.texts)
    i = data.chosen[0]
    assert f"{data.distances[i, data.order[i][0]]:.2f} m" in page["plans"][i]["cameras"]
    assert "distance [m]" in summary_table(data)


# -- sweeps -------------------------------------------------------------------------------------------
def test_a_sweep_over_the_radius_setting_runs_fixed_and_free(tmp_path: Path) -> None:
    from sensorplan.sweep import Sweep, analyse, run_sweep

    (tmp_path / "base.toml").write_text('name = "small"\n\n[nsga2]\npopulation = 12\ngenerations = 5\n')
    axes = '[axes]\n"sphere.radius" = [0.45, [0.35, 0.6]]\n'
    (tmp_path / "sweep.toml").write_text(f'name = "radius"\nbase = "base.toml"\n\n{axes}\n[run]\nfigures = false\n')
    sweep = Sweep.load(tmp_path / "sweep.toml")
    assert [r.scenario.sphere.radius_range for r in sweep.runs()] == [None, (0.35, 0.6)]
    out = tmp_path / "out"
    result = run_sweep(sweep, out, workers=1)
    assert len(result.done) == 2, result.failed
    analyse(out)
    rows = list(csv.DictReader(io.StringIO((out / "fronts.csv").read_text())))
    by_run: dict[str, list[float]] = {}
    for row in rows:
        by_run.setdefault(row["run"], []).append(float(row["distance_1_m"]))
    fixed, ranged = (r.name for r in sweep.runs())
    assert set(by_run[fixed]) == {0.45}
    assert all(RANGE[0] <= d <= RANGE[1] for d in by_run[ranged])
