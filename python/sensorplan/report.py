"""The interactive report of a run: one self-contained HTML page (``report.html``) to explore the plans.

On the page: the front (log f1 against f2, the chosen plans A-F labelled, hover with f1, f2 and the
cameras); a 3-D view of the cell (object, table, obstacles, the viewing sphere, the features); a
click on a plan of the front (or a row of the table of plans) shows that plan in the cell: its
cameras as frustums numbered in visiting order, the lines of sight to the features each sees, the
features coloured by their covariance (largest diagonal, log scale), the arm at each view and a
slider (and a play button) moving the arm along the plan: home, then each view in visiting order,
interpolated in joint space. Below: the convergence history, the scenario and the run statistics.

The page is plotly: its JavaScript is included in the file (as ``include_plotlyjs=True`` does), so
the page opens offline and makes no request. The arm is drawn from the robot's collision shapes
(:mod:`sensorplan.robot_shapes`) posed by FK in Python (``Robot.link_frames``) at every frame of the
motion; the page only multiplies the link frames it is given into the shapes' vertices. Frames are
stored as int16 (scaled, base64): the page of the default run stays small.

Data flows one way: :class:`~sensorplan.run_data.RunData` in, a file out.
"""

from __future__ import annotations

import base64
import html
import json
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from .outdir import write_atomic
from .run_data import REPORT, Geometry, RunData, plain
from .transforms import rpy_rotation

__all__ = ["PLAN_COLOURS", "STEPS", "page", "report_html", "write_page", "write_report"]

#: Frames of the arm's motion between two consecutive configurations (home, view 1, view 2, ...).
STEPS = 8
#: The colours of the chosen plans A-F (matplotlib's tab10 as in the static figures).
PLAN_COLOURS = ("#d62728", "#ff7f0e", "#bcbd22", "#2ca02c", "#1f77b4", "#9467bd")
OTHER_COLOUR = "#4a4a4a"
_ASSETS = Path(__file__).with_name("report_assets")


# -- numbers for the page ---------------------------------------------------------------------------
def quantised(values: NDArray[np.float64]) -> dict[str, Any]:
    """An array as int16 (little endian, base64) times a scale: 2 bytes a number, relative error 2^-15."""
    a = np.asarray(values, dtype=float)
    top = float(np.max(np.abs(a))) if a.size else 0.0
    scale = top / 32767 if top > 0 else 1.0
    q = np.round(a / scale).astype("<i2")
    return {"shape": list(a.shape), "scale": scale, "data": base64.b64encode(q.tobytes()).decode("ascii")}


def _rounded(a: NDArray[np.float64], digits: int = 5) -> Any:
    return plain(np.round(np.asarray(a, dtype=float), digits))


def _log_uncertainty(covariances: NDArray[np.float64]) -> list[list[float | None]]:
    """log10 of each feature's largest covariance diagonal element; None where it is not finite."""
    diag = np.max(np.diagonal(covariances, axis1=-2, axis2=-1), axis=-1)
    with np.errstate(divide="ignore", invalid="ignore"):
        lg = np.log10(diag)
    return [[round(float(v), 4) if np.isfinite(v) else None for v in row] for row in lg]


def motion_configurations(
    home: NDArray[np.float64], joints: NDArray[np.float64], steps: int = STEPS
) -> NDArray[np.float64]:
    """Home, then each view's joints in turn, ``steps`` frames from one to the next (joint-space
    straight lines): (len(joints) * steps + 1, dof)."""
    keys = np.vstack([home, joints])
    t = np.arange(1, steps + 1) / steps
    path = [keys[:1]] + [keys[s] + np.outer(t, keys[s + 1] - keys[s]) for s in range(len(joints))]
    return np.vstack(path)


def _motion_frames(data: RunData, geo: Geometry) -> dict[str, Any] | None:
    """The world frame (rotation and translation, 12 numbers) of every link at every frame of every
    plan's motion, by FK."""
    robot = geo.robot
    if robot is None or data.joints.size == 0:
        return None
    home = np.asarray(data.scenario["robot"]["home"], dtype=float)
    k, n = data.joints.shape[:2]
    links = len(robot.link_names)
    out = np.zeros((k, n * STEPS + 1, links, 12))
    for a in range(k):
        for f, q in enumerate(motion_configurations(home, data.joints[a, data.order[a]])):
            T = geo.robot_base @ robot.link_frames(q)
            out[a, f, :, :9] = T[:, :3, :3].reshape(links, 9)
            out[a, f, :, 9:] = T[:, :3, 3]
    return quantised(out)


def _arm(geo: Geometry) -> dict[str, Any]:
    from .robot_shapes import link_shapes

    shapes = link_shapes(geo.robot_meshes)
    if shapes is None:
        return {"source": "link frames"}
    return {
        "source": f"the robot's {shapes.source} shapes",
        "vertices": _rounded(shapes.vertices),
        "link": plain(shapes.link),
        "faces": plain(shapes.faces.T),
    }


def _boxes(geo: Geometry) -> dict[str, Any] | None:
    """The table and the obstacles as one triangle mesh."""
    from .robot_shapes import box_mesh

    boxes = []
    if geo.table is not None:
        t = geo.table
        boxes.append(([*t["center"], t["height"] - t["thickness"] / 2], [*t["size"], t["thickness"]], np.eye(3), 0))
    boxes += [(o["center"], o["size"], rpy_rotation(o["rpy"]), 1) for o in geo.obstacles]
    if not boxes:
        return None
    V: list[NDArray[np.float64]] = []
    T: list[NDArray[np.int64]] = []
    kind: list[int] = []
    for centre, size, R, which in boxes:
        v, faces = box_mesh(np.asarray(size, dtype=float))
        T.append(faces + sum(len(x) for x in V))
        V.append(v @ R.T + np.asarray(centre, dtype=float))
        kind += [which] * len(faces)
    return {"vertices": _rounded(np.vstack(V).T), "faces": plain(np.vstack(T).T), "obstacle": kind}


def _sphere_lines(geo: Geometry, scenario: dict[str, Any]) -> list[Any]:
    """The viewing sphere's grid (within the azimuth and elevation ranges) as polylines split by None;
    with a free camera distance, the grids of the shell's inner and outer spheres."""
    from .plotting import sphere_grid, sphere_radii

    xyz: list[list[float | None]] = [[], [], []]
    for r in sphere_radii(geo):
        X, Y, Z = sphere_grid(geo, scenario, r)
        for lines in ((X, Y, Z), (X.T, Y.T, Z.T)):
            for row in range(lines[0].shape[0]):
                for c in range(3):
                    xyz[c] += [*np.round(lines[c][row], 4).tolist(), None]
    return xyz


def _cameras_text(data: RunData, i: int) -> str:
    n = data.viewpoints.shape[1]
    r = [f", {d:.2f} m" for d in data.distances[i]] if data.free_distance else [""] * n
    return " ".join(f"({data.viewpoints[i, b, 0]:.0f}, {data.viewpoints[i, b, 1]:.0f}{r[b]})" for b in data.order[i])


def payload(data: RunData, timings: dict[str, Any] | None = None) -> dict[str, Any]:
    """Everything the page draws, as JSON-ready numbers."""
    from .plotting import ACCURACY_NAMES, MOTION_NAMES, camera_frustum

    geo = data.ensure_geometry()
    k = len(data.F)
    labels = data.labels
    colour = {i: PLAN_COLOURS[a % len(PLAN_COLOURS)] for a, i in enumerate(data.chosen)}
    depth = 0.25 * geo.sphere_radius
    plans = [
        {
            "label": labels.get(i, ""),
            "colour": colour.get(i, OTHER_COLOUR),
            "f1": float(data.F[i, 0]),
            "f2": float(data.F[i, 1]),
            "cameras": _cameras_text(data, i),
            "order": plain(data.order[i]),
            "frustums": _rounded(
                np.array([camera_frustum(data.camera_poses[i, b], geo.intrinsics, depth) for b in data.order[i]])
            ),
            "sees": [np.flatnonzero(geo.visible[i, b]).tolist() for b in data.order[i]],
            "repaired": [bool(data.repaired[i, b]) for b in data.order[i]],
            "views": plain(data.view_counts[i]),
            "coverage": float(data.coverage[i]) if data.reports_coverage else None,
        }
        for i in range(k)
    ]
    uncertainty = _log_uncertainty(data.covariances) if k else []
    finite = [v for row in uncertainty for v in row if v is not None]
    objectives = data.scenario["objectives"]
    return {
        "name": data.scenario["name"],
        "version": data.version,
        "seed": data.seed,
        "unit": data.motion_unit,
        "accuracy": ACCURACY_NAMES[objectives["accuracy"]],
        "motion": MOTION_NAMES[objectives["motion"]],
        "plans": plans,
        "coverage": data.reports_coverage,
        "min_views": int(data.scenario["network"]["min_views"]),
        "chosen": list(data.chosen),
        "uncertainty": uncertainty,
        "uncertainty_range": [min(finite), max(finite)] if finite else [0, 1],
        "steps": STEPS,
        "scene": {
            "mesh": {"vertices": _rounded(geo.mesh_vertices.T), "faces": plain(geo.mesh_faces.T)},
            "features": _rounded(geo.feature_points.T),
            "dropped": _rounded(geo.dropped_points.T),
            "sphere": _sphere_lines(geo, data.scenario),
            "boxes": _boxes(geo),
        },
        "arm": _arm(geo),
        "link_names": list(geo.robot.link_names) if geo.robot is not None else [],
        "motion_frames": _motion_frames(data, geo),
        "history": plain(data.history),
        "statistics": data.statistics,
        "timings": plain(timings) if timings else None,
        "scenario": data.scenario,
    }


# -- the page ---------------------------------------------------------------------------------------
def _finite(value: Any) -> Any:
    """NaN and infinities as None (null): JSON has no other word for them."""
    if isinstance(value, float):
        return value if np.isfinite(value) else None
    if isinstance(value, dict):
        return {k: _finite(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [_finite(v) for v in value]
    return value


def _script_json(obj: Any) -> str:
    """JSON safe inside a <script> element. The walk of :func:`_finite` (half the text's time) only
    where json finds a NaN or an infinity: without one it changes nothing."""
    try:
        text = json.dumps(obj, ensure_ascii=False, allow_nan=False, separators=(",", ":"))
    except ValueError:  # a NaN or an infinity: null
        text = json.dumps(_finite(obj), ensure_ascii=False, allow_nan=False, separators=(",", ":"))
    return text.replace("</", "<\\/").replace("\u2028", "\\u2028").replace("\u2029", "\\u2029")


def page(title: str, body: str, data: Any, script: str) -> str:
    """A self-contained page: the stylesheet, plotly's JavaScript, the data and the page's script inline."""
    from plotly.offline import get_plotlyjs

    style = (_ASSETS / "report.css").read_text()
    return (
        "<!DOCTYPE html>\n<html lang='en'>\n<head>\n<meta charset='utf-8'>\n"
        "<meta name='viewport' content='width=device-width, initial-scale=1'>\n"
        f"<title>{html.escape(title)}</title>\n<style>\n{style}</style>\n"
        f"<script>{get_plotlyjs()}</script>\n</head>\n<body>\n{body}\n"
        f"<script>window.SENSORPLAN = {_script_json(data)};</script>\n"
        f"<script>\n{(_ASSETS / script).read_text()}</script>\n</body>\n</html>\n"
    )


def report_html(data: RunData, timings: dict[str, Any] | None = None) -> str:
    """The run's report page as text."""
    title = f"sensorplan report: {data.scenario['name']} (seed {data.seed})"
    body = (_ASSETS / "report_run.html").read_text().replace("{{title}}", html.escape(title))
    return page(title, body, payload(data, timings), "report_run.js")


def write_page(text: str, path: Path) -> Path:
    """Write ``text`` beside ``path`` and rename it into place, so the file there is always whole."""
    return write_atomic(path, text)


def write_report(data: RunData, outdir: str | Path, timings: dict[str, Any] | None = None) -> Path:
    """Write ``outdir/report.html`` for the run."""
    return write_page(report_html(data, timings), Path(outdir) / REPORT)


__all__ += ["motion_configurations", "payload", "quantised"]
