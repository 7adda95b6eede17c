"""Results on disk: the files agree with the PlanResult they came from and with independent
geometry (forward kinematics, the viewing sphere, the covariances), read back losslessly, and replace
an existing directory whole or not at all."""

from __future__ import annotations

import csv
import json
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

import sensorplan as sp
from sensorplan import outdir, results
from sensorplan.outdir import MANIFEST_FORMAT, MANIFEST_NAME, OutputError
from sensorplan.planner import PlanResult
from sensorplan.results import read_results, write_results
from sensorplan.run_data import RunData


@pytest.fixture(scope="module")
def written(small_plan: PlanResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("results") / "out"
    write_results(small_plan, out, figures=False)
    return out


def test_front_csv_holds_the_results_numbers_exactly(small_plan: PlanResult, written: Path) -> None:
    with open(written / "front.csv", newline="") as f:
        rows = list(csv.reader(f))
    n = small_plan.scenario.network.cameras
    assert rows[0][:4] == ["plan", "label", "f1_m2", "f2_rad"]
    assert len(rows[0]) == 4 + 2 * n
    body = np.array([[float(v) for v in r[2:]] for r in rows[1:]])
    np.testing.assert_array_equal(body[:, :2], small_plan.F)
    np.testing.assert_array_equal(body[:, 2:], small_plan.X)
    assert [r[1] for r in rows[1:] if r[1]] == list("ABCDEF"[: len(small_plan.pick())])


def test_plans_json_holds_the_result(small_plan: PlanResult, written: Path) -> None:
    d = json.loads((written / "plans.json").read_text())
    assert len(d["plans"]) == len(small_plan)
    for a, p in enumerate(d["plans"]):
        assert [p["f1"], p["f2"]] == small_plan.F[a].tolist()
        np.testing.assert_array_equal([[v["alpha"], v["beta"]] for v in p["viewpoints"]], small_plan.viewpoints[a])
        np.testing.assert_array_equal([v["joints"] for v in p["viewpoints"]], small_plan.joints[a])
        np.testing.assert_array_equal([v["camera_pose"] for v in p["viewpoints"]], small_plan.camera_poses[a])
        np.testing.assert_array_equal(p["view_counts"], small_plan.view_counts[a])
        np.testing.assert_array_equal(p["covariances"], small_plan.covariances[a])
    assert [c["index"] for c in d["chosen"]] == small_plan.pick()
    assert d["history"] == small_plan.history
    assert d["units"]["f2"] == "rad"
    assert d["units"]["f1"] == "m^2"


def test_recorded_plans_agree_with_independent_geometry(small_plan: PlanResult, written: Path) -> None:
    """Each camera pose is the robot's forward kinematics at the recorded joints, on the viewing sphere,
    looking at its centre; every feature is seen by min_views cameras; f1 is the largest covariance
    diagonal element over the features (Eq. 3)."""
    d = json.loads((written / "plans.json").read_text())
    robot = sp.Robot.bundled("puma560")
    ctx = small_plan.context
    for p in d["plans"]:
        for v in p["viewpoints"]:
            pose = np.asarray(v["camera_pose"])
            np.testing.assert_allclose(ctx.base_pose @ robot.fk(v["joints"]), pose, atol=1e-6)
            offset = pose[:3, 3] - ctx.sphere_center
            assert np.linalg.norm(offset) == pytest.approx(d["scenario"]["sphere"]["radius"], abs=1e-6)
            np.testing.assert_allclose(pose[:3, 2], -offset / np.linalg.norm(offset), atol=1e-6)
        assert min(p["view_counts"]) >= d["scenario"]["network"]["min_views"]
        cov = np.asarray(p["covariances"])
        assert p["f1"] == pytest.approx(np.diagonal(cov, axis1=1, axis2=2).max(), rel=1e-12)


def test_read_results_round_trips(small_plan: PlanResult, written: Path) -> None:
    data = read_results(written)
    for key in ("F", "X", "viewpoints", "repaired", "joints", "camera_poses", "order", "view_counts", "covariances"):
        np.testing.assert_array_equal(getattr(data, key), getattr(small_plan, key), err_msg=key)
    assert data.chosen == small_plan.pick()
    assert data.seed == 1
    assert data.version == sp.__version__
    # Written again from what was read, the files are the same bytes.
    again = written.parent / "again"
    write_results(data, again, figures=False)
    for name in ("front.csv", "plans.json"):
        assert (again / name).read_bytes() == (written / name).read_bytes()


def test_geometry_rebuilt_from_disk_matches_the_run(small_plan: PlanResult, written: Path) -> None:
    fresh = RunData.from_result(small_plan).geometry
    rebuilt = read_results(written).ensure_geometry()
    assert fresh is not None
    for key in ("mesh_vertices", "mesh_faces", "feature_points", "sphere_center", "link_frames", "visible"):
        np.testing.assert_array_equal(getattr(rebuilt, key), getattr(fresh, key), err_msg=key)
    # Each chosen camera sees as many features as the plan's view counts add up to.
    np.testing.assert_array_equal(fresh.visible.sum(axis=1), small_plan.view_counts)


def test_failed_write_leaves_the_old_set(
    small_plan: PlanResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    write_results(small_plan, out, figures=False)
    (out / "notes.txt").write_text("mine")
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("disk full")

    monkeypatch.setattr("sensorplan.render.render_outputs", broken)  # the figures and the report
    with pytest.raises(RuntimeError, match="disk full"):
        write_results(small_plan, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert [p.name for p in tmp_path.iterdir()] == ["out"], "no staging directory left behind"


def test_write_removes_what_a_killed_write_left(small_plan: PlanResult, tmp_path: Path) -> None:
    # A write killed half way leaves its staging directory, or the old set parked, beside OUTDIR: each
    # with a manifest saying what in it is sensorplan's. A file of the user's found there goes back.
    out = tmp_path / "out"
    write_results(small_plan, out, figures=False)
    left = [tmp_path / ".out.new-abc123", tmp_path / ".out.old-def456"]
    others = [tmp_path / ".outer.new-x", tmp_path / "out.new-y"]  # another directory's, and not a stage
    for d in (*left, *others):
        d.mkdir()
        (d / "plans.json").write_text("{")
        (d / MANIFEST_NAME).write_text(
            json.dumps({"format": MANIFEST_FORMAT, "kind": "run", "files": {"plans.json": ""}})
        )
    (left[1] / "notes.txt").write_text("the user's, parked with the old set")
    write_results(small_plan, out, figures=False)
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(["out", *(d.name for d in others)])
    assert (out / "notes.txt").read_text() == "the user's, parked with the old set"
    assert read_results(out).seed == 1


def test_write_with_force_keeps_other_files_and_the_checkpoint(small_plan: PlanResult, tmp_path: Path) -> None:
    out = tmp_path / "out"
    out.mkdir()
    (out / "stale.txt").write_text("old")
    (out / "front.csv").write_text("the user's own front.csv: --force replaces it")
    (out / results.CHECKPOINT_NAME).write_bytes(b"state")
    with pytest.raises(OutputError, match="--force"):
        write_results(small_plan, out, figures=False)
    assert (out / "front.csv").read_text().startswith("the user's")
    write_results(small_plan, out, figures=False, force=True)
    assert sorted(p.name for p in out.iterdir()) == sorted(
        ["checkpoint.bin", "front.csv", "plans.json", "timings.json", "stale.txt", MANIFEST_NAME]
    )
    assert (out / "stale.txt").read_text() == "old"
    assert (out / results.CHECKPOINT_NAME).read_bytes() == b"state"
    assert [p.name for p in tmp_path.iterdir()] == ["out"]


def test_exchange_swaps_two_directories(tmp_path: Path) -> None:
    a, b = tmp_path / "a", tmp_path / "b"
    a.mkdir()
    b.mkdir()
    (a / "x").write_text("a")
    (b / "x").write_text("b")
    assert outdir._exchange(a, b)
    assert (a / "x").read_text() == "b"
    assert (b / "x").read_text() == "a"


def test_read_results_refuses_other_files(tmp_path: Path) -> None:
    with pytest.raises(FileNotFoundError, match=r"no plans\.json"):
        read_results(tmp_path)
    (tmp_path / "plans.json").write_text("{")
    with pytest.raises(ValueError, match=f"no {MANIFEST_NAME}"):
        read_results(tmp_path)
    outdir.write_manifest(tmp_path, "run", ["plans.json"])
    with pytest.raises(ValueError, match="not valid JSON"):
        read_results(tmp_path)
    (tmp_path / "plans.json").write_text('{"format": "other"}')
    with pytest.raises(ValueError, match=r"plans\.json: corrupted"):
        read_results(tmp_path)
    outdir.write_manifest(tmp_path, "run", ["plans.json"])
    with pytest.raises(ValueError, match="not a sensorplan plans file"):
        read_results(tmp_path)


def test_json_keeps_number_lists_on_one_line() -> None:
    text = results.dumps({"a": [[1.0, 2.5], [3, -4e-05]], "b": "x"})
    assert json.loads(text) == {"a": [[1.0, 2.5], [3, -4e-05]], "b": "x"}
    assert "[1.0, 2.5]" in text
    assert "[3, -4e-05]" in text


def _old_dumps(obj: object) -> str:
    """results.dumps as it was (json's indenting encoder, then the number lists joined by a regex)."""
    import re

    text = json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=False)
    return re.sub(r"\[\s+([^\[\]{}\"]*?)\s+\]", lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text) + "\n"


_LEAVES = (
    st.none()
    | st.booleans()
    | st.integers(-(10**20), 10**20)
    | st.floats(allow_nan=False, allow_infinity=False)
    | st.text(st.characters(blacklist_characters="[]", blacklist_categories=("Cs",)), max_size=8)
)
_TREES = st.recursive(
    _LEAVES,
    lambda children: (
        st.lists(children, max_size=5)
        | st.dictionaries(st.text(st.characters(blacklist_categories=("Cs",)), max_size=6), children, max_size=5)
    ),
    max_leaves=40,
)


@settings(max_examples=300, deadline=None)
@given(_TREES)
def test_json_text_is_that_of_jsons_indenting_encoder(obj: object) -> None:
    """dumps (json's C encoder for the leaves and the number lists) gives, character for character,
    the text of json's indenting encoder with the number lists joined, as dumps wrote it before."""
    assert results.dumps(obj) == _old_dumps(obj)


def test_json_text_of_a_run_and_its_odd_cases(small_plan: PlanResult) -> None:
    obj = RunData.from_result(small_plan).to_json()
    assert results.dumps(obj) == _old_dumps(obj)
    assert results.dumps({1: [1, 2], "a": ()}) == _old_dumps({1: [1, 2], "a": ()})  # keys json converts
    assert results.dumps({"s": "a[ 1 ]"}) == '{\n  "s": "a[ 1 ]"\n}\n'  # a string left as it is
    with pytest.raises(ValueError, match="Out of range float"):
        results.dumps({"a": [1.0, float("nan")]})
    with pytest.raises(TypeError, match="not JSON serializable"):
        results.dumps({"a": [np.int64(1)]})
