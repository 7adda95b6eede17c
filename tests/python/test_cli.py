"""The command line end to end: `sensorplan run` on a small scenario, the other commands, and a corpus
of broken scenarios that must each give one clear line and exit status 2."""

from __future__ import annotations

import csv
import hashlib
import json
import subprocess
import sys
from pathlib import Path

import pytest

import sensorplan as sp
from sensorplan import cli

BROKEN = Path(__file__).parent / "data" / "broken_scenarios"


@pytest.fixture(scope="module")
def small_run(
    small_scenario: Path, small_plan: sp.PlanResult, tmp_path_factory: pytest.TempPathFactory
) -> tuple[Path, str]:
    """One `sensorplan run` of the small scenario on one thread, with its printed output: the front of
    the shared small plan (so, plans)."""
    out = tmp_path_factory.mktemp("run") / "out"
    proc = subprocess.run(
        [sys.executable, "-m", "sensorplan", "run", str(small_scenario), "-o", str(out), "--threads", "1"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode == 0, proc.stderr
    with open(out / "front.csv", newline="") as f:
        front = [[float(row["f1_m2"]), float(row["f2_rad"])] for row in csv.DictReader(f)]
    assert front == small_plan.F.tolist()
    return out, proc.stdout


def test_run_writes_every_file(small_run: tuple[Path, str]) -> None:
    out, _ = small_run
    names = {p.name for p in out.iterdir()}
    expected = {"front.csv", "plans.json", "timings.json", "report.html"} | {
        f"{f}.{e}" for f in ("front", "networks", "convergence") for e in ("png", "svg")
    }
    assert names == expected | {"sensorplan-manifest.json"}
    manifest = json.loads((out / "sensorplan-manifest.json").read_text())
    assert set(manifest["files"]) == expected
    for name, digest in manifest["files"].items():
        assert hashlib.sha256((out / name).read_bytes()).hexdigest() == digest, name
    assert not [p for p in out.parent.iterdir() if p.name.startswith(".")], "staging directories left behind"


def test_run_prints_progress_table_and_files(small_run: tuple[Path, str]) -> None:
    out, stdout = small_run
    lines = stdout.splitlines()
    # Not a terminal: plain progress lines, the last generation included.
    assert any(
        line.startswith("generation    5/5") and "eval/s" in line and "feasible" in line and "HV" in line
        for line in lines
    )
    plans = json.loads((out / "plans.json").read_text())
    for c in plans["chosen"]:
        p = plans["plans"][c["index"]]
        row = next(line for line in lines if line.startswith(f"{c['label']}  "))
        f1, f2 = row.split()[1:3]
        assert float(f1) == pytest.approx(p["f1"], rel=1e-3)
        assert float(f2) == pytest.approx(p["f2"], rel=1e-3)
        assert row.count("(") == len(p["viewpoints"])
    assert f"files in {out}/" in stdout


def test_front_csv_and_plans_json_agree(small_run: tuple[Path, str]) -> None:
    out, _ = small_run
    plans = json.loads((out / "plans.json").read_text())
    with open(out / "front.csv", newline="") as f:
        rows = list(csv.DictReader(f))
    assert len(rows) == len(plans["plans"]) > 0
    labels = {c["index"]: c["label"] for c in plans["chosen"]}
    for row, p in zip(rows, plans["plans"], strict=True):
        assert int(row["plan"]) == p["index"]
        assert row["label"] == labels.get(p["index"], "")
        assert float(row["f1_m2"]) == p["f1"]
        assert float(row["f2_rad"]) == p["f2"]
        genes = [float(row[f"gene_{ab}_{i + 1}_deg"]) for i in range(len(p["viewpoints"])) for ab in ("alpha", "beta")]
        assert genes == p["genes"]
    assert plans["version"] == sp.__version__
    assert plans["seed"] == 1
    assert plans["scenario"]["name"] == "small"
    assert plans["scenario"]["nsga2"]["generations"] == 5
    assert "seconds" not in plans["statistics"]
    assert "seconds" in json.loads((out / "timings.json").read_text())


def test_run_is_deterministic_across_thread_counts(
    small_scenario: Path, small_run: tuple[Path, str], tmp_path: Path
) -> None:
    # small_run ran in its own process on 1 thread; here 2 and 4 threads in this process, and 4
    # threads in another process.
    out1, _ = small_run
    outs = []
    for threads in (2, 4):
        outs.append(tmp_path / f"threads{threads}")
        assert cli.main(["run", str(small_scenario), "-o", str(outs[-1]), "--threads", str(threads)]) == 0
    outs.append(tmp_path / "process4")
    subprocess.run(
        [sys.executable, "-m", "sensorplan", "run", str(small_scenario), "-o", str(outs[-1]), "--threads", "4"],
        capture_output=True,
        check=True,
    )
    for out in outs:
        for name in ("front.csv", "plans.json"):
            assert (out1 / name).read_bytes() == (out / name).read_bytes(), (out.name, name)


def test_run_refuses_a_directory_not_its_own_and_force_keeps_its_files(
    small_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "thesis.tex").write_text("the user's")
    assert cli.main(["run", str(small_scenario), "-o", str(out), "--generations", "4"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sensorplan: error: ")
    assert err.count("\n") == 1
    assert "not a sensorplan output" in err
    assert "--force" in err
    assert [p.name for p in out.iterdir()] == ["thesis.tex"]
    assert cli.main(["run", str(small_scenario), "-o", str(out), "--generations", "4", "--force"]) == 0
    assert (out / "thesis.tex").read_text() == "the user's"
    assert json.loads((out / "plans.json").read_text())["scenario"]["nsga2"]["generations"] == 4
    # Now a sensorplan output: a rerun needs no --force, and keeps the user's file still.
    assert cli.main(["run", str(small_scenario), "-o", str(out), "--generations", "5"]) == 0
    assert (out / "thesis.tex").read_text() == "the user's"
    assert json.loads((out / "plans.json").read_text())["scenario"]["nsga2"]["generations"] == 5


def test_checkpoint_and_resume_continue_the_same_run(
    small_scenario: Path, small_run: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    out = tmp_path / "resumed"
    assert cli.main(["run", str(small_scenario), "-o", str(out), "--generations", "3", "--checkpoint-every", "1"]) == 0
    assert (out / "checkpoint.bin").is_file()
    assert cli.main(["run", str(small_scenario), "-o", str(out), "--generations", "5", "--resume"]) == 0
    straight = json.loads((small_run[0] / "plans.json").read_text())
    resumed = json.loads((out / "plans.json").read_text())
    for key in ("plans", "chosen", "history", "scenario", "seed"):
        assert resumed[key] == straight[key], key
    assert (out / "checkpoint.bin").is_file(), "the checkpoint is carried into the new set"


def test_resume_without_checkpoint_is_an_error(
    small_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    assert cli.main(["run", str(small_scenario), "-o", str(tmp_path / "none"), "--resume"]) == 2
    err = capsys.readouterr().err
    assert err.startswith("sensorplan: error: ")
    assert "checkpoint.bin" in err
    assert "no checkpoint" in err


def test_plot_redraws_the_figures(
    small_run: tuple[Path, str], tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    import shutil

    out = tmp_path / "copy"
    shutil.copytree(small_run[0], out)
    for f in out.glob("*.png"):
        f.unlink()
    assert cli.main(["plot", str(out)]) == 0
    assert {p.name for p in out.glob("*.png")} == {"front.png", "networks.png", "convergence.png"}
    for name in ("front.svg", "convergence.svg"):
        assert (out / name).read_bytes() == (small_run[0] / name).read_bytes(), name
    capsys.readouterr()
    assert cli.main(["plot", str(tmp_path / "nothing")]) == 2
    assert "no plans.json" in capsys.readouterr().err


def test_validate_prints_the_resolved_scenario(small_scenario: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["validate", str(small_scenario)]) == 0
    resolved = json.loads(capsys.readouterr().out)
    default = sp.Scenario.default().to_dict()
    assert resolved["nsga2"]["population"] == 12
    assert resolved["name"] == "small"
    assert {k: v for k, v in resolved.items() if k not in ("name", "nsga2")} == {
        k: v for k, v in default.items() if k not in ("name", "nsga2")
    }


def test_robots_and_objects_list_the_bundled_data(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["robots"]) == 0
    out = capsys.readouterr().out
    for name in sp.bundled_robots():
        assert name in out
    assert "dof=6" in out
    assert cli.main(["objects"]) == 0
    out = capsys.readouterr().out
    mesh, features = sp.bundled_object("bracket")
    assert f"bracket    {mesh.num_triangles} triangles, {len(features)} features" in out
    assert "0.192 x 0.128 x 0.160 m" in out  # the bracket's documented size


@pytest.mark.parametrize("command", ["run", "plot", "validate", "robots", "objects"])
def test_every_command_has_help_with_an_example(command: str, capsys: pytest.CaptureFixture[str]) -> None:
    with pytest.raises(SystemExit) as e:
        cli.main([command, "--help"])
    assert e.value.code == 0
    out = capsys.readouterr().out
    assert "example:" in out
    assert f"sensorplan {command}" in out.split("example:")[1]


def test_python_dash_m_works() -> None:
    proc = subprocess.run([sys.executable, "-m", "sensorplan", "--help"], capture_output=True, text=True, check=False)
    assert proc.returncode == 0
    assert "sensorplan run" in proc.stdout


# -- broken scenarios ------------------------------------------------------------------------------
#: file -> (the key named in the message, a fragment of the reason)
CORPUS = {
    "syntax_error.toml": ("", "TOML syntax error"),
    "unknown_key.toml": ("nsga2.populaton", "unknown key"),
    "unknown_section.toml": ("camrea", "unknown key"),
    "section_not_table.toml": ("network", "must be a table"),
    "wrong_type.toml": ("network.cameras", "integer"),
    "population_zero.toml": ("nsga2.population", "greater than or equal to 4"),
    "cameras_one.toml": ("network.cameras", "greater than or equal to 2"),
    "min_views_exceeds_cameras.toml": ("network", "min_views (4) cannot exceed cameras (3)"),
    "radius_zero.toml": ("sphere.radius", "greater than 0"),
    "radius_negative.toml": ("sphere.radius", "greater than 0"),
    "elevation_out_of_range.toml": ("sphere.elevation", "-90 <= low < high <= 90"),
    "max_incidence_90.toml": ("network.max_incidence", "less than 90"),
    "crossover_prob_above_one.toml": ("nsga2.crossover_prob", "less than or equal to 1"),
    "unknown_motion.toml": ("objectives.motion", "'joint', 'weighted', 'time' or 'cartesian'"),
    "unknown_robot.toml": ("robot.model", "unknown bundled robot 'kuka_kr6'"),
    "missing_urdf.toml": ("robot.urdf", "file not found"),
    "missing_mesh.toml": ("object.mesh", "file not found"),
    "missing_features.toml": ("object.features", "file not found"),
    "home_wrong_length.toml": ("robot.home", "3 values for a robot with 6 joints"),
    "name_is_a_path.toml": ("name", "must be a plain name"),
    "unreachable_sphere.toml": ("", ""),
    "enclosed_object.toml": ("", ""),
    "feature_hidden.toml": ("", ""),
}


def test_corpus_is_complete() -> None:
    assert sorted(p.name for p in BROKEN.glob("*.toml")) == sorted(CORPUS)


def _error_line(capsys: pytest.CaptureFixture[str]) -> str:
    err = capsys.readouterr().err
    assert "Traceback" not in err
    lines = err.splitlines()
    assert len(lines) == 1, err
    assert lines[0].startswith("sensorplan: error: ")
    return lines[0]


@pytest.mark.parametrize("name", sorted(CORPUS))
def test_broken_scenario_gives_one_line_and_status_2(
    name: str, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    path = BROKEN / name
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out"), "--threads", "1"]) == 2
    line = _error_line(capsys)
    key, reason = CORPUS[name]
    assert f"{path}: {key}" in line
    assert reason in line
    assert not (tmp_path / "out").exists(), "a failed run leaves no output"


def test_a_scenario_without_a_feasible_plan_gives_one_line_and_status_2(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # Valid, and the pre-flight survey lets it through, but no plan of 4 puts every feature in all 4 cameras.
    path = tmp_path / "demanding.toml"
    path.write_text('name = "demanding"\n\n[network]\nmin_views = 4\n\n[nsga2]\npopulation = 4\ngenerations = 1\n')
    assert cli.main(["run", str(path), "-o", str(tmp_path / "out"), "--threads", "1"]) == 2
    line = _error_line(capsys)
    assert line.startswith(f"sensorplan: error: {path}: no plan meets data sufficiency")
    assert "check the viewing sphere, the obstacles and the features" in line
    assert not (tmp_path / "out").exists(), "a failed run leaves no output"


def test_missing_scenario_file(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    missing = tmp_path / "no_such_scenario.toml"
    assert cli.main(["run", str(missing)]) == 2
    assert _error_line(capsys) == f"sensorplan: error: {missing}: scenario file not found"
    assert cli.main(["validate", str(missing)]) == 2
    _error_line(capsys)


def test_validate_rejects_a_broken_scenario(capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["validate", str(BROKEN / "radius_zero.toml")]) == 2
    assert "sphere.radius" in _error_line(capsys)


def test_debug_shows_the_traceback() -> None:
    proc = subprocess.run(
        [sys.executable, "-m", "sensorplan", "run", str(BROKEN / "radius_zero.toml"), "--debug"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert proc.returncode != 0
    assert "Traceback" in proc.stderr
    assert "ScenarioError" in proc.stderr


def test_bad_option_values_exit_2(capsys: pytest.CaptureFixture[str]) -> None:
    for argv in (["run", "--generations", "0"], ["run", "--threads", "-1"], ["run", "--population", "x"]):
        with pytest.raises(SystemExit) as e:
            cli.main(argv)
        assert e.value.code == 2
    assert "must be > 0" in capsys.readouterr().err


# --- reliability: a run killed with SIGKILL and resumed ends as an uninterrupted run -------------------

KILLABLE = 'name = "killable"\n\n[nsga2]\npopulation = 24\ngenerations = 40\n'


def _files_without_statistics(out: Path) -> tuple[str, dict]:
    plans = json.loads((out / "plans.json").read_text())
    plans.pop("statistics", None)  # a resumed run counts its own evaluations only (README)
    return (out / "front.csv").read_text(), plans


@pytest.mark.slow
@pytest.mark.parametrize("kill_after_checkpoints", [1, 3])
def test_sigkill_then_resume_matches_an_uninterrupted_run(tmp_path: Path, kill_after_checkpoints: int) -> None:
    import os
    import signal
    import time

    scenario = tmp_path / "killable.toml"
    scenario.write_text(KILLABLE)
    run = [sys.executable, "-m", "sensorplan", "run", str(scenario), "--threads", "1", "--checkpoint-every", "2"]
    straight = tmp_path / "straight"
    subprocess.run(run + ["-o", str(straight)], capture_output=True, check=True)

    killed = tmp_path / "killed"
    proc = subprocess.Popen(run + ["-o", str(killed)], stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
    checkpoint = killed / "checkpoint.bin"
    seen, last = 0, None
    deadline = time.monotonic() + 60
    while proc.poll() is None and seen < kill_after_checkpoints and time.monotonic() < deadline:
        stamp = checkpoint.stat().st_mtime_ns if checkpoint.exists() else None
        if stamp is not None and stamp != last:
            seen, last = seen + 1, stamp
        time.sleep(0.002)
    was_running = proc.poll() is None
    if was_running:
        os.kill(proc.pid, signal.SIGKILL)
    proc.wait()
    assert was_running, "the run finished before it could be killed; make KILLABLE longer"
    assert checkpoint.is_file()
    assert not (killed / "plans.json").exists()

    resumed = subprocess.run(run + ["-o", str(killed), "--resume"], capture_output=True, text=True)
    assert resumed.returncode == 0, resumed.stderr
    assert _files_without_statistics(killed) == _files_without_statistics(straight)


def test_resume_refuses_a_checkpoint_of_another_scenario(tmp_path: Path, small_scenario: Path) -> None:
    out = tmp_path / "out"
    ok = subprocess.run(
        [sys.executable, "-m", "sensorplan", "run", str(small_scenario), "-o", str(out), "--checkpoint-every", "1"],
        capture_output=True,
        text=True,
    )
    assert ok.returncode == 0, ok.stderr
    other = tmp_path / "other.toml"
    other.write_text(small_scenario.read_text() + "\n[network]\ncameras = 3\n")
    proc = subprocess.run(
        [sys.executable, "-m", "sensorplan", "run", str(other), "-o", str(out), "--resume"],
        capture_output=True,
        text=True,
    )
    assert proc.returncode == 2
    assert proc.stderr.startswith("sensorplan: error:")
    assert "checkpoint" in proc.stderr


def test_time_limit_stops_early_says_how_to_replay_and_the_replay_is_byte_identical(
    small_scenario: Path, tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    # 10**5 generations of the small scenario take minutes: a 2 s limit stops the run.
    limited, replay = tmp_path / "limited", tmp_path / "replay"
    argv = ["run", str(small_scenario), "--threads", "1", "--generations", "100000"]
    assert cli.main([*argv, "-o", str(limited), "--time-limit", "2"]) == 0
    out = capsys.readouterr().out
    stats = json.loads((limited / "plans.json").read_text())["statistics"]
    ran = stats["generations"]
    assert stats["stopped_by"] == "time_limit"
    assert 0 < ran < 100000
    assert f"replay exactly with --generations {ran}" in out
    assert cli.main(["run", str(small_scenario), "--threads", "1", "--generations", str(ran), "-o", str(replay)]) == 0
    assert "time limit" not in capsys.readouterr().out
    assert (limited / "front.csv").read_bytes() == (replay / "front.csv").read_bytes()
    assert json.loads((replay / "plans.json").read_text())["statistics"]["stopped_by"] == "generations"


def test_time_limit_option_must_be_a_non_negative_number(capsys: pytest.CaptureFixture[str]) -> None:
    for bad in ("-1", "x", "inf"):
        with pytest.raises(SystemExit) as e:
            cli.main(["run", "--time-limit", bad])
        assert e.value.code == 2
    assert "--time-limit" in capsys.readouterr().err
