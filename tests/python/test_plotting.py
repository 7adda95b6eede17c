"""The figures: valid PNG and SVG files of the documented size, axes with units, the chosen plans
labelled, and camera frustums that are the pinhole model's image corners."""

from __future__ import annotations

import struct
import xml.etree.ElementTree as ET
from pathlib import Path

import numpy as np
import pytest

import sensorplan as sp
from sensorplan import plotting
from sensorplan.run_data import FIGURES, RunData


@pytest.fixture(scope="module")
def data(small_plan: sp.PlanResult) -> RunData:
    return RunData.from_result(small_plan)


@pytest.fixture(scope="module")
def rendered(data: RunData, tmp_path_factory: pytest.TempPathFactory) -> Path:
    out = tmp_path_factory.mktemp("figures")
    plotting.render_all(data, out)
    return out


def _png_size(path: Path) -> tuple[int, int]:
    raw = path.read_bytes()
    assert raw[:8] == b"\x89PNG\r\n\x1a\n"
    assert raw[12:16] == b"IHDR"
    assert raw[-8:-4] == b"IEND"
    width, height = struct.unpack(">II", raw[16:24])
    return width, height


@pytest.mark.parametrize("name", FIGURES)
def test_png_and_svg_are_valid_and_of_the_expected_size(rendered: Path, name: str) -> None:
    w_in, h_in = plotting.SIZES[name]
    assert _png_size(rendered / f"{name}.png") == (round(w_in * 100), round(h_in * 100))
    root = ET.parse(rendered / f"{name}.svg").getroot()
    assert root.tag == "{http://www.w3.org/2000/svg}svg"
    # SVG sizes are in points, 72 to the inch.
    assert float(root.attrib["width"].removesuffix("pt")) == pytest.approx(w_in * 72)
    assert float(root.attrib["height"].removesuffix("pt")) == pytest.approx(h_in * 72)


def test_svgs_are_reproducible(data: RunData, rendered: Path, tmp_path: Path) -> None:
    plotting.render_all(data, tmp_path)
    for name in FIGURES:
        assert (tmp_path / f"{name}.svg").read_bytes() == (rendered / f"{name}.svg").read_bytes(), name


def test_front_has_units_log_f1_and_labels(data: RunData) -> None:
    fig = plotting.plot_front(data)
    ax = fig.axes[0]
    assert ax.get_xscale() == "log"
    assert "[m²]" in ax.get_xlabel()
    assert "log scale" in ax.get_xlabel()
    assert "[rad]" in ax.get_ylabel()
    labels = {t.get_text(): t.xy for t in ax.texts}
    assert sorted(labels) == list("ABCDEF"[: len(data.chosen)])
    for a, i in enumerate(data.chosen):
        assert labels["ABCDEF"[a]] == pytest.approx(tuple(data.F[i]))


def test_front_axis_unit_follows_the_motion_metric(data: RunData) -> None:
    for motion, unit in (("time", "[s]"), ("cartesian", "[m]")):
        scenario = {**data.scenario, "objectives": {**data.scenario["objectives"], "motion": motion}}
        other = RunData(**{**data.__dict__, "scenario": scenario})
        assert unit in plotting.plot_front(other).axes[0].get_ylabel()


def test_networks_has_one_panel_per_chosen_plan_with_the_robot(data: RunData) -> None:
    fig = plotting.plot_networks(data)
    assert len(fig.axes) == len(data.chosen)
    geo = data.ensure_geometry()
    for a, (ax, i) in enumerate(zip(fig.axes, data.chosen, strict=True)):
        assert ax.get_title().startswith("ABCDEF"[a] + ":")
        # the arm from its collision geometry, posed by FK at every view: the first view solid
        assert geo.robot_meshes
        arms = {c.get_gid(): c for c in ax.collections if str(c.get_gid()).startswith("robot:")}
        order = [int(b) for b in data.order[i]]
        assert set(arms) == {f"robot:{b}:{'solid' if b == order[0] else 'faint'}" for b in order}
        assert arms[f"robot:{order[0]}:solid"].get_facecolor()[0][3] == 1.0
        assert all(c.get_facecolor()[0][3] < 0.5 for gid, c in arms.items() if gid.endswith("faint"))


def test_frustum_corners_project_to_the_image_corners() -> None:
    K = {"fx": 800.0, "fy": 700.0, "cx": 320.0, "cy": 240.0, "width": 640, "height": 480}
    pose = sp.look_at_pose(30.0, 40.0, [0.6, 0.0, 0.4], 0.45)
    P = plotting.camera_frustum(pose, K, 0.1)
    np.testing.assert_allclose(P[0], pose[:3, 3])
    R, t = pose[:3, :3], pose[:3, 3]
    for corner, (u, v) in zip(P[1:], ((0, 0), (640, 0), (640, 480), (0, 480)), strict=True):
        c = R.T @ (corner - t)  # in the camera frame
        assert c[2] == pytest.approx(0.1)
        assert 800 * c[0] / c[2] + 320 == pytest.approx(u)
        assert 700 * c[1] / c[2] + 240 == pytest.approx(v)


def test_convergence_plots_the_history(data: RunData) -> None:
    fig = plotting.plot_convergence(data)
    hv, feasible = (ax.get_lines()[0] for ax in fig.axes)
    np.testing.assert_array_equal(hv.get_ydata(), [h["hypervolume"] for h in data.history])
    np.testing.assert_array_equal(feasible.get_ydata(), [h["feasible_fraction"] for h in data.history])


def test_a_faint_view_drawn_by_its_front_faces_looks_as_all_its_faces(data: RunData) -> None:
    """A faint view of the arm keeps only the faces turned to the viewer, each as opaque as a front
    and a back face together: rendered against the same view drawn with every face at 0.07, the
    picture is the same to the 8-bit rounding."""
    import io

    from matplotlib.image import imread
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    geo = data.ensure_geometry()
    fig = plotting.plot_networks(data)
    ax, i = fig.axes[0], data.chosen[0]
    faint = next(c for c in ax.collections if str(c.get_gid()).endswith(":faint"))
    b = int(str(faint.get_gid()).split(":")[1])
    for artist in [*ax.collections, *ax.texts, *ax.lines]:
        if artist is not faint:
            artist.remove()
    every = np.concatenate(
        [(V @ T[:3, :3].T + T[:3, 3])[F] for link, V, F in geo.robot_meshes for T in (geo.link_frames[i, b, link],)]
    )
    colours = faint.get_facecolor()  # one a face, before drawing
    assert len(colours) < 0.6 * len(every)  # about half the faces
    assert colours[0][3] == pytest.approx(1 - (1 - 0.07) ** 2)

    def png() -> np.ndarray:
        buf = io.BytesIO()
        fig.savefig(buf, format="png", dpi=50)
        buf.seek(0)
        return np.asarray(imread(buf))[..., :3] * 255.0

    now = png()
    faint.remove()
    blank = png()
    ax.add_collection3d(Poly3DCollection(every, facecolors=(0.3, 0.35, 0.5, 0.07), edgecolors="none"))
    before = png()
    assert (np.abs(before - blank) > 8).sum() > 500  # the arm is there to compare
    diff = np.abs(now - before)
    assert diff.max() <= 16
    assert (diff > 2).mean() < 0.01


def _number(label: str) -> float:
    """A log axis label written as text (10⁻⁸, 2 times 10⁻⁸, minus 10³) read back as a number."""
    digits = str.maketrans("⁻⁰¹²³⁴⁵⁶⁷⁸⁹", "-0123456789")
    sign = -1.0 if label.startswith("\N{MINUS SIGN}") else 1.0
    coefficient, _, power = label.lstrip("\N{MINUS SIGN}").rpartition("10")
    return sign * float(coefficient.rstrip("\N{MULTIPLICATION SIGN}") or 1) * 10.0 ** int(power.translate(digits))


_TIMES = "\N{MULTIPLICATION SIGN}"


@pytest.mark.parametrize(
    ("x", "label"),
    [
        (1e-8, "10⁻⁸"),
        (1.0, "10⁰"),
        (1e3, "10³"),
        (2e-8, f"2{_TIMES}10⁻⁸"),
        (5e12, f"5{_TIMES}10¹²"),
        (3.1, f"3.1{_TIMES}10⁰"),
    ],
)
def test_log_labels_are_text_for_their_values(x: float, label: str) -> None:
    from matplotlib.figure import Figure

    ax = Figure().add_subplot()
    ax.set_xscale("log")
    plotting.plain_log_labels(ax.xaxis)
    assert ax.xaxis.get_minor_formatter()(x) == label
    assert _number(label) == pytest.approx(x, rel=1e-12)
    assert ax.xaxis.get_minor_formatter()(-x) == "\N{MINUS SIGN}" + label  # a symlog axis's negatives


@pytest.mark.parametrize("span", [(1.3e-8, 1.6e-5), (2.1e-7, 6.5e-7), (3.0, 3.9)])  # decades, one, a fraction
def test_the_front_labels_its_log_ticks_as_text_at_their_values(data: RunData, span: tuple[float, float]) -> None:
    """The front's f1 ticks: matplotlib's own (its log locator and formatter's choice of which to
    label), each label the number it stands at, and none of them mathtext (no parse when drawn)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    fig = plotting.plot_front(data)
    ax = fig.axes[0]
    ax.set_xlim(*span)
    FigureCanvasAgg(fig).draw()
    shown = 0
    for tick in [*ax.xaxis.get_major_ticks(), *ax.xaxis.get_minor_ticks()]:
        text = tick.label1.get_text()
        assert "$" not in text
        if text and span[0] <= tick.get_loc() <= span[1]:
            assert _number(text) == pytest.approx(tick.get_loc(), rel=1e-9), text
            shown += 1
    assert shown >= 1
