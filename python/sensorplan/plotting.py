"""The figures of a planning run, after the paper's Fig. 2 and Fig. 3, and its convergence.

    front        accuracy f1 against motion f2 for every front plan, the chosen plans A-F labelled
    networks     one 3-D panel per chosen plan: object, viewing sphere, camera frustums, lines of
                 sight to the features each camera sees, the robot at the first view
    convergence  hypervolume and feasible fraction of the population per generation

Every function takes a :class:`sensorplan.run_data.RunData` and returns a matplotlib Figure;
:func:`render_all` writes each as PNG and SVG. matplotlib is imported inside the functions (Agg
backend), so importing sensorplan never needs a display.
"""

from __future__ import annotations

from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

from .outdir import as_created
from .run_data import FIGURES, LABELS, Geometry, RunData
from .transforms import rpy_rotation

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "camera_frustum",
    "figure_rc",
    "plain_log_labels",
    "plot_convergence",
    "plot_front",
    "plot_networks",
    "render_all",
    "render_figures",
    "sphere_grid",
    "sphere_radii",
]

ACCURACY_NAMES = {
    "max_diagonal": "largest covariance diagonal element",
    "trace": "largest covariance trace",
    "max_eigenvalue": "largest covariance eigenvalue",
}
MOTION_NAMES = {
    "joint": "joint-space distance",
    "weighted": "weighted joint-space distance",
    "time": "travel time",
    "cartesian": "camera path length",
}
#: Fig. 2 and 3 colours: one per chosen plan, the same in both figures.
_COLOURS = ("tab:red", "tab:orange", "tab:olive", "tab:green", "tab:blue", "tab:purple")
_DPI = 100
#: Size of the figures in inches (pixels = inches * _DPI).
SIZES = {"front": (8.0, 6.0), "networks": (15.0, 10.0), "convergence": (8.0, 5.0)}


def _colour(a: int) -> str:
    return _COLOURS[a % len(_COLOURS)]


def _figure(name: str) -> Figure:
    from matplotlib.figure import Figure

    return Figure(figsize=SIZES[name], dpi=_DPI)


def plot_front(data: RunData) -> Figure:
    """Paper Fig. 2: the Pareto front, accuracy (f1, log scale) against motion (f2)."""
    fig = _figure("front")
    ax = fig.add_subplot()
    F = data.F
    accuracy = data.scenario["objectives"]["accuracy"]
    motion = data.scenario["objectives"]["motion"]
    if len(F) and data.reports_coverage:
        # Three objectives (or coverage below 1): the f1-f2 projection, each plan coloured by its coverage.
        # Plans of one projection point may differ in coverage, so no line joins them.
        points = ax.scatter(
            F[:, 0],
            F[:, 1],
            s=22,
            c=100 * data.coverage,
            cmap="viridis",
            vmin=100 * min(float(data.coverage.min()), 0.999),
            vmax=100,
            zorder=2,
            label=f"front ({len(F)} plans)",
        )
        fig.colorbar(
            points, ax=ax, label=f"coverage: features seen by >= {data.scenario['network']['min_views']} cameras [%]"
        )
    elif len(F):
        ax.plot(F[:, 0], F[:, 1], "-", color="0.75", lw=1, zorder=1)
        ax.scatter(F[:, 0], F[:, 1], s=18, color="0.35", zorder=2, label=f"front ({len(F)} plans)")
    for a, i in enumerate(data.chosen):
        ax.scatter(F[i, 0], F[i, 1], s=70, color=_colour(a), edgecolor="black", zorder=3)
        ax.annotate(
            f"{LABELS[a]} {100 * data.coverage[i]:.0f}%" if data.reports_coverage else LABELS[a],
            (F[i, 0], F[i, 1]),
            xytext=(7, 6),
            textcoords="offset points",
            fontsize=13,
            fontweight="bold",
            color=_colour(a),
        )
    if data.dropped:
        ax.text(
            0.01,
            0.01,
            f"{len(data.dropped)} of {data.all_features} features left out: seen from no viewpoint of the sphere",
            transform=ax.transAxes,
            fontsize=9,
            color="tab:red",
        )
    ax.set_xscale("log")
    plain_log_labels(ax.xaxis)
    ax.set_xlabel(f"f1: reconstruction uncertainty, {ACCURACY_NAMES[accuracy]} [m²] (log scale)")
    ax.set_ylabel(f"f2: robot motion, {MOTION_NAMES[motion]} [{data.motion_unit}]")
    what = "accuracy, motion and coverage" if data.coverage_objective else "accuracy vs motion"
    ax.set_title(f"Pareto front: {what} ({data.scenario['name']}, seed {data.seed})")
    ax.grid(True, which="both", alpha=0.3)
    if len(F):
        ax.legend(loc="upper right")
    fig.tight_layout()
    return fig


_SUPERSCRIPTS = str.maketrans("-0123456789", "\N{SUPERSCRIPT MINUS}⁰¹²³⁴⁵⁶⁷⁸⁹")


def plain_log_labels(axis: Any) -> None:
    """The labels of a log ``axis`` (base 10) written as text, 10⁻⁸, or 2 times 10⁻⁸, with superscript
    digits, where matplotlib writes them as mathtext (``$\\mathdefault{10^{-8}}$``): the same ticks
    and labels (matplotlib's own formatter picks them), without a mathtext parse of every label in
    every format (a third of the front figure's time, docs/benchmarks.md). A label of another form
    (a fractional exponent) stays mathtext."""
    formatter = _plain_log_formatter()
    axis.set_major_formatter(formatter(10.0))
    axis.set_minor_formatter(formatter(10.0, labelOnlyBase=False))  # as matplotlib's log scale sets it


def _plain_log_formatter() -> Any:
    import re

    from matplotlib.ticker import LogFormatterSciNotation

    mathtext = re.compile(r"\$\\mathdefault\{(-?)((?:\d+(?:\.\d+)?\\times)?)10\^\{(-?\d+)\}\}\$")

    class PlainLogFormatter(LogFormatterSciNotation):
        def __call__(self, x: float, pos: int | None = None) -> str:
            label = str(super().__call__(x, pos))
            m = mathtext.fullmatch(label)
            if m is None:
                return label
            sign, coefficient, exponent = m.groups()
            return (
                ("\N{MINUS SIGN}" if sign else "")
                + coefficient.replace("\\times", "\N{MULTIPLICATION SIGN}")
                + "10"
                + exponent.translate(_SUPERSCRIPTS)
            )

    return PlainLogFormatter


def plot_convergence(data: RunData) -> Figure:
    """Hypervolume (normalised by the final front) and feasible fraction per generation."""
    fig = _figure("convergence")
    ax = fig.add_subplot()
    g = [h["generation"] for h in data.history]
    hv = [h["hypervolume"] for h in data.history]
    feasible = [h["feasible_fraction"] for h in data.history]
    ax.plot(g, hv, color="tab:blue", lw=2, label="hypervolume")
    ax.set_xlabel("generation")
    ax.set_ylabel(
        "hypervolume of the feasible front\n(objectives normalised by the final front, reference 1.1 in each)",
        color="tab:blue",
    )
    ax.tick_params(axis="y", labelcolor="tab:blue")
    ax.grid(True, alpha=0.3)
    ax2 = ax.twinx()
    ax2.plot(g, feasible, color="tab:green", lw=2, ls="--", label="feasible fraction")
    ax2.set_ylabel("feasible fraction of the population", color="tab:green")
    ax2.set_ylim(-0.02, 1.02)
    ax2.tick_params(axis="y", labelcolor="tab:green")
    lines = ax.get_lines() + ax2.get_lines()
    ax.legend(lines, [str(ln.get_label()) for ln in lines], loc="lower right")
    ax.set_title("Convergence")
    fig.tight_layout()
    return fig


def camera_frustum(pose: NDArray[np.float64], K: dict[str, float], depth: float) -> NDArray[np.float64]:
    """The camera centre and the four image corners at ``depth`` along the optical axis (world)."""
    w, h = K["width"], K["height"]
    corners = (
        np.array([[(u - K["cx"]) / K["fx"], (v - K["cy"]) / K["fy"], 1.0] for u, v in ((0, 0), (w, 0), (w, h), (0, h))])
        * depth
    )
    return np.vstack([pose[:3, 3], corners @ pose[:3, :3].T + pose[:3, 3]])


def sphere_grid(
    geo: Geometry, scenario: dict[str, Any], radius: float | None = None
) -> tuple[NDArray[np.float64], ...]:
    """The allowed part of the viewing sphere (of ``radius``, default the geometry's) as a grid of
    points (X, Y, Z), 25 azimuths by 7 elevations."""
    from ._core import viewing_sphere_point

    s = scenario["sphere"]
    r = geo.sphere_radius if radius is None else radius
    az = np.linspace(s["azimuth"][0], s["azimuth"][1], 25)
    el = np.linspace(s["elevation"][0], s["elevation"][1], 7)
    P = np.array([[viewing_sphere_point(a, b, geo.sphere_center, r) for a in az] for b in el])
    return P[..., 0], P[..., 1], P[..., 2]


def sphere_radii(geo: Geometry) -> list[float]:
    """The spheres the figures draw: the viewing sphere, or with a free camera distance the shell's
    inner and outer spheres (r_min, r_max)."""
    return list(geo.radius_range) if geo.radius_range else [geo.sphere_radius]


def _draw_box(ax: Any, center: Any, size: Any, rotation: NDArray[np.float64], **style: Any) -> None:
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    corners = (signs * np.asarray(size) / 2) @ rotation.T + np.asarray(center)
    faces = [[0, 1, 3, 2], [4, 5, 7, 6], [0, 1, 5, 4], [2, 3, 7, 6], [0, 2, 6, 4], [1, 3, 7, 5]]
    ax.add_collection3d(Poly3DCollection([corners[f] for f in faces], **style))


def _shaded(V: NDArray[np.float64], T: NDArray[np.int64]) -> NDArray[np.float64]:
    """Grey face colours lit from above and in front, so that the object's shape reads in 3-D."""
    n = np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]])
    n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-300)
    light = np.array([-0.4, -0.5, 0.77])
    grey = 0.35 + 0.5 * np.clip(n @ (light / np.linalg.norm(light)), 0.0, 1.0)
    colours: NDArray[np.float64] = np.c_[grey, grey, grey, np.ones_like(grey)]
    return colours


def _network_panel(
    ax: Any, data: RunData, geo: Geometry, a: int, i: int, bounds: NDArray[np.float64], closed: list[bool]
) -> None:
    from matplotlib.ticker import MaxNLocator
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    colour = _colour(a)
    V, T = geo.mesh_vertices, geo.mesh_faces
    mesh = Poly3DCollection(V[T], facecolors=_shaded(V, T), edgecolors="none")
    mesh.set_rasterized(True)  # thousands of triangles: a bitmap inside the SVG keeps it small
    ax.add_collection3d(mesh)
    for r in sphere_radii(geo):  # a free distance: the shell as two fainter spheres
        ax.plot_wireframe(
            *sphere_grid(geo, data.scenario, r), color="0.6", lw=0.4, alpha=0.6 if geo.radius_range is None else 0.3
        )
    if geo.table is not None:
        t = geo.table
        _draw_box(
            ax,
            [*t["center"], t["height"] - t["thickness"] / 2],
            [*t["size"], t["thickness"]],
            np.eye(3),
            facecolor="tan",
            edgecolor="none",
            alpha=0.25,
        )
    for o in geo.obstacles:
        _draw_box(ax, o["center"], o["size"], rpy_rotation(o["rpy"]), facecolor="tab:brown", edgecolor="k", alpha=0.3)
    features = geo.feature_points
    ax.scatter(*features.T, s=4, color="black", depthshade=False)
    if len(geo.dropped_points):  # unseeable features left out of the plan
        ax.scatter(*geo.dropped_points.T, s=16, marker="x", color="tab:red", linewidths=1.0, depthshade=False)
    depth = 0.25 * geo.sphere_radius
    # One collection per kind of line, not a line artist each: a panel has hundreds of lines of
    # sight, and drawing them one by one was most of the time `sensorplan run` spent on its figures.
    frustum_edges, sight_lines = [], []
    for step, b in enumerate(data.order[i]):
        pose = data.camera_poses[i, b]
        P = camera_frustum(pose, geo.intrinsics, depth)
        frustum_edges += [(P[0], P[c]) for c in range(1, 5)]
        frustum_edges += [(P[c], P[c % 4 + 1]) for c in range(1, 5)]
        sight_lines += [(P[0], p) for p in features[geo.visible[i, b]]]
        ax.text(*P[0], f" {step + 1}", color=colour, fontsize=8)
    if sight_lines:
        sight = Line3DCollection(sight_lines, colors=colour, linewidths=0.3, alpha=0.35)
        sight.set_rasterized(True)  # hundreds of faint lines: a bitmap in the SVG, as the meshes
        ax.add_collection3d(sight)
    if frustum_edges:
        ax.add_collection3d(Line3DCollection(frustum_edges, colors=colour, linewidths=1.2))
    ax.set_xlim(bounds[0, 0], bounds[1, 0])
    ax.set_ylim(bounds[0, 1], bounds[1, 1])
    ax.set_zlim(bounds[0, 2], bounds[1, 2])
    ax.set_box_aspect(bounds[1] - bounds[0], zoom=1.05)
    ax.view_init(elev=22, azim=-125)
    _draw_robot(ax, geo, i, [int(b) for b in data.order[i]], closed)  # after the view: it culls by it
    ax.set_xlabel("x [m]", fontsize=8, labelpad=-2)
    ax.set_ylabel("y [m]", fontsize=8, labelpad=-2)
    ax.set_zlabel("z [m]", fontsize=8, labelpad=-2)
    ax.tick_params(labelsize=7, pad=0)
    cover = f", {100 * data.coverage[i]:.0f} % covered" if data.reports_coverage else ""
    # At most 5 intervals an axis: the y labels no longer crowd (9 at 0.1 m before), and fewer ticks
    # to make and draw (ticks and their grid were a quarter of the figure's time).
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        axis.set_major_locator(MaxNLocator(5))
    ax.set_title(
        f"{LABELS[a]}: f1 {data.F[i, 0]:.3g} m², f2 {data.F[i, 1]:.3g} {data.motion_unit}{cover}",
        color=colour,
        fontsize=11,
        fontweight="bold",
    )


def _closed_outward(V: NDArray[np.float64], F: NDArray[np.int64]) -> bool:
    """Is the mesh a closed surface wound outward: every edge met once each way, a positive volume?"""
    F = np.asarray(F, dtype=np.int64)
    if len(F) == 0:
        return False
    edges = F[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    forward, backward = edges[:, 0] * len(V) + edges[:, 1], edges[:, 1] * len(V) + edges[:, 0]
    if len(np.unique(forward)) != len(forward) or not np.array_equal(np.sort(forward), np.sort(backward)):
        return False
    return bool(np.einsum("ij,ij->", V[F[:, 0]], np.cross(V[F[:, 1]], V[F[:, 2]])) > 0.0)


def _facing(ax: Any, triangles: NDArray[np.float64]) -> NDArray[np.bool_]:
    """Which triangles (N, 3, 3), wound counter-clockwise seen from outside, face the viewer of the
    3-D axes ``ax`` as its limits and view now stand: their projections turn counter-clockwise."""
    from mpl_toolkits.mplot3d import proj3d

    x, y, _ = proj3d.proj_transform(*triangles.reshape(-1, 3).T, ax.get_proj())
    x, y = x.reshape(-1, 3), y.reshape(-1, 3)
    facing: NDArray[np.bool_] = (x[:, 1] - x[:, 0]) * (y[:, 2] - y[:, 0]) >= (x[:, 2] - x[:, 0]) * (y[:, 1] - y[:, 0])
    return facing


#: Opacity of the arm at the views after the first. A closed shape is drawn with its front faces only,
#: each as opaque as its front and back face together (1 - (1 - a)^2): every line of sight through
#: it crosses as many front faces as back ones, so the picture is the same with half the triangles.
_FAINT = 0.07
_FAINT_FRONT = 1.0 - (1.0 - _FAINT) ** 2


def _draw_robot(ax: Any, geo: Geometry, i: int, order: list[int], closed: list[bool]) -> None:
    """The arm from its own collision geometry posed by FK at every view of plan i: the first view
    solid and shaded, the others faint (a polyline through the link frames if it has no geometry).
    ``closed[k]``: shape k of ``geo.robot_meshes`` is a closed surface wound outward."""
    from mpl_toolkits.mplot3d.art3d import Poly3DCollection

    if not order:
        return
    if not geo.robot_meshes:
        ax.plot(*geo.link_frames[i, order[0], :, :3, 3].T, "-o", color="0.2", lw=3, ms=3)
        return
    shape_closed = np.repeat(closed, [len(F) for _, _, F in geo.robot_meshes])
    for step, b in enumerate(reversed(order)):
        solid = step == len(order) - 1  # the first view, drawn last, on top
        triangles = []
        for link, V, F in geo.robot_meshes:
            T = geo.link_frames[i, b, link]
            triangles.append((V @ T[:3, :3].T + T[:3, 3])[F])
        tri = np.concatenate(triangles)
        if solid:
            flat = tri.reshape(-1, 3)
            faces = np.arange(len(flat)).reshape(-1, 3)
            colours = _shaded(flat, faces) * np.array([0.55, 0.65, 0.85, 1.0])
            poly = Poly3DCollection(tri, facecolors=colours, edgecolors="none")
        else:
            keep = ~shape_closed | _facing(ax, tri)
            colours = np.tile([0.3, 0.35, 0.5, _FAINT], (len(tri), 1))
            colours[shape_closed, 3] = _FAINT_FRONT
            poly = Poly3DCollection(tri[keep], facecolors=colours[keep], edgecolors="none")
        poly.set_rasterized(True)
        poly.set_gid(f"robot:{b}:{'solid' if solid else 'faint'}")  # which view it is, for readers of the figure
        ax.add_collection3d(poly)


def plot_networks(data: RunData) -> Figure:
    """Paper Fig. 3: the camera networks of the chosen plans A-F, each with the robot drawn from its
    collision geometry at every view (the first solid, the others faint), numbered in visiting order."""
    fig = _figure("networks")
    geo = data.ensure_geometry()
    chosen = data.chosen
    if not chosen:
        fig.text(0.5, 0.5, "no feasible plan", ha="center", va="center", fontsize=16)
        return fig
    cols = min(3, len(chosen))
    rows = -(-len(chosen) // cols)
    robot = geo.link_frames[chosen][..., :3, 3].reshape(-1, 3)
    r = geo.sphere_radius
    pts = np.vstack([robot, geo.sphere_center - r, geo.sphere_center + r, geo.mesh_vertices])
    bounds = np.vstack([pts.min(axis=0), pts.max(axis=0)])
    bounds[0, 2] = min(bounds[0, 2], geo.table["height"] if geo.table else bounds[0, 2])
    closed = [_closed_outward(V, F) for _, V, F in geo.robot_meshes]
    for a, i in enumerate(chosen):
        ax = fig.add_subplot(rows, cols, a + 1, projection="3d")
        _network_panel(ax, data, geo, a, i, bounds, closed)
    dropped = (
        f"\n{len(geo.dropped_points)} features seen from no viewpoint of the sphere left out of the plan (red x)"
        if len(geo.dropped_points)
        else ""
    )
    shell = (  # a free camera distance: a line of its own, the title would not fit
        f"\nthe viewing shell (camera distance {geo.radius_range[0]:g}-{geo.radius_range[1]:g} m) drawn as its "
        "inner and outer spheres"
        if geo.radius_range
        else ""
    )
    where = "shell" if shell else "sphere"
    fig.suptitle(
        f"Camera networks of the chosen plans ({data.scenario['name']}): object, viewing {where}, camera frustums "
        f"and lines of sight; the robot at the first view (solid) and the others (faint){shell}{dropped}",
        fontsize=12,
    )
    top = 0.92 - 0.03 * ((shell != "") + (dropped != ""))
    fig.subplots_adjust(left=0.01, right=0.99, bottom=0.02, top=top, wspace=0.02, hspace=0.12)
    return fig


#: Per format, the metadata left out so that the same data gives the same file.
_METADATA: dict[str, dict[str, Any]] = {"png": {"Software": None}, "svg": {"Date": None, "Creator": None}}
#: Per format, the writer's options: zlib level 3 for PNG, the same pixels as the default level 6 in
#: half the time (0.07 s against 0.135 s for networks.png) for a file 1% larger.
_WRITER: dict[str, dict[str, Any]] = {"png": {"pil_kwargs": {"compress_level": 3}}, "svg": {}}

PLOTS = {"front": plot_front, "networks": plot_networks, "convergence": plot_convergence}


def figure_rc() -> Any:
    """A context with matplotlib's settings while a figure is built and saved: fixed SVG ids, the
    text drawn as paths."""
    import matplotlib

    return matplotlib.rc_context({"svg.hashsalt": "sensorplan", "svg.fonttype": "path"})


def render_all(data: RunData, outdir: str | Path) -> list[Path]:
    """Write every figure into ``outdir`` as PNG and SVG."""
    return render_figures({name: PLOTS[name] for name in FIGURES}, data, outdir)


def render_figures(
    plots: dict[str, Any], what: Any, outdir: str | Path, formats: tuple[str, ...] = ("png", "svg")
) -> list[Path]:
    """Draw each of ``plots`` (file stem -> function of ``what``) and save it in ``formats`` (PNG and
    SVG), each file written beside its place and renamed into it, so that a file there is always a
    whole figure."""
    import os
    import tempfile

    outdir = Path(outdir)
    written = []
    # Fixed SVG ids and no date, so that the same data gives the same SVG.
    with figure_rc():
        for name, draw in plots.items():
            fig = draw(what)
            for ext, meta in _METADATA.items():
                if ext not in formats:
                    continue
                path = outdir / f"{name}.{ext}"
                fd, tmp = tempfile.mkstemp(dir=outdir, prefix=f".{path.name}.")
                os.close(fd)
                try:
                    fig.savefig(tmp, format=ext, dpi=_DPI, metadata=meta, **_WRITER[ext])
                    as_created(tmp)
                    os.replace(tmp, path)
                except BaseException:
                    Path(tmp).unlink(missing_ok=True)
                    raise
                written.append(path)
    return written


# -- sweeps (sensorplan.sweep) ----------------------------------------------------------------------
#: Size of the sweep figures in inches.
SWEEP_SIZES = {"fronts": (13.0, 6.0), "hypervolume": (8.0, 5.0)}


def _setting_colours(count: int) -> list[Any]:
    from matplotlib import colormaps

    cmap = colormaps["viridis"]
    return [cmap(0.9 * i / max(count - 1, 1)) for i in range(count)]


def _step_values(surface: NDArray[np.float64], x: NDArray[np.float64]) -> NDArray[np.float64]:
    """The surface's f2 at each f1 of ``x`` (the lowest f2 of its points at or left of x; NaN before)."""
    out = np.full(len(x), np.nan)
    if len(surface):
        i = np.searchsorted(surface[:, 0], x, side="right") - 1
        ok = i >= 0
        out[ok] = np.minimum.accumulate(surface[:, 1])[i[ok]]
    return out


def plot_sweep_fronts(analysis: Any) -> Figure:
    """Left: the median attainment surface of every setting over its seeds, with the band between
    its 25 % and 75 % surfaces (log-log). Right, with a network.cameras axis: the best f1 per number
    of cameras and the fitted law f1 = c/n."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=SWEEP_SIZES["fronts"], dpi=_DPI)
    law = analysis.cameras_law
    ax = fig.add_subplot(1, 2, 1) if law else fig.add_subplot()
    settings = analysis.settings
    three = bool(getattr(analysis, "three", False))
    for s, colour in zip(settings, _setting_colours(len(settings)), strict=True):
        low, median, high = (s.attainment.get(p, np.zeros((0, 2))) for p in (25, 50, 75))
        if three:
            # Three objectives: the median surface's points projected on f1-f2, the fuller their
            # coverage the larger (attainment.csv holds the third coordinate).
            if len(median):
                cover = 1.0 - median[:, 2]
                ax.scatter(
                    median[:, 0],
                    median[:, 1],
                    s=6 + 40 * cover**4,
                    color=colour,
                    alpha=0.7,
                    label=f"{s.label} ({len(s.runs)} run{'s' if len(s.runs) > 1 else ''})",
                )
            continue
        if len(median):
            ax.step(
                median[:, 0],
                median[:, 1],
                where="post",
                color=colour,
                lw=2,
                label=f"{s.label} ({len(s.runs)} run{'s' if len(s.runs) > 1 else ''})",
            )
        if len(low) and len(s.runs) > 1:
            x = np.unique(np.r_[low[:, 0], high[:, 0] if len(high) else []])
            y_low, y_high = _step_values(low, x), _step_values(high, x)
            top = np.nanmax(np.r_[y_low, y_high]) * 1.5 if np.isfinite(np.nanmax(y_low)) else 1.0
            ax.fill_between(
                x, y_low, np.where(np.isnan(y_high), top, y_high), step="post", color=colour, alpha=0.18, lw=0
            )
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel("f1: reconstruction uncertainty [m²] (log scale)")
    unit = analysis.fronts[0].motion_unit if analysis.fronts else ""
    ax.set_ylabel(f"f2: robot motion [{unit}] (log scale)")
    ax.set_title(
        f"Median attainment surfaces over seeds, f1-f2 projection, larger = fuller coverage ({analysis.name})"
        if three
        else f"Median attainment surfaces over seeds, 25-75 % band ({analysis.name})",
        fontsize=10 if three else None,
    )
    ax.grid(True, which="both", alpha=0.3)
    if settings:
        ax.legend(loc="upper right", fontsize=8)
    if law:
        ax2 = fig.add_subplot(1, 2, 2)
        for g, colour in zip(law, _setting_colours(len(law)), strict=True):
            n = np.asarray(g["cameras"], dtype=float)
            ax2.plot(n, g["best_f1"], "o", color=colour, label=f"best f1 ({g['label']})")
            grid = np.linspace(n.min(), n.max(), 50)
            ax2.plot(
                grid,
                g["c"] / grid,
                "--",
                color=colour,
                label=f"c/n, c = median of n f1 = {g['c']:.3g} (free log-log slope {g['slope']:.2f})",
            )
        ax2.set_xscale("log")
        ax2.set_yscale("log")
        ax2.set_xlabel("number of cameras n (log scale)")
        ax2.set_ylabel("best f1 over the seeds [m²] (log scale)")
        ax2.set_title("Accuracy vs cameras: f1 ~ c/n")
        ax2.grid(True, which="both", alpha=0.3)
        ax2.legend(loc="upper right", fontsize=8)
    fig.tight_layout()
    return fig


def plot_sweep_hypervolume(analysis: Any) -> Figure:
    """Hypervolume per setting over its seeds: the median with error bars to the quartiles, and the
    mean. Against the setting's value when one axis besides the seed varies and it is numeric."""
    from matplotlib.figure import Figure

    fig = Figure(figsize=SWEEP_SIZES["hypervolume"], dpi=_DPI)
    ax = fig.add_subplot()
    settings = analysis.settings
    axes = analysis.setting_axes
    numeric = len(axes) == 1 and all(
        isinstance(s.values[axes[0]], int | float) and not isinstance(s.values[axes[0]], bool) for s in settings
    )
    x = np.array([float(s.values[axes[0]]) for s in settings]) if numeric else np.arange(len(settings), dtype=float)
    summaries = [s.summary() for s in settings]
    median = np.array([m["median"] for m in summaries])
    err = np.array([[m["median"] - m["q25"] for m in summaries], [m["q75"] - m["median"] for m in summaries]])
    order = np.argsort(x, kind="stable")
    ax.errorbar(
        x[order],
        median[order],
        yerr=err[:, order],
        fmt="o-",
        color="tab:blue",
        capsize=4,
        label="median, error bars to the quartiles",
    )
    ax.plot(x[order], [summaries[i]["mean"] for i in order], "s", color="tab:orange", ms=5, label="mean")
    if numeric:
        ax.set_xlabel(axes[0])
        ax.set_xticks(x)
    else:
        ax.set_xticks(x, [s.label for s in settings], rotation=30, ha="right", fontsize=8)
        ax.set_xlabel("setting")
    ax.set_ylabel(
        "hypervolume over the seeds\n(log10 f1, f2 and 1 - coverage normalised over the sweep, reference 1.1 in each)"
        if getattr(analysis, "three", False)
        else "hypervolume over the seeds\n(log10 f1 and f2 normalised over the sweep, reference 1.1, 1.1)"
    )
    ax.set_title(f"Hypervolume per setting ({analysis.name})")
    ax.grid(True, alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    return fig


SWEEP_PLOTS = {"fronts": plot_sweep_fronts, "hypervolume": plot_sweep_hypervolume}


def render_sweep(analysis: Any, outdir: str | Path) -> list[Path]:
    """Write the sweep figures (fronts, hypervolume) into ``outdir`` as PNG and SVG."""
    return render_figures(SWEEP_PLOTS, analysis, outdir)


__all__ += ["plot_sweep_fronts", "plot_sweep_hypervolume", "render_sweep"]
