"""Issue #18 parts 1 and 2: features that cannot be seen (faces resting on the table left out of the
sampling, unseeable features dropped) and coverage (a minimum covered fraction, coverage as a third
objective), each checked against an independent computation: the faces on the table's plane counted
with numpy, the survey's own counts, views per feature counted from the scene's visibility test,
non-dominance by brute force over every pair of plans."""

from __future__ import annotations

import csv
import json
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sensorplan as sp
from sensorplan import _core, cli
from sensorplan.planner import PREFLIGHT_STEP, build_problem, check_reachable
from sensorplan.results import read_results, write_results
from sensorplan.run_data import RunData
from sensorplan.scenario import InfeasibleScenario, Scenario, ScenarioError

# -- a cell where 4 cameras cannot see every feature twice ------------------------------------------
#: A 0.1 m cube on the default table with two features on each of three faces (+z, +y, -y). With
#: max_incidence = 30 deg a camera sees at most one face: the face normals are 90 deg apart and the
#: rays from one camera to the features of two faces differ by less than 15 deg (the features are
#: within 0.1 m of each other, the camera 0.45 m away), so a camera within 30 deg of two normals
#: would need 30 + 30 + 15 >= 90. Every face needs 2 cameras: 6 cameras for full coverage, and 4
#: cover at most two faces, 4 of the 6 features.
CUBE_FEATURES = [
    (-0.025, 0.0, 0.1, 0, 0, 1),
    (0.025, 0.0, 0.1, 0, 0, 1),
    (-0.025, 0.05, 0.05, 0, 1, 0),
    (0.025, 0.05, 0.05, 0, 1, 0),
    (-0.025, -0.05, 0.05, 0, -1, 0),
    (0.025, -0.05, 0.05, 0, -1, 0),
]
FACE_OF = np.array([0, 0, 1, 1, 2, 2])


def _cube_obj(path: Path, half: float = 0.05, height: float = 0.1) -> Path:
    v = [(x, y, z) for z in (0.0, height) for y in (-half, half) for x in (-half, half)]
    quads = [(0, 2, 3, 1), (4, 5, 7, 6), (0, 1, 5, 4), (2, 6, 7, 3), (0, 4, 6, 2), (1, 3, 7, 5)]
    tris = [t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))]
    lines = [f"v {x} {y} {z}" for x, y, z in v] + [f"f {a + 1} {b + 1} {c + 1}" for a, b, c in tris]
    path.write_text("\n".join(lines) + "\n")
    return path


def _cube_scenario(directory: Path, cameras: int, extra: str = "") -> Path:
    _cube_obj(directory / "cube.obj")
    with open(directory / "cube_features.csv", "w") as f:
        f.write("x,y,z,nx,ny,nz\n")
        for row in CUBE_FEATURES:
            f.write(",".join(str(v) for v in row) + "\n")
    path = directory / f"cube{cameras}.toml"
    path.write_text(
        f'name = "cube{cameras}"\n'
        '[object]\nmesh = "cube.obj"\nfeatures = "cube_features.csv"\n'
        "pose = { xyz = [0.6, 0.0, 0.35], rpy = [0, 0, 0] }\n"
        f"[network]\ncameras = {cameras}\nmax_incidence = 30.0\n{extra}"
        "[nsga2]\npopulation = 40\ngenerations = 25\nsurvey_seeds = 10\n"
    )
    return path


def _views_per_feature(result: sp.PlanResult, i: int) -> np.ndarray:
    """Cameras of plan i that see each feature, by the scene's own visibility test of its camera poses
    (not the planner's evaluation); cameras at one position (within 1e-6 m, e.g. two at the pole)
    count once, as in the planner (planning.hpp, kCoincidentCameras)."""
    c = result.scenario.camera
    K = np.array([[c.fx, 0.0, c.cx], [0.0, c.fy, c.cy], [0.0, 0.0, 1.0]])
    visible, _ = result.context.scene.visibility(result.camera_poses[i], K, c.width, c.height)
    positions = result.camera_poses[i][:, :3, 3]
    counts = np.zeros(visible.shape[1], dtype=int)
    for j in range(visible.shape[1]):
        seen: list[np.ndarray] = []
        for k in np.flatnonzero(visible[:, j]):
            if all(np.linalg.norm(positions[k] - p) > 1e-6 for p in seen):
                seen.append(positions[k])
        counts[j] = len(seen)
    return counts


def _assert_non_dominated(F: np.ndarray) -> None:
    for a in range(len(F)):
        for b in range(len(F)):
            if a != b:
                assert not (np.all(F[b] <= F[a]) and np.any(F[b] < F[a])), f"plan {a} is dominated by plan {b}"


@pytest.fixture(scope="module")
def cube_runs(tmp_path_factory: pytest.TempPathFactory) -> dict[int, sp.PlanResult]:
    """The coverage objective on the cube cell for 4, 6 and 8 cameras (a small sweep over n)."""
    d = tmp_path_factory.mktemp("cube")
    extra = "min_coverage = 0.3\n[objectives]\ncoverage = true\n"
    return {n: sp.plan(Scenario.load(_cube_scenario(d, n, extra))) for n in (4, 6, 8)}


def test_the_cube_cell_is_as_designed(tmp_path: Path) -> None:
    # Every feature is seen from the survey, but no survey viewpoint sees two faces.
    problem, ctx = build_problem(Scenario.load(_cube_scenario(tmp_path, 4, "min_coverage = 0.3\n")))
    assert np.all(np.asarray(check_reachable(problem, ctx)["seen_from"]) > 0)
    for b in np.arange(0.0, 90.0 + 1e-9, PREFLIGHT_STEP):
        for a in np.arange(-180.0, 180.0, PREFLIGHT_STEP):
            v = problem.decode_viewpoint(a, b)
            if v["valid"] and not v["repaired"]:
                assert len(set(FACE_OF[np.asarray(v["visible"])])) == 1, (a, b)


def test_coverage_runs_cover_everything_with_more_cameras_and_part_with_four(cube_runs) -> None:
    best = {n: float(r.coverage.max()) for n, r in cube_runs.items()}
    assert best[4] <= 4 / 6 + 1e-12  # two faces at most (the cell's design)
    assert best[4] >= 2 / 6 - 1e-12
    # Six cameras can cover the cell (two a face) but leave the search no spare; eight find it.
    assert best[4] <= best[6] <= best[8] == 1.0, best
    for r in cube_runs.values():
        assert r.F.shape[1] == 3
        assert np.all(r.coverage >= 0.3)


def test_the_coverage_front_is_non_dominated_in_three_objectives(cube_runs) -> None:
    for r in cube_runs.values():
        _assert_non_dominated(r.F)
        assert len(np.unique(r.F, axis=0)) == len(r.F)


def test_coverage_and_f1_against_an_independent_count_of_views(cube_runs) -> None:
    for r in cube_runs.values():
        m = len(r.context.features)
        for i in range(len(r)):
            views = _views_per_feature(r, i)
            np.testing.assert_array_equal(views, r.view_counts[i])
            covered = views >= r.scenario.network.min_views
            assert r.coverage[i] == covered.sum() / m
            assert r.F[i, 2] == (m - covered.sum()) / m
            # f1: the worst covered feature's largest covariance diagonal element (Eq. 3 over those)
            worst = max(float(np.max(np.diag(r.covariances[i, j]))) for j in np.flatnonzero(covered))
            assert r.F[i, 0] == worst


def test_min_coverage_below_one_gives_feasible_plans_of_partial_coverage(tmp_path: Path) -> None:
    r = sp.plan(Scenario.load(_cube_scenario(tmp_path, 4, "min_coverage = 0.5\n")))
    assert r.F.shape[1] == 2
    assert len(r) > 0
    for i in range(len(r)):
        covered = _views_per_feature(r, i) >= 2
        assert covered.mean() >= 0.5
        assert covered.mean() == r.coverage[i] < 1
    _assert_non_dominated(r.F)
    # With every feature asked for, the same cell has no feasible plan of 4 cameras.
    with pytest.raises(InfeasibleScenario, match="no plan meets data sufficiency"):
        sp.plan(Scenario.load(_cube_scenario(tmp_path, 4)))


def test_three_objective_files_round_trip(cube_runs, tmp_path: Path) -> None:
    r = cube_runs[6]
    write_results(r, tmp_path / "out", figures=False)
    with open(tmp_path / "out" / "front.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert [float(row["coverage"]) for row in rows] == r.coverage.tolist()
    plans = json.loads((tmp_path / "out" / "plans.json").read_text())["plans"]
    assert [p["f3"] for p in plans] == r.F[:, 2].tolist()
    back = read_results(tmp_path / "out")
    np.testing.assert_array_equal(back.F, r.F)
    np.testing.assert_array_equal(back.coverage, r.coverage)
    assert back.chosen == RunData.from_result(r).chosen


def test_plans_a_to_f_spread_over_three_objectives(cube_runs) -> None:
    r = max(cube_runs.values(), key=len)
    chosen = r.pick(6)
    assert len(chosen) == min(6, len(r))
    assert chosen == sorted(set(chosen))
    if len(r) > 6:
        # farthest-point order, recomputed here: the most accurate plan, then the farthest each time
        lo, hi = r.F.min(axis=0), r.F.max(axis=0)
        G = (r.F - lo) / np.where(hi > lo, hi - lo, 1.0)
        picked = [0]
        while len(picked) < 6:
            d = np.min([np.linalg.norm(G - G[p], axis=1) for p in picked], axis=0)
            picked.append(int(np.argmax(d)))
        assert chosen == sorted(picked)
        assert int(np.argmin(r.F[:, 2])) in chosen or r.F[:, 2].min() == r.F[chosen, 2].min()


def test_history_hypervolume_in_three_objectives_reaches_one(cube_runs) -> None:
    # normalised by the final front, the last generation's feasible front is the front: its
    # hypervolume is the front's own, computed here with moocore directly
    import moocore

    r = cube_runs[6]
    lo, hi = r.F.min(axis=0), r.F.max(axis=0)
    G = (r.F - lo) / np.where(hi > lo, hi - lo, 1.0)
    assert r.history[-1]["hypervolume"] == pytest.approx(float(moocore.hypervolume(G, ref=[1.1, 1.1, 1.1])))


# -- scenario validation ----------------------------------------------------------------------------
@pytest.mark.parametrize(
    ("data", "needle"),
    [
        ({"network": {"min_coverage": 1.5}}, "network.min_coverage"),
        ({"network": {"min_coverage": -0.1}}, "network.min_coverage"),
        ({"network": {"unseeable": "ignore"}}, "network.unseeable"),
        ({"object": {"contact_faces": "maybe"}}, "object.contact_faces"),
        ({"objectives": {"coverage": True}}, "min_coverage < 1"),
        ({"objectives": {"coverage": "yes please"}}, "objectives.coverage"),
    ],
)
def test_bad_coverage_settings_name_the_file_and_the_key(data: dict, needle: str) -> None:
    with pytest.raises(ScenarioError, match=r"cell\.toml") as e:
        Scenario.from_dict(data, source="cell.toml")
    assert needle in str(e.value)


def test_the_new_keys_are_left_out_of_the_recorded_scenario_at_their_defaults() -> None:
    d = Scenario.default().to_dict()
    assert "unseeable" not in d["network"]
    assert "min_coverage" not in d["network"]
    assert "coverage" not in d["objectives"]
    assert "contact_faces" not in d["object"]
    d = Scenario.from_dict({"network": {"min_coverage": 0.5, "unseeable": "drop"}}).to_dict()
    assert d["network"]["min_coverage"] == 0.5
    assert d["network"]["unseeable"] == "drop"


# -- faces resting on the table ----------------------------------------------------------------------
def _face_normals_areas(V: np.ndarray, T: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    c = np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]])
    area = np.linalg.norm(c, axis=1) / 2
    return c / np.maximum(2 * area, 1e-300)[:, None], area


def test_the_bracket_rests_on_the_table_by_its_bottom() -> None:
    _, ctx = build_problem(Scenario.default())
    mesh = ctx.object_mesh
    V, T = np.asarray(mesh.vertices), np.asarray(mesh.faces)
    flags = np.asarray(_core.contact_faces(mesh, ctx.scene.environment))
    # Independently: the faces whose three vertices lie on the table's top plane and that face down.
    top = Scenario.default().environment.table.height
    normals, area = _face_normals_areas(V, T)
    on_top = np.all(np.abs(V[T][:, :, 2] - top) < 1e-9, axis=1) & (normals[:, 2] < -0.999)
    np.testing.assert_array_equal(flags, on_top)
    assert area[flags].sum() == pytest.approx(0.192 * 0.128, rel=1e-6)  # the whole footprint (the OBJ keeps 6 digits)
    # Lifted 1 mm off the table, nothing rests on it.
    lifted = Scenario.from_dict({"object": {"pose": {"xyz": [0.6, 0.0, 0.351], "rpy": [0, 0, np.pi]}}})
    _, ctx = build_problem(lifted)
    assert not np.any(_core.contact_faces(ctx.object_mesh, ctx.scene.environment))


def test_sampling_leaves_out_the_resting_faces_unless_kept() -> None:
    top = Scenario.default().environment.table.height

    def on_bottom(scn: Scenario) -> int:
        _, ctx = build_problem(scn)  # (no survey: every sampled feature stays)
        P, N = np.asarray(ctx.features.points), np.asarray(ctx.features.normals)
        return int(np.sum((np.abs(P[:, 2] - top) < 1e-9) & (N[:, 2] < -0.999)))

    dropped = Scenario.from_dict({"object": {"sample_features": 200, "feature_spacing": 0.012}})
    kept = Scenario.from_dict({"object": {"sample_features": 200, "feature_spacing": 0.012, "contact_faces": "keep"}})
    assert on_bottom(dropped) == 0
    assert on_bottom(kept) > 0  # the footprint is about an eighth of the area: ~25 of 200 expected


# -- unseeable features ---------------------------------------------------------------------------
def test_too_many_features_for_the_area_left_say_what_to_change() -> None:
    # 200 features 2 cm apart fit on the bracket with its bottom, not without it
    with pytest.raises(ScenarioError, match=r"object.sample_features: .*only \d+ of 200 .*contact_faces = \"keep\""):
        build_problem(Scenario.from_dict({"object": {"sample_features": 200}}))


def test_drop_leaves_out_exactly_the_features_the_survey_never_sees() -> None:
    scn = Scenario.from_dict({"object": {"sample_features": 200, "feature_spacing": 0.012}})
    problem, ctx = build_problem(scn)
    seen_from = np.asarray(problem.survey(PREFLIGHT_STEP, 0)["seen_from"])
    unseen = np.flatnonzero(seen_from == 0)
    assert len(unseen) > 0
    with pytest.raises(InfeasibleScenario, match=f"and {len(unseen) - 1} more"):
        check_reachable(problem, ctx)
    dropped_problem, dropped_ctx = build_problem(scn.with_overrides(network={"unseeable": "drop"}))
    np.testing.assert_array_equal(dropped_ctx.dropped, unseen)
    assert dropped_ctx.all_features == 200
    assert len(dropped_ctx.features) == 200 - len(unseen)
    kept = np.flatnonzero(seen_from > 0)
    np.testing.assert_array_equal(np.asarray(dropped_ctx.features.points), np.asarray(ctx.features.points)[kept])
    np.testing.assert_array_equal(dropped_ctx.dropped_points, np.asarray(ctx.features.points)[unseen])
    survey = check_reachable(dropped_problem, dropped_ctx)  # now passes
    np.testing.assert_array_equal(np.asarray(survey["seen_from"]), seen_from[kept])


def test_a_run_with_dropped_features_lists_them(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    path = tmp_path / "drop.toml"
    path.write_text(
        'name = "drop"\n[object]\nsample_features = 200\nfeature_spacing = 0.012\n'
        '[network]\nunseeable = "drop"\nmin_coverage = 0.5\n'
        "[nsga2]\npopulation = 16\ngenerations = 3\nsurvey_seeds = 8\n"
    )
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out")]) == 0
    out = capsys.readouterr().out
    _, ctx = build_problem(Scenario.load(path))
    d = len(ctx.dropped)
    assert f"{d} of 200 features seen from no viewpoint of the sphere were left out" in out
    assert ", ".join(str(j) for j in ctx.dropped[:5]) in out
    plans = json.loads((tmp_path / "out" / "plans.json").read_text())
    assert plans["dropped_features"] == {"count": d, "of": 200, "indices": ctx.dropped.tolist()}
    assert all(len(p["view_counts"]) == 200 - d and p["coverage"] >= 0.5 for p in plans["plans"])
    back = read_results(tmp_path / "out")
    assert back.dropped == ctx.dropped.tolist()
    assert len(back.ensure_geometry().dropped_points) == d
    from sensorplan.report import payload

    assert len(payload(back)["scene"]["dropped"][0]) == d  # the report draws them apart


# -- a sweep over the number of cameras with the coverage objective -------------------------------------
def test_a_coverage_sweep_compares_runs_in_three_objectives(tmp_path: Path) -> None:
    import moocore

    from sensorplan.quality import log10_f1
    from sensorplan.sweep import Sweep, run_sweep

    base = _cube_scenario(tmp_path, 4, "min_coverage = 0.3\n[objectives]\ncoverage = true\n")
    sweep_path = tmp_path / "sweep.toml"
    sweep_path.write_text(
        f'name = "cover"\nbase = "{base.name}"\n[axes]\n"network.cameras" = [4, 8]\n"nsga2.seed" = [1, 2]\n'
        "[run]\nfigures = false\n"
    )
    result = run_sweep(Sweep.load(sweep_path), tmp_path / "out", workers=1)
    assert not result.failed
    a = result.analysis
    assert a is not None
    assert a.three
    with open(tmp_path / "out" / "attainment.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert "uncovered" in rows[0]
    # n = 4 never attains full coverage; n = 8 does, at every level its runs reach it
    by_n = {int(r["network.cameras"]): [] for r in rows}
    for r in rows:
        by_n[int(r["network.cameras"])].append(float(r["uncovered"]))
    assert min(by_n[4]) >= 2 / 6 - 1e-12
    assert min(by_n[8]) == 0.0
    # each run's hypervolume: moocore on (log10 f1, f2, 1 - coverage) normalised over the sweep
    G = {f.name: np.c_[log10_f1(f.F)[:, :2], 1 - f.coverage] for f in a.fronts}
    everything = np.concatenate(list(G.values()))
    lo, hi = everything.min(axis=0), everything.max(axis=0)
    with open(tmp_path / "out" / "runs.csv", newline="") as f:
        runs = {r["run"]: float(r["hypervolume"]) for r in csv.DictReader(f)}
    for name, g in G.items():
        N = (g - lo) / np.where(hi > lo, hi - lo, 1.0)
        assert runs[name] == pytest.approx(float(moocore.hypervolume(N, ref=[1.1, 1.1, 1.1])), rel=1e-12)
    # the cameras law takes f1 of full-coverage plans only: none with 4 cameras
    assert [law["cameras"] for law in a.cameras_law] == [[8]]


# -- the report of a run with coverage and dropped features, in a real browser ---------------------------
def test_the_report_colours_the_front_by_coverage_and_draws_the_dropped_features(tmp_path: Path, browser: Any) -> None:
    path = tmp_path / "drop.toml"
    path.write_text(
        'name = "drop"\n[object]\nsample_features = 200\nfeature_spacing = 0.012\n'
        '[network]\nunseeable = "drop"\nmin_coverage = 0.6\n[objectives]\ncoverage = true\n'
        "[nsga2]\npopulation = 16\ngenerations = 3\nsurvey_seeds = 8\n"
    )
    r = sp.plan(Scenario.load(path))
    write_results(r, tmp_path / "out")
    errors: list[str] = []
    context = browser.new_context(viewport={"width": 1500, "height": 1200})
    try:
        page = context.new_page()
        page.on("pageerror", lambda e: errors.append(str(e)))
        page.on("console", lambda m: errors.append(m.text) if m.type == "error" else None)
        page.goto((tmp_path / "out" / "report.html").as_uri())
        page.wait_for_function("window.sensorplan && window.sensorplan.ready === true", timeout=120_000)
        front = page.evaluate("document.getElementById('front').data[0]")
        dropped = page.evaluate(
            "document.getElementById('cell').data.filter((t) => t.name.startsWith('unseeable')).map((t) => t.x.length)"
        )
        page.evaluate("window.sensorplan.select(1)")  # another plan: the arm trace keeps its index
        arm = page.evaluate(
            "document.getElementById('cell').data[document.getElementById('cell').data.length - 1].name"
        )
    finally:
        context.close()
    assert errors == []
    np.testing.assert_allclose(front["marker"]["color"], 100 * r.coverage)
    assert dropped == [len(r.context.dropped)]
    assert arm == "arm"
