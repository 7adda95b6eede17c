"""The interactive report: its numbers against independent computations, and the page in a real browser.

The browser tests drive Debian's chromium through Playwright (pointed at the system browser: no
download; the ``browser`` fixture of conftest.py). Where chromium or playwright is not installed they
are skipped, and fail when ``CI`` is set (scripts/setup.sh --dev installs both)."""

from __future__ import annotations

import base64
import json
import re
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sensorplan as sp
from sensorplan import cli, report
from sensorplan.report import STEPS, motion_configurations, payload, quantised, write_report
from sensorplan.results import read_results, write_results
from sensorplan.robot_shapes import box_mesh, cylinder_mesh, link_shapes, sphere_mesh
from sensorplan.run_data import FIGURE_OUTPUTS, REPORT, RunData


@pytest.fixture(scope="module")
def run_dir(small_plan: sp.PlanResult, tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small plan written as `sensorplan run` writes it (figures and report)."""
    outdir = tmp_path_factory.mktemp("report") / "run"
    write_results(small_plan, outdir)
    return outdir


# -- numbers ----------------------------------------------------------------------------------------
def test_a_run_writes_the_report_beside_the_figures(run_dir: Path) -> None:
    for name in FIGURE_OUTPUTS:
        assert (run_dir / name).is_file(), name
    text = (run_dir / REPORT).read_text()
    assert text.startswith("<!DOCTYPE html>")
    # plotly's JavaScript is inline: no <script src=...>, no link to any stylesheet
    assert not re.search(r"<script[^>]+src=", text)
    assert "<link" not in text
    assert "plotly.js v" in text or "Plotly" in text


def test_the_page_data_is_json_with_null_for_nan_and_infinities() -> None:
    """The page's data: json's own text where every number is finite, NaN and infinities as null
    (the walk that replaces them only where json finds one)."""

    def data_of(obj: Any) -> str:
        text = report.page("t", "", obj, "report_run.js")
        found = re.search(r"<script>window\.SENSORPLAN = (.*?);</script>", text, re.S)
        assert found is not None
        return found.group(1)

    plain = {"a": [1.0, 2, (3.5, -0.0)], "b": {"c": "</script>"}}
    assert json.loads(data_of(plain)) == {"a": [1.0, 2, [3.5, -0.0]], "b": {"c": "</script>"}}
    assert "<\\/script>" in data_of(plain)
    odd = {"a": [1.0, float("nan"), np.float64("inf")], "b": ({"c": -np.inf},), "d": "NaN"}
    assert json.loads(data_of(odd)) == {"a": [1.0, None, None], "b": [{"c": None}], "d": "NaN"}


def test_quantised_numbers_decode_within_their_step() -> None:
    rng = np.random.default_rng(3)
    a = rng.normal(size=(7, 12)) * 2.5
    q = quantised(a)
    back = np.frombuffer(base64.b64decode(q["data"]), dtype="<i2").reshape(q["shape"]) * q["scale"]
    assert np.max(np.abs(back - a)) <= q["scale"] / 2 + 1e-12
    assert q["scale"] == pytest.approx(np.max(np.abs(a)) / 32767)


def test_the_motion_starts_home_and_passes_every_view_in_order() -> None:
    home = np.zeros(3)
    views = np.array([[1.0, 2.0, 3.0], [-1.0, 0.0, 1.0]])
    q = motion_configurations(home, views, steps=4)
    assert q.shape == (2 * 4 + 1, 3)
    np.testing.assert_array_equal(q[0], home)
    np.testing.assert_allclose(q[4], views[0])
    np.testing.assert_allclose(q[8], views[1])
    np.testing.assert_allclose(q[2], views[0] / 2)  # half-way, in joint space
    np.testing.assert_allclose(q[6], (views[0] + views[1]) / 2)


@pytest.mark.parametrize(
    ("shape", "volume"),
    [
        (box_mesh(np.array([0.2, 0.3, 0.5])), 0.2 * 0.3 * 0.5),
        (cylinder_mesh(0.1, 0.4), 0.5 * 16 * 0.1**2 * np.sin(2 * np.pi / 16) * 0.4),  # the 16-gon prism
    ],
)
def test_the_shapes_are_closed_and_of_their_volume(shape: Any, volume: float) -> None:
    V, T = shape
    # divergence theorem: sum of signed tetrahedra from the origin; positive when the faces point out
    signed = np.einsum("ij,ij->i", V[T[:, 0]], np.cross(V[T[:, 1]], V[T[:, 2]])).sum() / 6
    assert signed == pytest.approx(volume, rel=1e-9)
    edges = np.sort(np.vstack([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]]), axis=1)
    _, counts = np.unique(edges, axis=0, return_counts=True)
    assert np.all(counts == 2)  # every edge shared by two faces: closed


def test_the_sphere_shape_has_its_radius() -> None:
    V, T = sphere_mesh(0.3)
    np.testing.assert_allclose(np.linalg.norm(V, axis=1), 0.3)
    signed = np.einsum("ij,ij->i", V[T[:, 0]], np.cross(V[T[:, 1]], V[T[:, 2]])).sum() / 6
    assert 0.8 * 4 / 3 * np.pi * 0.3**3 < signed < 4 / 3 * np.pi * 0.3**3


def test_the_arm_shapes_are_the_urdf_collision_shapes() -> None:
    robot = sp.Robot.bundled("puma560")
    shapes = link_shapes(robot.collision_meshes())
    assert shapes is not None
    assert shapes.source == "collision"
    # one <collision> per shape: as many as the core counts
    assert robot.urdf_path is not None
    text = robot.urdf_path.read_text()
    assert text.count("<collision>") == robot.native.n_collision_shapes
    # base_link's cylinder (radius 0.12, length 0.58, origin z 0.29) spans z in [0, 0.58]
    base = shapes.vertices[shapes.link == 0]
    assert base[:, 2].min() == pytest.approx(0.0)
    assert base[:, 2].max() == pytest.approx(0.58)
    assert np.max(np.hypot(base[:, 0], base[:, 1])) == pytest.approx(0.12)


def test_a_dh_robot_has_no_shapes() -> None:
    assert link_shapes([]) is None


def test_the_payload_holds_the_plans_of_the_run(run_dir: Path) -> None:
    data = read_results(run_dir)
    p = payload(data)
    assert len(p["plans"]) == len(data.F)
    # the frustum's apex is the camera centre, in visiting order
    for i, plan in enumerate(p["plans"]):
        centres = np.array(plan["frustums"])[:, 0]
        np.testing.assert_allclose(centres, data.camera_poses[i, data.order[i], :3, 3], atol=1e-5)
    # uncertainty: log10 of the largest covariance diagonal, computed here from plans.json
    plans = json.loads((run_dir / "plans.json").read_text())["plans"]
    for i, plan in enumerate(plans):
        expected = [np.log10(max(c[0][0], c[1][1], c[2][2])) for c in plan["covariances"]]
        np.testing.assert_allclose(p["uncertainty"][i], expected, atol=1e-4)


def test_the_arm_frames_are_fk_at_home_and_at_each_view(run_dir: Path) -> None:
    data = read_results(run_dir)
    geo = data.ensure_geometry()
    q = payload(data)["motion_frames"]
    frames = np.frombuffer(base64.b64decode(q["data"]), dtype="<i2").reshape(q["shape"]) * q["scale"]
    n = data.joints.shape[1]
    assert frames.shape[1] == n * STEPS + 1
    robot = sp.Robot.bundled("puma560")
    home = np.array(data.scenario["robot"]["home"])
    tip = len(robot.link_names) - 1
    for i in range(len(data.F)):
        np.testing.assert_allclose(frames[i, 0, tip, 9:], (geo.robot_base @ robot.fk(home))[:3, 3], atol=1e-3)
        for s, b in enumerate(data.order[i]):
            # the camera at view s of the motion is where plans.json puts camera b
            np.testing.assert_allclose(frames[i, (s + 1) * STEPS, tip, 9:], data.camera_poses[i, b, :3, 3], atol=1e-3)
            np.testing.assert_allclose(
                frames[i, (s + 1) * STEPS, tip, :9].reshape(3, 3), data.camera_poses[i, b, :3, :3], atol=1e-3
            )


def test_sensorplan_report_writes_the_page_again(run_dir: Path, capsys: pytest.CaptureFixture[str]) -> None:
    (run_dir / REPORT).unlink()
    assert cli.main(["report", str(run_dir)]) == 0
    assert (run_dir / REPORT).is_file()
    assert "report.html" in capsys.readouterr().out


def test_sensorplan_report_of_a_missing_run_exits_2(tmp_path: Path, capsys: pytest.CaptureFixture[str]) -> None:
    assert cli.main(["report", str(tmp_path)]) == 2
    assert "plans.json" in capsys.readouterr().err


def test_the_figures_are_the_same_drawn_concurrently_or_not(run_dir: Path, tmp_path: Path) -> None:
    from sensorplan.render import render_outputs

    data = read_results(run_dir)
    render_outputs(data, tmp_path, workers=1)
    for name in FIGURE_OUTPUTS:
        if name.endswith(".png") or name.endswith(".svg"):
            assert (tmp_path / name).read_bytes() == (run_dir / name).read_bytes(), name


# -- the page in a real browser -------------------------------------------------------------------
class Page:
    """A report opened in headless chromium; every request but file:// is aborted and recorded."""

    def __init__(self, page: Any) -> None:
        self.page = page
        self.errors: list[str] = []
        self.requests: list[str] = []
        page.on("pageerror", lambda e: self.errors.append(str(e)))
        page.on("console", lambda m: self.errors.append(m.text) if m.type == "error" else None)
        page.route("**/*", self._route)

    def _route(self, route: Any) -> None:
        url = route.request.url
        self.requests.append(url)
        if url.startswith("file://"):
            route.continue_()
        else:
            route.abort()

    def open(self, path: Path) -> None:
        self.page.goto(path.as_uri())
        self.page.wait_for_function("window.sensorplan && window.sensorplan.ready === true", timeout=120_000)

    def js(self, script: str, arg: Any = None) -> Any:
        return self.page.evaluate(script, arg)


@pytest.fixture
def page(browser: Any) -> Iterator[Page]:
    context = browser.new_context(viewport={"width": 1500, "height": 1200})
    yield Page(context.new_page())
    context.close()


def _trace(page: Page, div: str, name: str) -> Any:
    return page.js(
        "([div, name]) => { const t = document.getElementById(div).data.find((t) => t.name === name);"
        " return t ? {x: Array.from(t.x), y: Array.from(t.y), z: t.z ? Array.from(t.z) : null} : null; }",
        [div, name],
    )


def test_the_page_loads_with_no_error_and_no_request(page: Page, run_dir: Path) -> None:
    page.open(run_dir / REPORT)
    assert page.errors == []
    assert page.requests, "the route saw no request at all: it is not watching"
    assert [u for u in page.requests if not u.startswith("file://")] == []
    assert page.js("typeof Plotly") == "object"


def test_the_front_has_one_point_per_plan(page: Page, run_dir: Path) -> None:
    page.open(run_dir / REPORT)
    plans = json.loads((run_dir / "plans.json").read_text())["plans"]
    front = page.js("document.getElementById('front').data[0]")
    assert len(front["x"]) == len(plans)
    np.testing.assert_allclose(front["x"], [p["f1"] for p in plans])
    np.testing.assert_allclose(front["y"], [p["f2"] for p in plans])
    labels = page.js("document.getElementById('front').data[1].text")
    assert labels == [c["label"] for c in json.loads((run_dir / "plans.json").read_text())["chosen"]]


def test_clicking_plan_a_shows_its_cameras(page: Page, run_dir: Path) -> None:
    page.open(run_dir / REPORT)
    d = json.loads((run_dir / "plans.json").read_text())
    a = d["chosen"][0]["index"]
    plan = d["plans"][a]
    expected = np.array([plan["viewpoints"][b]["camera_pose"] for b in plan["order"]])[:, :3, 3]
    before = _trace(page, "cell", "cameras")
    assert page.js("window.sensorplan.plan") != a
    assert not np.allclose(np.c_[before["x"], before["y"], before["z"]], expected, atol=1e-4)
    # a real click on plan A's marker, at the pixel plotly puts it
    x, y = page.js(
        """(f) => { const gd = document.getElementById('front'), L = gd._fullLayout, r = gd.getBoundingClientRect();
           return [r.left + L.xaxis._offset + L.xaxis.l2p(Math.log10(f[0])),
                   r.top + L.yaxis._offset + L.yaxis.l2p(f[1])]; }""",
        [plan["f1"], plan["f2"]],
    )
    page.page.mouse.move(x, y)
    page.page.mouse.click(x, y)
    page.page.wait_for_function(f"window.sensorplan.plan === {a}", timeout=10_000)
    after = _trace(page, "cell", "cameras")
    np.testing.assert_allclose(np.c_[after["x"], after["y"], after["z"]], expected, atol=1e-4)
    assert page.errors == []


def test_the_slider_moves_the_arm_to_each_view(page: Page, run_dir: Path) -> None:
    page.open(run_dir / REPORT)
    d = json.loads((run_dir / "plans.json").read_text())
    i = page.js("window.sensorplan.plan")
    plan = d["plans"][i]
    home = _trace(page, "cell", "arm")
    slider = page.page.locator("#slider")
    assert int(slider.get_attribute("max")) == len(plan["order"]) * STEPS
    tip = len(sp.Robot.bundled("puma560").link_names) - 1
    for s, b in enumerate(plan["order"]):
        slider.fill(str((s + 1) * STEPS))  # sets the value and fires input
        assert page.js("window.sensorplan.frame") == (s + 1) * STEPS
        T = np.array(page.js(f"window.sensorplan.linkFrame({(s + 1) * STEPS}, {tip})"))
        np.testing.assert_allclose(T, plan["viewpoints"][b]["camera_pose"], atol=1e-3)
    moved = _trace(page, "cell", "arm")
    assert len(moved["x"]) == len(home["x"])
    assert np.max(np.abs(np.array(moved["x"]) - home["x"])) > 0.01
    assert page.js("document.getElementById('step').textContent").startswith("at view")


def test_a_screenshot_is_not_blank(page: Page, run_dir: Path, tmp_path: Path) -> None:
    page.open(run_dir / REPORT)
    page.page.wait_for_timeout(500)
    shot = page.page.locator("#cell").screenshot()
    from io import BytesIO

    from matplotlib.image import imread

    pixels = imread(BytesIO(shot), format="png")[..., :3]
    assert pixels.shape[0] > 300
    assert pixels.shape[1] > 300
    # many colours, and not all near white: the cell, the arm and the cameras are drawn
    colours = np.unique((pixels * 255).astype(np.uint8).reshape(-1, 3), axis=0)
    assert len(colours) > 200
    assert np.mean(pixels.mean(axis=2) < 0.85) > 0.05


def test_the_sweep_report_links_each_run(page: Page, tmp_path: Path) -> None:
    from sensorplan.sweep import Sweep, run_sweep

    (tmp_path / "base.toml").write_text('name = "small"\n\n[nsga2]\npopulation = 12\ngenerations = 5\n')
    path = tmp_path / "sweep.toml"
    path.write_text('name = "tiny"\nbase = "base.toml"\n\n[axes]\n"nsga2.seed" = [1, 2]\n')
    result = run_sweep(Sweep.load(path), tmp_path / "out", workers=1, threads=1)
    report = tmp_path / "out" / REPORT
    assert result.files[REPORT] == report
    page.open(report)
    assert page.errors == []
    assert [u for u in page.requests if not u.startswith("file://")] == []
    links = page.js("Array.from(document.querySelectorAll('#runs a')).map((a) => a.getAttribute('href'))")
    assert sorted(links) == sorted(f"runs/{name}/{REPORT}" for name in result.done)
    for link in links:
        assert (tmp_path / "out" / link).is_file()
    # one line per setting and percentile; the setting's runs as points
    names = page.js("document.getElementById('fronts').data.map((t) => t.name)")
    assert sorted(n for n in names if n in result.done) == sorted(result.done)
    # `sensorplan report` on the sweep's OUTDIR writes its page again
    report.unlink()
    assert cli.main(["report", str(tmp_path / "out")]) == 0
    assert report.is_file()


def test_write_report_from_run_data_alone(small_plan: sp.PlanResult, tmp_path: Path) -> None:
    data = RunData.from_result(small_plan)
    path = write_report(data, tmp_path)
    assert path.stat().st_size > 1_000_000  # plotly inline


def test_a_task_failing_in_a_worker_fails_the_write_and_keeps_the_old_set(
    small_plan: sp.PlanResult, tmp_path: Path, monkeypatch: pytest.MonkeyPatch
) -> None:
    out = tmp_path / "out"
    write_results(small_plan, out, figures=False)
    before = {p.name: p.read_bytes() for p in out.iterdir()}

    def broken(*args: object, **kwargs: object) -> None:
        raise RuntimeError("disk full in a worker")

    # the forked workers inherit the patched module: the report task raises there, not here
    monkeypatch.setattr("sensorplan.report.write_report", broken)
    with pytest.raises(RuntimeError, match="disk full in a worker"):
        write_results(small_plan, out)
    assert {p.name: p.read_bytes() for p in out.iterdir()} == before
    assert not [p for p in tmp_path.iterdir() if p.name.startswith(".")], "staging left behind"


def test_the_table_and_an_obstacle_are_boxes_where_the_scenario_puts_them(run_dir: Path) -> None:
    import dataclasses

    from sensorplan.transforms import rpy_rotation

    data = read_results(run_dir)
    geo = data.ensure_geometry()
    obstacle = {"center": [0.5, -0.2, 0.6], "size": [0.1, 0.2, 0.3], "rpy": [0.0, 0.0, 0.5]}
    data.geometry = dataclasses.replace(geo, obstacles=[obstacle])
    boxes = payload(data)["scene"]["boxes"]
    assert boxes is not None
    V = np.array(boxes["vertices"]).T
    assert boxes["obstacle"] == [0] * 12 + [1] * 12
    t = geo.table
    assert t is not None
    # the table's top at its height, its footprint its size about its centre
    assert V[:8, 2].max() == pytest.approx(t["height"])
    np.testing.assert_allclose(np.ptp(V[:8, :2], axis=0), t["size"], atol=1e-5)
    # the obstacle's corners: centre + R (±size/2), computed here
    R = rpy_rotation(obstacle["rpy"])
    corners = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)]) * np.array(obstacle["size"]) / 2
    np.testing.assert_allclose(V[8:], corners @ R.T + obstacle["center"], atol=1e-5)


@pytest.mark.parametrize("workers", [1, 2, 3, 5, 9])
def test_every_task_is_drawn_once_whatever_the_workers(workers: int) -> None:
    from sensorplan.render import TASKS, groups

    shares = groups(workers)
    assert len(shares) == min(workers, len(TASKS))
    assert sorted(t for share in shares for t in share) == sorted(t for t, _ in TASKS)
    assert shares[0][0] == TASKS[0][0]  # the longest is drawn here, in the process that forks the others
