"""Sweeps: expansion of a sweep file, real sweeps on a Dask LocalCluster (run directories, the
combined table, determinism, resume, a failing run), and the analysis against brute force."""

from __future__ import annotations

import csv
import itertools
import json
import logging
import math
import shutil
from pathlib import Path

import numpy as np
import pytest
from distributed import LocalCluster

import sensorplan as sp
from sensorplan import cli
from sensorplan.progress import SweepProgress
from sensorplan.sweep import (
    PERCENTILES,
    Sweep,
    SweepError,
    analyse,
    attainment_surfaces,
    front_hypervolume,
    run_sweep,
)

#: What `sensorplan run` writes (test_cli.py checks the command itself against the same set).
RUN_FILES = {"front.csv", "plans.json", "timings.json", "report.html"} | {
    f"{f}.{e}" for f in ("front", "networks", "convergence") for e in ("png", "svg")
}
# 20 generations: with the closed-form IK, 4 were too few for the 3-camera run of seed 2 to find a
# plan that meets data sufficiency (its viewpoints are solved directly where the numeric IK's failed
# and were repaired to surveyed ones).
SMALL_BASE = 'name = "small"\n\n[nsga2]\npopulation = 12\ngenerations = 20\n'


def _write(path: Path, text: str) -> Path:
    path.write_text(text)
    return path


def _sweep_file(directory: Path, axes: str, run: str = "") -> Path:
    _write(directory / "base.toml", SMALL_BASE)
    return _write(directory / "sweep.toml", f'name = "tiny"\nbase = "base.toml"\n\n[axes]\n{axes}\n{run}')


def _rows(path: Path) -> list[dict[str, str]]:
    with open(path, newline="") as f:
        return list(csv.DictReader(f))


@pytest.fixture(scope="module")
def swept(tmp_path_factory: pytest.TempPathFactory) -> tuple[Sweep, Path, sp.sweep.SweepResult]:
    """A real sweep of 4 small runs (3 and 4 cameras x seeds 1, 2) on a LocalCluster of 2 workers."""
    d = tmp_path_factory.mktemp("sweep")
    sweep = Sweep.load(_sweep_file(d, '"network.cameras" = [3, 4]\n"nsga2.seed" = "1..2"'))
    result = run_sweep(sweep, d / "out", workers=2)
    return sweep, d / "out", result


# -- expansion ---------------------------------------------------------------------------------------
def test_runs_are_the_cartesian_product_of_the_axes(tmp_path: Path) -> None:
    axes = {"network.cameras": [3, 5, 8], "nsga2.seed": "2..4", "sphere.radius": [0.45, 0.5]}
    sweep = Sweep.from_dict({"name": "grid", "axes": axes}, source="grid.toml")
    expected = list(itertools.product([3, 5, 8], [2, 3, 4], [0.45, 0.5]))
    runs = sweep.runs()
    assert [tuple(r.values.values()) for r in runs] == expected
    for run, (n, seed, radius) in zip(runs, expected, strict=True):
        assert (run.scenario.network.cameras, run.scenario.nsga2.seed, run.scenario.sphere.radius) == (n, seed, radius)
        assert run.scenario.objectives == sp.Scenario.default().objectives  # the rest is the base's
    assert runs[0].name == "cameras=3_seed=2_radius=0.45"
    assert len({r.name for r in runs}) == len({r.key for r in runs}) == len(expected)


def test_run_names_are_filesystem_safe_and_unique() -> None:
    # "a b" and "a:b" both read a-b: the names collide and take a hash of the values. ("a/b" is no
    # scenario name at all: a name is not a path.)
    sweep = Sweep.from_dict({"name": "n", "axes": {"name": ["a b", "a:b"]}})
    names = [r.name for r in sweep.runs()]
    assert len(set(names)) == 2
    assert all(n.startswith("name=a-b_") and "/" not in n and " " not in n for n in names)
    # Two axes ending in the same word are named in full.
    sweep = Sweep.from_dict(
        {
            "name": "c",
            "axes": {"sphere.center": [[0.6, 0.0, 0.4]], "environment.table.center": [[0.6, 0.0], [0.5, 0.1]]},
        }
    )
    assert [r.name for r in sweep.runs()] == [
        "sphere-center=0.6,0.0,0.4_environment-table-center=0.6,0.0",
        "sphere-center=0.6,0.0,0.4_environment-table-center=0.5,0.1",
    ]
    assert sweep.runs()[1].scenario.environment.table.center == [0.5, 0.1]
    assert sweep.runs()[1].scenario.environment.table.height == sp.Scenario.default().environment.table.height


def test_a_name_that_is_a_path_is_refused() -> None:
    for bad in ("a/b", "..", "../up", "a\\b"):
        with pytest.raises(SweepError, match="must be a plain name"):
            Sweep.from_dict({"name": bad, "axes": {"nsga2.seed": [1]}})
        with pytest.raises(SweepError, match=r"name: must be a plain name"):
            Sweep.from_dict({"name": "n", "axes": {"name": [bad]}}).runs()


def test_range_syntax_is_inclusive() -> None:
    for text, values in (("1..10", list(range(1, 11))), ("3..3", [3]), (" 0 .. 2 ", [0, 1, 2])):
        sweep = Sweep.from_dict({"name": "r", "axes": {"nsga2.seed": text}})
        assert [r.values["nsga2.seed"] for r in sweep.runs()] == values


def test_the_key_is_the_hash_of_the_resolved_scenario() -> None:
    import hashlib

    run = Sweep.from_dict({"name": "k", "axes": {"nsga2.seed": [7]}}).runs()[0]
    expected = sp.Scenario.default().with_overrides(nsga2={"seed": 7}).to_dict()
    text = json.dumps(expected, sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    assert run.key == hashlib.sha256(text.encode()).hexdigest()


@pytest.mark.parametrize(
    ("body", "names"),
    [
        ('[axes]\n"network.camera" = [2, 4]\n', ["network.camera", "not a scenario key"]),
        ('[axes]\n"nsga2.seeds" = "1..3"\n', ["nsga2.seeds", "not a scenario key"]),
        ('[axes]\n"network.cameras" = [1, 4]\n', ["network.cameras", "greater than or equal to 2", "cameras=1"]),
        ('[axes]\n"sphere.radius" = [0.4, "big"]\n', ["sphere.radius", "radius=big"]),
        ('[axes]\n"nsga2.seed" = "5..1"\n', ["nsga2.seed", "empty range"]),
        ('[axes]\n"nsga2.seed" = "1-5"\n', ["nsga2.seed", "integer range"]),
        ('[axes]\n"nsga2.seed" = []\n', ["nsga2.seed", "no values"]),
        ('[axes]\n"nsga2.seed" = [1, 1]\n', ["nsga2.seed", "given twice"]),
        ("[axes]\n", ["axes", "at least one axis"]),
        ("[axes]\nnetwork.cameras = [2, 4]\n", ["axis network", 'quote a dotted axis key, e.g. "network.cameras"']),
        ('[axis]\n"nsga2.seed" = [1]\n', ["axis", "unknown key"]),
        ('[axes]\n"nsga2.seed" = [1]\n[run]\nthreads = -1\n', ["run.threads", "greater than or equal to 0"]),
        ('[axes]\n"nsga2.seed" = [1]\n[run]\nthread = 1\n', ["run.thread", "unknown key"]),
    ],
)
def test_a_bad_sweep_file_names_the_file_and_the_axis(tmp_path: Path, body: str, names: list[str]) -> None:
    path = _write(tmp_path / "bad.toml", f'name = "bad"\n{body}')
    with pytest.raises(SweepError) as info:
        Sweep.load(path)
    message = str(info.value)
    assert message.startswith(str(path))
    for name in names:
        assert name in message


def test_a_missing_base_scenario_is_named(tmp_path: Path) -> None:
    path = _write(tmp_path / "s.toml", 'name = "s"\nbase = "nowhere.toml"\n[axes]\n"nsga2.seed" = [1]\n')
    with pytest.raises(FileNotFoundError, match=r"s\.toml: base: .*nowhere\.toml"):
        Sweep.load(path)


def test_the_bundled_sweep_loads_by_name() -> None:
    sweep = Sweep.load("cameras")
    assert sweep.axes == {"network.cameras": [2, 4, 6, 8, 12], "nsga2.seed": [1, 2, 3, 4, 5]}
    assert len(sweep) == 25
    assert sweep.threads == 1


# -- a real sweep --------------------------------------------------------------------------------------
def test_every_run_directory_holds_what_sensorplan_run_writes(swept) -> None:
    sweep, out, result = swept
    assert sorted(result.done) == sorted(r.name for r in sweep.runs())
    assert not result.failed
    assert not result.skipped
    for run in sweep.runs():
        d = out / "runs" / run.name
        assert {p.name for p in d.iterdir()} == RUN_FILES | {"run.json", "sensorplan-manifest.json"}
        manifest = json.loads((d / "sensorplan-manifest.json").read_text())
        assert set(manifest["files"]) == RUN_FILES | {"run.json"}, "run.json is one of the set, under its SHA-256"
        record = json.loads((d / "run.json").read_text())
        assert record["key"] == run.key
        assert record["values"] == run.values
        assert json.loads((d / "plans.json").read_text())["scenario"] == run.scenario.to_dict()
    assert not [p for p in (out / "runs").iterdir() if p.name.startswith(".")], "staging left behind"
    assert json.loads((out / "failures.json").read_text()) == []
    for name in (
        "fronts.csv",
        "runs.csv",
        "attainment.csv",
        "hypervolume.csv",
        "cameras_law.csv",
        "fronts.png",
        "fronts.svg",
        "hypervolume.png",
        "hypervolume.svg",
        "report.html",
    ):
        assert (out / name).is_file()
        assert result.files[name] == out / name


def test_the_workers_planned_in_other_processes(swept) -> None:
    import os

    sweep, out, _ = swept
    pids = {json.loads((out / "runs" / r.name / "run.json").read_text())["worker_pid"] for r in sweep.runs()}
    assert os.getpid() not in pids


def test_the_combined_table_is_the_union_of_the_run_fronts(swept) -> None:
    sweep, out, _ = swept
    table = _rows(out / "fronts.csv")
    expected = []
    for run in sweep.runs():
        n = run.scenario.network.cameras
        plans = json.loads((out / "runs" / run.name / "plans.json").read_text())["plans"]
        for row, p in zip(_rows(out / "runs" / run.name / "front.csv"), plans, strict=True):
            views = [v for vp in p["viewpoints"] for v in (vp["alpha"], vp["beta"])]
            expected.append(
                (
                    run.name,
                    run.key,
                    str(n),
                    str(run.values["nsga2.seed"]),
                    row["plan"],
                    row["label"],
                    float(row["f1_m2"]),
                    float(row["f2_rad"]),
                    views,
                )
            )
    got = []
    for row in table:
        n = int(row["network.cameras"])
        views = [float(row[f"{ab}_{i + 1}_deg"]) for i in range(n) for ab in ("alpha", "beta")]
        assert all(row[f"{ab}_{i + 1}_deg"] == "" for i in range(n, 4) for ab in ("alpha", "beta"))
        got.append(
            (
                row["run"],
                row["key"],
                row["network.cameras"],
                row["nsga2.seed"],
                row["plan"],
                row["label"],
                float(row["f1_m2"]),
                float(row["f2"]),
                views,
            )
        )
    assert sorted(got, key=str) == sorted(expected, key=str)
    assert len(got) > 0


def test_a_sweep_run_gives_the_front_of_an_in_process_plan(swept) -> None:
    sweep, out, _ = swept
    run = sweep.runs()[-1]
    result = sp.plan(run.scenario, threads=1)
    rows = _rows(out / "runs" / run.name / "front.csv")
    np.testing.assert_array_equal(np.array([[float(r["f1_m2"]), float(r["f2_rad"])] for r in rows]), result.F)


def _brute_hypervolume(G: np.ndarray, ref: tuple[float, float]) -> float:
    """Area dominated by the points and bounded by ref: a fine grid count would be slow, so the exact
    union of the rectangles [x, ref_x] x [y, ref_y] by sweeping the distinct x."""
    G = G[np.all(G < ref, axis=1)]
    xs = np.unique(np.r_[G[:, 0], ref[0]])
    area = 0.0
    for x0, x1 in itertools.pairwise(xs):
        ys = G[G[:, 0] <= x0, 1]
        if len(ys):
            area += (x1 - x0) * (ref[1] - ys.min())
    return area


def test_hypervolume_per_run_and_setting_from_the_table(swept) -> None:
    sweep, out, _ = swept
    table = _rows(out / "fronts.csv")
    F = np.array([[float(r["f1_m2"]), float(r["f2"])] for r in table])
    G = np.c_[np.log10(F[:, 0]), F[:, 1]]
    G = (G - G.min(axis=0)) / (G.max(axis=0) - G.min(axis=0))
    runs = np.array([r["run"] for r in table])
    expected = {name: _brute_hypervolume(G[runs == name], (1.1, 1.1)) for name in set(runs)}
    got = {r["run"]: float(r["hypervolume"]) for r in _rows(out / "runs.csv")}
    assert got == pytest.approx(expected, rel=1e-12)
    for row in _rows(out / "hypervolume.csv"):
        values = [expected[r.name] for r in sweep.runs() if str(r.values["network.cameras"]) == row["network.cameras"]]
        assert int(row["runs"]) == len(values) == 2
        assert float(row["mean"]) == pytest.approx(np.mean(values))
        assert float(row["std"]) == pytest.approx(np.std(values, ddof=1))
        assert float(row["median"]) == pytest.approx(np.median(values))


def test_resume_does_no_finished_run_again(swept, tmp_path: Path) -> None:
    sweep, first, _ = swept
    out = tmp_path / "out"
    shutil.copytree(first, out)  # copy2: the modification times come along

    def stamps() -> dict[str, tuple[int, int]]:
        return {
            r.name: (
                (out / "runs" / r.name / "run.json").stat().st_mtime_ns,
                (out / "runs" / r.name / "plans.json").stat().st_mtime_ns,
            )
            for r in sweep.runs()
        }

    before = stamps()
    again = run_sweep(sweep, out, workers=1)
    assert sorted(again.skipped) == sorted(before)
    assert again.done == []
    assert again.failed == {}
    assert stamps() == before
    redo = sweep.runs()[1].name
    shutil.rmtree(out / "runs" / redo)
    # What a try killed inside write_results leaves beside the run's directory; a kept run's stays.
    left = [out / "runs" / f".{redo}.new-x1", out / "runs" / f".{redo}.old-x2"]
    kept = out / "runs" / f".{sweep.runs()[0].name}.new-x3"
    for d in (*left, kept):
        d.mkdir()
        (d / "plans.json").write_text("{")
        # A staging directory has its manifest from its first moment: it says what in it is sensorplan's.
        (d / "sensorplan-manifest.json").write_text(
            json.dumps({"format": "sensorplan-manifest/1", "kind": "run", "files": {"plans.json": ""}})
        )
    # This time on an existing cluster, by its scheduler's address.
    with LocalCluster(n_workers=1, threads_per_worker=1, dashboard_address=None, silence_logs=logging.CRITICAL) as c:
        third = run_sweep(sweep, out, scheduler=c.scheduler_address)
    assert third.done == [redo]
    assert sorted(third.skipped) == sorted(set(before) - {redo})
    after = stamps()
    assert {k: v for k, v in after.items() if k != redo} == {k: v for k, v in before.items() if k != redo}
    assert (out / "runs" / redo / "plans.json").read_bytes() == (first / "runs" / redo / "plans.json").read_bytes()
    assert not any(d.exists() for d in left)
    assert kept.is_dir()


def test_a_run_of_another_scenario_in_the_directory_is_redone(swept, tmp_path: Path) -> None:
    sweep, first, _ = swept
    out = tmp_path / "out"
    shutil.copytree(first, out)
    run = sweep.runs()[0]
    record = json.loads((out / "runs" / run.name / "run.json").read_text())
    (out / "runs" / run.name / "run.json").write_text(json.dumps({**record, "key": "0" * 64}))
    states = {r.name: s for r, s in sp.sweep.describe_runs(sweep, out)}
    assert states[run.name] == "to do"
    assert list(states.values()).count("done") == len(sweep) - 1


def test_a_run_whose_files_changed_on_disk_is_redone(swept, tmp_path: Path) -> None:
    """run.json, plans.json and front.csv are checked against the run's manifest (SHA-256): a flipped
    byte in any of them makes the run one to plan again, not a result to trust."""
    sweep, first, _ = swept
    for i, name in enumerate(("run.json", "plans.json", "front.csv")):
        out = tmp_path / f"out{i}"
        shutil.copytree(first, out)
        run = sweep.runs()[i % len(sweep)]
        path = out / "runs" / run.name / name
        content = bytearray(path.read_bytes())
        content[len(content) // 2] ^= 0x01
        path.write_bytes(bytes(content))
        states = {r.name: s for r, s in sp.sweep.describe_runs(sweep, out)}
        assert states[run.name] == "to do", name
        assert list(states.values()).count("done") == len(sweep) - 1


def test_a_sweep_refuses_a_directory_not_its_own(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    out = tmp_path / "mine"
    out.mkdir()
    (out / "notes.txt").write_text("the user's")
    path = _sweep_file(tmp_path, '"network.cameras" = [4]', "[run]\nfigures = false\n")
    assert cli.main(["sweep", str(path), "-o", str(out), "--workers", "1"]) == 2
    err = capsys.readouterr().err
    assert err.count("\n") == 1
    assert "not a sensorplan output" in err
    assert "--force" in err
    assert [p.name for p in out.iterdir()] == ["notes.txt"]


# -- a failing run --------------------------------------------------------------------------------------
def test_a_failing_run_is_reported_and_the_others_complete(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    # On a 3 m sphere no viewpoint is reachable: the planner's preflight raises InfeasibleScenario.
    path = _sweep_file(tmp_path, '"network.cameras" = [4]\n"sphere.radius" = [0.45, 3.0]', "[run]\nfigures = false\n")
    sweep = Sweep.load(path)
    good, bad = (r.name for r in sweep.runs())
    out = tmp_path / "out"
    result = run_sweep(sweep, out, workers=2)
    assert result.done == [good]
    assert list(result.failed) == [bad]
    assert result.failed[bad].startswith("InfeasibleScenario: ")
    assert "no viewpoint on the viewing sphere" in result.failed[bad]
    failures = json.loads((out / "failures.json").read_text())
    assert [f["name"] for f in failures] == [bad]
    assert failures[0]["error"] == result.failed[bad]
    assert "Traceback" in (out / "runs" / bad / "error.txt").read_text()
    # [run] figures = false: the run's files but its figures
    assert {p.name for p in (out / "runs" / good).iterdir()} == {
        "front.csv",
        "plans.json",
        "timings.json",
        "run.json",
        "sensorplan-manifest.json",
    }
    assert [r["status"] for r in _rows(out / "runs.csv")] == ["done", "failed"]
    # The CLI on the same directory: the finished run is kept, the failed one is tried again and
    # reported, and the exit status is 1.
    capsys.readouterr()
    assert cli.main(["sweep", str(path), "-o", str(out), "--workers", "1"]) == 1
    captured = capsys.readouterr()
    assert f"skipped {good}" in captured.out
    assert f"failed  {bad}" in captured.out
    assert "0 runs planned, 1 done before, 1 failed" in captured.out
    err = captured.err.strip().splitlines()
    assert len(err) == 1
    assert bad in err[0]
    assert "no viewpoint on the viewing sphere" in err[0]


# -- the command line --------------------------------------------------------------------------------------
def test_dry_run_lists_the_runs_and_which_are_done(swept, capsys: pytest.CaptureFixture[str]) -> None:
    sweep, out, _ = swept
    assert cli.main(["sweep", sweep.source, "-o", str(out), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    for run in sweep.runs():
        assert any(line.split()[:2] == ["done", run.name] for line in lines)
    n = len(sweep)
    assert lines[-1].startswith(f"{n} runs over network.cameras (2), nsga2.seed (2): {n} done, 0 to run")


def test_dry_run_of_a_fresh_directory_plans_nothing(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["sweep", "cameras", "-o", str(tmp_path / "out"), "--dry-run"]) == 0
    lines = capsys.readouterr().out.splitlines()
    assert sum(line.startswith("to do ") for line in lines) == 25
    assert not (tmp_path / "out").exists()


@pytest.mark.parametrize("body", ['[axes]\n"network.camera" = [2]\n', '[axes]\n"nsga2.seed" = "x"\n', "name = "])
def test_a_bad_sweep_file_exits_2_with_one_line(tmp_path: Path, body: str, capsys: pytest.CaptureFixture[str]) -> None:
    path = _write(tmp_path / "bad.toml", f'name = "bad"\n{body}' if body != "name = " else body)
    assert cli.main(["sweep", str(path), "-o", str(tmp_path / "out")]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert err[0].startswith(f"sensorplan: error: {path}")
    assert not (tmp_path / "out").exists()


def test_an_unreachable_scheduler_exits_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str], monkeypatch: pytest.MonkeyPatch
) -> None:
    monkeypatch.setattr(sp.sweep.execution, "CONNECT_TIMEOUT", 0.5)
    path = _sweep_file(tmp_path, '"nsga2.seed" = [1]')
    assert cli.main(["sweep", str(path), "-o", str(tmp_path / "out"), "--scheduler", "tcp://127.0.0.1:9"]) == 2
    err = capsys.readouterr().err.strip().splitlines()
    assert len(err) == 1
    assert "--scheduler tcp://127.0.0.1:9: cannot connect to a Dask scheduler" in err[0]


def test_a_missing_sweep_file_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["sweep", str(tmp_path / "none.toml")]) == 2
    assert "sweep file not found" in capsys.readouterr().err


# -- the analysis against brute force ---------------------------------------------------------------------
def _brute_attainment(fronts: list[np.ndarray], k: int) -> np.ndarray:
    """The k-th attainment surface: the minimal points among those weakly dominated by a point of at
    least k of the fronts. Its corners lie on the grid of the fronts' coordinates."""
    points = np.concatenate(fronts)
    grid = np.array(list(itertools.product(np.unique(points[:, 0]), np.unique(points[:, 1]))))
    count = sum(np.any(np.all(F[None, :, :] <= grid[:, None, :], axis=2), axis=1).astype(int) for F in fronts)
    attained = grid[count >= k]
    minimal = [z for z in attained if not np.any(np.all(attained <= z, axis=1) & np.any(attained < z, axis=1))]
    return np.array(sorted(map(tuple, minimal))).reshape(-1, 2)


def _random_front(rng: np.random.Generator, size: int) -> np.ndarray:
    """A non-dominated set on a small integer grid (ties between fronts are likely)."""
    P = rng.integers(0, 12, size=(size, 2)).astype(float)
    keep = [p for p in P if not np.any(np.all(P <= p, axis=1) & np.any(P < p, axis=1))]
    return np.unique(np.array(keep), axis=0)


@pytest.mark.parametrize("seed", range(6))
def test_attainment_surfaces_match_brute_force(seed: int) -> None:
    rng = np.random.default_rng(seed)
    fronts = [_random_front(rng, int(rng.integers(1, 7))) for _ in range(4)]
    surfaces = attainment_surfaces(fronts, percentiles=(25, 50, 75, 100))
    for p, k in ((25, 1), (50, 2), (75, 3), (100, 4)):
        np.testing.assert_array_equal(surfaces[p], _brute_attainment(fronts, k))


def test_an_empty_front_counts_and_attains_nothing() -> None:
    rng = np.random.default_rng(11)
    fronts = [_random_front(rng, 4) for _ in range(3)]
    surfaces = attainment_surfaces([*fronts, np.zeros((0, 2))], percentiles=PERCENTILES)
    for p, k in ((25, 1), (50, 2), (75, 3)):  # of 4 runs; the empty one never attains
        np.testing.assert_array_equal(surfaces[p], _brute_attainment(fronts, k))
    assert len(attainment_surfaces([*fronts, np.zeros((0, 2))], percentiles=(100,))[100]) == 0


def test_the_median_surface_of_two_identical_fronts_is_the_front() -> None:
    F = np.array([[1.0, 5.0], [2.0, 3.0], [4.0, 1.0]])
    for p in (25, 50, 75):
        np.testing.assert_array_equal(attainment_surfaces([F, F.copy()])[p], F)


def test_hypervolume_of_a_hand_made_front() -> None:
    # In the sweep's space (log10 f1, f2) with lo = 0, hi = 1 the points are (0.2, 0.9), (0.5, 0.4),
    # (0.8, 0.1): to (1.1, 1.1) the area is 0.3 * 0.2 + 0.3 * 0.7 + 0.3 * 1.0 = 0.57.
    F = np.array([[10**0.2, 0.9], [10**0.5, 0.4], [10**0.8, 0.1]])
    assert front_hypervolume(F, np.zeros(2), np.ones(2)) == pytest.approx(0.57, rel=1e-12)
    # A dominated point adds nothing; the scale of the normalisation scales the area.
    with_dominated = np.r_[F, [[10**0.6, 0.95]]]
    assert front_hypervolume(with_dominated, np.zeros(2), np.ones(2)) == pytest.approx(0.57, rel=1e-12)
    G = np.array([[0.2, 0.9], [0.5, 0.4], [0.8, 0.1]]) / 2
    assert front_hypervolume(F, np.zeros(2), np.full(2, 2.0)) == pytest.approx(_brute_hypervolume(G, (1.1, 1.1)))


def test_analyse_on_its_own_rewrites_the_tables(swept, tmp_path: Path) -> None:
    _, first, _ = swept
    out = tmp_path / "out"
    shutil.copytree(first, out)
    for name in ("fronts.csv", "attainment.csv", "hypervolume.csv", "fronts.png"):
        (out / name).unlink()
    analysis = analyse(out)
    assert (out / "fronts.csv").read_bytes() == (first / "fronts.csv").read_bytes()
    assert (out / "attainment.csv").read_bytes() == (first / "attainment.csv").read_bytes()
    assert (out / "fronts.png").is_file()
    # The median surface of each setting, against brute force over its runs' fronts read from the table.
    table = _rows(out / "fronts.csv")
    for s in analysis.settings:
        fronts = [np.array([[float(r["f1_m2"]), float(r["f2"])] for r in table if r["run"] == name]) for name in s.runs]
        np.testing.assert_array_equal(s.attainment[50], _brute_attainment(fronts, math.ceil(0.5 * len(fronts))))
    assert [law["cameras"] for law in analysis.cameras_law] == [[3, 4]]
    best = [min(float(r["f1_m2"]) for r in table if r["network.cameras"] == str(n)) for n in (3, 4)]
    assert analysis.cameras_law[0]["best_f1"] == best
    assert analysis.cameras_law[0]["c"] == pytest.approx((3 * best[0] + 4 * best[1]) / 2)  # the median of n f1


def test_progress_on_a_terminal_is_a_bar_and_otherwise_lines() -> None:
    import io

    for terminal in (True, False):
        out = io.StringIO()
        with SweepProgress(3, terminal, out) as progress:
            progress("a=1", "skipped", 1, 0, 3, "done before")
            progress("a=2", "failed", 2, 1, 3, "ScenarioError: boom")
            progress("a=3", "done", 3, 1, 3, "5 plans, 1.0 s")
        text = out.getvalue()
        if terminal:
            assert "runs" in text
            assert "3/3" in text
            assert "failed 1" in text
            assert "failed: a=2: ScenarioError: boom" in text
        else:
            rows = [line.split()[:4] for line in text.splitlines()]
            assert rows == [
                ["run", "1/3", "skipped", "a=1"],
                ["run", "2/3", "failed", "a=2"],
                ["run", "3/3", "done", "a=3"],
            ]
            assert "(ScenarioError: boom)" in text
