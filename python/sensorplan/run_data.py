"""The run data: a planning run as its files hold it (:class:`RunData`, and the :class:`Geometry`
the network figure draws), with the constants the files and the figures share (the figure names,
the plan labels A-F, the units of f2).

:mod:`sensorplan.results` writes and reads it, :mod:`sensorplan.plotting` draws it; neither imports
the other for it.
"""

from __future__ import annotations

import copy
import csv
import io
from dataclasses import dataclass, field
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import NDArray

if TYPE_CHECKING:
    from .kinematics import Robot
    from .planner import PlanningContext, PlanResult

__all__ = [
    "FIGURES",
    "FIGURE_OUTPUTS",
    "FORMAT",
    "LABELS",
    "MOTION_UNITS",
    "REPORT",
    "VOLATILE_STATISTICS",
    "Geometry",
    "RunData",
    "plain",
]

FORMAT = "sensorplan-plans/1"
#: The figures, by file stem (each written as .png and .svg).
FIGURES = ("front", "networks", "convergence")
#: The interactive report (:mod:`sensorplan.report`), written with the figures.
REPORT = "report.html"
#: The files a run writes when it draws its figures: each figure as PNG and SVG, and the report.
FIGURE_OUTPUTS = (*(f"{f}.{ext}" for f in FIGURES for ext in ("png", "svg")), REPORT)
#: Labels of the chosen plans, as in the paper's Fig. 2 and 3 (A: most accurate).
LABELS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
#: Unit of f2 for each motion metric (Eq. 5's Psi).
MOTION_UNITS = {"joint": "rad", "weighted": "weighted rad", "time": "s", "cartesian": "m"}
#: Statistics that depend on the run's circumstances rather than its inputs: they go to timings.json.
#: The cache counters are among them: two threads may both miss the cache on one viewpoint and both
#: decode it, so their counts vary with scheduling while every result stays the same.
VOLATILE_STATISTICS = ("seconds", "engine_seconds", "threads", "viewpoint_decodes", "cache_hits")


@dataclass
class Geometry:
    """What the network figure draws, in the world frame."""

    mesh_vertices: NDArray[np.float64]
    mesh_faces: NDArray[np.int64]
    feature_points: NDArray[np.float64]
    sphere_center: NDArray[np.float64]
    sphere_radius: float  # the fixed radius, or r_max of a free camera distance
    intrinsics: dict[str, float]  # fx, fy, cx, cy, width, height (pixels)
    table: dict[str, Any] | None  # the scenario's [environment].table when enabled
    obstacles: list[dict[str, Any]]
    robot_base: NDArray[np.float64]  # (4, 4) robot base in the world
    #: (k, n, links, 4, 4) link frames in the world for every plan and view (for drawing the robot)
    link_frames: NDArray[np.float64]
    #: (k, n, m) which features each camera of each plan sees (the scene's visibility test)
    visible: NDArray[np.bool_]
    #: the robot, for posing the arm between views (the HTML report)
    robot: Robot | None = None
    #: the robot's collision geometry as triangles: (link index, vertices in the link frame, faces)
    robot_meshes: list[tuple[int, NDArray[np.float64], NDArray[np.int64]]] = field(default_factory=list)
    #: (d, 3) the features left out as unseeable (``[network] unseeable = "drop"``), drawn apart
    dropped_points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    #: (r_min, r_max) of a free camera distance (the figures draw the shell), None for a fixed sphere
    radius_range: tuple[float, float] | None = None


@dataclass
class RunData:
    """A planning run as the files hold it: the numbers behind the figures."""

    scenario: dict[str, Any]
    version: str
    seed: int
    F: NDArray[np.float64]  # (k, 2): f1 [m^2], f2 [motion unit]; (k, 3) with f3 = 1 - coverage
    X: NDArray[
        np.float64
    ]  # (k, 2n) genes (alpha_1, beta_1, ...) in degrees; (k, 3n) (alpha, beta, r [m]) free distance
    viewpoints: NDArray[np.float64]  # (k, n, 2) evaluated (repaired) alpha, beta in degrees
    repaired: NDArray[np.bool_]  # (k, n)
    joints: NDArray[np.float64]  # (k, n, dof) rad
    camera_poses: NDArray[np.float64]  # (k, n, 4, 4) camera-to-world
    order: NDArray[np.int64]  # (k, n) visiting order
    view_counts: NDArray[np.int64]  # (k, m)
    covariances: NDArray[np.float64]  # (k, m, 3, 3) m^2
    chosen: list[int]  # indices of the plans A, B, ...
    history: list[dict[str, float]]
    statistics: dict[str, Any]
    geometry: Geometry | None = field(default=None, repr=False)
    #: (k,) the fraction of the features seen by at least min_views cameras
    coverage: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    #: the scenario's features left out as unseeable (``[network] unseeable = "drop"``), and how many it had
    dropped: list[int] = field(default_factory=list)
    all_features: int = 0
    #: (k, n) each camera's evaluated distance from the sphere's centre [m]
    distances: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))

    @property
    def free_distance(self) -> bool:
        """Whether each camera's distance is a gene (``[sphere] radius = [r_min, r_max]``)."""
        return isinstance(self.scenario["sphere"]["radius"], list)

    @property
    def genes_per_camera(self) -> int:
        return 3 if self.free_distance else 2

    @property
    def coverage_objective(self) -> bool:
        """Whether coverage is the third objective (F has three columns)."""
        return bool(self.scenario["objectives"].get("coverage", False))

    @property
    def reports_coverage(self) -> bool:
        """Whether the files say each plan's coverage: when it can be below 1 (``min_coverage`` < 1)."""
        return float(self.scenario["network"].get("min_coverage", 1.0)) < 1.0 or self.coverage_objective

    @property
    def n_obj(self) -> int:
        return 3 if self.coverage_objective else 2

    @property
    def motion_unit(self) -> str:
        return MOTION_UNITS[self.scenario["objectives"]["motion"]]

    @property
    def labels(self) -> dict[int, str]:
        """Plan index -> its letter."""
        return {i: LABELS[a] for a, i in enumerate(self.chosen)}

    # -- from a run ------------------------------------------------------------------------------
    @classmethod
    def from_result(cls, result: PlanResult, count: int = 6) -> RunData:
        from ._core import __version__

        stats = {k: v for k, v in result.statistics.items() if k not in VOLATILE_STATISTICS}
        data = cls(
            scenario=result.scenario.to_dict(),
            version=__version__,
            seed=int(result.scenario.nsga2.seed),
            F=result.F,
            X=result.X,
            viewpoints=result.viewpoints,
            repaired=result.repaired,
            joints=result.joints,
            camera_poses=result.camera_poses,
            order=result.order,
            view_counts=result.view_counts,
            covariances=result.covariances,
            chosen=list(result.pick(count)),
            history=list(result.history),
            statistics=plain(stats),
            coverage=result.coverage,
            dropped=[int(j) for j in result.context.dropped],
            all_features=int(result.context.all_features or len(result.context.features)),
            distances=result.distances,
        )
        data.geometry = _geometry(result.context, data.joints, data.camera_poses)
        return data

    def ensure_geometry(self, source: str = "<plans.json>") -> Geometry:
        """The geometry, rebuilt from the recorded scenario when the data came from disk."""
        if self.geometry is None:
            from .planner import build_problem
            from .scenario import Scenario

            scn: Scenario = Scenario.from_dict(copy.deepcopy(self.scenario), source=source)
            _, ctx = build_problem(scn)
            self.geometry = _geometry(ctx, self.joints, self.camera_poses)
        return self.geometry

    def trajectory(self, plan: int) -> dict[str, Any]:
        """Plan ``plan`` (a front index) as a JointTrajectory-like dict (:mod:`sensorplan.trajectory`)."""
        from .planner import robot_of
        from .scenario import Scenario
        from .trajectory import joint_trajectory

        if not 0 <= plan < len(self.F):
            raise IndexError(f"plan {plan} out of range: the front has {len(self.F)} plans")
        scn = Scenario.from_dict(copy.deepcopy(self.scenario), source="<plans.json>")
        info = {"index": plan, "label": self.labels.get(plan, ""), "f1": float(self.F[plan, 0])}
        info["f2"] = float(self.F[plan, 1])
        return joint_trajectory(
            robot_of(scn),
            np.asarray(scn.robot.home, dtype=float),
            self.joints[plan],
            self.order[plan],
            self.camera_poses[plan],
            self.ensure_geometry().visible[plan],
            self.viewpoints[plan],
            info,
            self.distances[plan] if self.free_distance else None,
        )

    # -- plans.json ------------------------------------------------------------------------------
    def to_json(self) -> dict[str, Any]:
        n = self.viewpoints.shape[1] if self.viewpoints.ndim == 3 else 0
        plans = [
            {
                "index": a,
                "label": self.labels.get(a, ""),
                "f1": float(self.F[a, 0]),
                "f2": float(self.F[a, 1]),
                "genes": plain(self.X[a]),
                "order": plain(self.order[a]),
                "viewpoints": [
                    {
                        "alpha": float(self.viewpoints[a, b, 0]),
                        "beta": float(self.viewpoints[a, b, 1]),
                        **({"distance": float(self.distances[a, b])} if self.free_distance else {}),
                        "repaired": bool(self.repaired[a, b]),
                        "joints": plain(self.joints[a, b]),
                        "camera_pose": plain(self.camera_poses[a, b]),
                    }
                    for b in range(n)
                ],
                "view_counts": plain(self.view_counts[a]),
                "covariances": _nan_as_null(self.covariances[a]),
            }
            for a in range(len(self.F))
        ]
        if self.reports_coverage:
            for a, p in enumerate(plans):
                p["coverage"] = float(self.coverage[a])
                if self.n_obj == 3:
                    p["f3"] = float(self.F[a, 2])  # 1 - coverage, as the engine minimised it
        out: dict[str, Any] = {
            "format": FORMAT,
            "version": self.version,
            "seed": self.seed,
            "units": {
                "f1": "m^2",
                "f2": self.motion_unit,
                "angles": "deg",
                "joints": "rad",
                "lengths": "m",
                "covariances": "m^2",
            },
            "chosen": [{"label": LABELS[a], "index": i} for a, i in enumerate(self.chosen)],
            "plans": plans,
            "history": plain(self.history),
            "statistics": self.statistics,
            "scenario": self.scenario,
        }
        if self.dropped:
            # after the plans' view counts, which are over the features kept
            out["dropped_features"] = {"count": len(self.dropped), "of": self.all_features, "indices": self.dropped}
        return out

    @classmethod
    def from_json(cls, d: dict[str, Any]) -> RunData:
        if d.get("format") != FORMAT:
            raise ValueError(f"not a sensorplan plans file (format {d.get('format')!r}, expected {FORMAT!r})")
        plans = d["plans"]
        n = d["scenario"]["network"]["cameras"]
        k = len(plans)

        def views(key: str, dtype: Any = float) -> NDArray[Any]:
            return np.array([[v[key] for v in p["viewpoints"]] for p in plans], dtype=dtype)

        m = len(plans[0]["view_counts"]) if k else 0
        objectives = ("f1", "f2", "f3") if d["scenario"]["objectives"].get("coverage", False) else ("f1", "f2")
        dropped = d.get("dropped_features", {})
        free = isinstance(d["scenario"]["sphere"]["radius"], list)
        radius = d["scenario"]["sphere"]["radius"]
        return cls(
            scenario=d["scenario"],
            version=d["version"],
            seed=int(d["seed"]),
            F=np.array([[p[o] for o in objectives] for p in plans], dtype=float).reshape(k, len(objectives)),
            X=np.array([p["genes"] for p in plans], dtype=float).reshape(k, (3 if free else 2) * n),
            viewpoints=np.array(
                [[[v["alpha"], v["beta"]] for v in p["viewpoints"]] for p in plans], dtype=float
            ).reshape(k, n, 2),
            repaired=views("repaired", bool).reshape(k, n),
            joints=views("joints").reshape(k, n, -1),
            camera_poses=views("camera_pose").reshape(k, n, 4, 4),
            order=np.array([p["order"] for p in plans], dtype=np.int64).reshape(k, n),
            view_counts=np.array([p["view_counts"] for p in plans], dtype=np.int64).reshape(k, m),
            covariances=np.array([p["covariances"] for p in plans], dtype=float).reshape(k, m, 3, 3),
            chosen=[int(c["index"]) for c in d["chosen"]],
            history=list(d["history"]),
            statistics=dict(d["statistics"]),
            coverage=np.array([p.get("coverage", 1.0) for p in plans], dtype=float).reshape(k),
            dropped=[int(j) for j in dropped.get("indices", [])],
            all_features=int(dropped.get("of", m)),
            distances=(views("distance") if free else np.full((k, n), float(radius))).reshape(k, n),
        )

    # -- front.csv -------------------------------------------------------------------------------
    def front_csv(self) -> str:
        n = self.X.shape[1] // self.genes_per_camera
        names = ("alpha_{}_deg", "beta_{}_deg", "distance_{}_m")[: self.genes_per_camera]
        genes = [f"gene_{name.format(i + 1)}" for i in range(n) for name in names]
        out = io.StringIO()
        w = csv.writer(out, lineterminator="\n")
        cover = ["coverage"] if self.reports_coverage else []
        w.writerow(["plan", "label", "f1_m2", f"f2_{self.motion_unit.replace(' ', '_')}", *cover, *genes])
        for a in range(len(self.F)):
            c = [self.coverage[a]] if cover else []
            w.writerow([a, self.labels.get(a, ""), *(repr(float(v)) for v in (*self.F[a, :2], *c, *self.X[a]))])
        return out.getvalue()


def _nan_as_null(a: NDArray[np.float64]) -> Any:
    """An array as plain lists, NaN as None (JSON null): the covariance of a feature seen by fewer than
    two cameras, which a plan of partial coverage may have (it reads back as NaN)."""
    if not np.isnan(a).any():
        return plain(a)
    return [_nan_as_null(r) for r in a] if a.ndim > 1 else [None if np.isnan(v) else float(v) for v in a]


def plain(value: Any) -> Any:
    """numpy arrays and scalars as plain Python lists and numbers (for JSON)."""
    if isinstance(value, np.ndarray):
        return value.tolist()
    if isinstance(value, np.generic):
        return value.item()
    if isinstance(value, dict):
        return {str(k): plain(v) for k, v in value.items()}
    if isinstance(value, list | tuple):
        return [plain(v) for v in value]
    return value


def _geometry(ctx: PlanningContext, joints: NDArray[np.float64], poses: NDArray[np.float64]) -> Geometry:
    scn = ctx.scenario
    c = scn.camera
    K = np.array([[c.fx, 0.0, c.cx], [0.0, c.fy, c.cy], [0.0, 0.0, 1.0]])
    m = len(ctx.features)
    visible = np.zeros((*poses.shape[:2], m), dtype=bool)
    if poses.size:
        vis, _ = ctx.scene.visibility(poses.reshape(-1, 4, 4), K, c.width, c.height)
        visible = np.asarray(vis, dtype=bool).reshape(*poses.shape[:2], m)
    base = np.asarray(ctx.base_pose, dtype=float)
    k, n = joints.shape[:2]
    links = len(ctx.robot.link_names)
    frames = np.zeros((k, n, links, 4, 4))
    for a in range(k):
        for b in range(n):
            frames[a, b] = base @ ctx.robot.link_frames(joints[a, b])
    table = scn.environment.table
    return Geometry(
        mesh_vertices=np.asarray(ctx.object_mesh.vertices),
        mesh_faces=np.asarray(ctx.object_mesh.faces),
        feature_points=np.asarray(ctx.features.points),
        sphere_center=np.asarray(ctx.sphere_center, dtype=float),
        sphere_radius=float(scn.sphere.largest_radius),
        intrinsics={"fx": c.fx, "fy": c.fy, "cx": c.cx, "cy": c.cy, "width": c.width, "height": c.height},
        table=table.model_dump() if table.enabled else None,
        obstacles=[o.model_dump() for o in scn.environment.obstacles],
        robot_base=base,
        link_frames=frames,
        visible=visible,
        robot=ctx.robot,
        robot_meshes=ctx.robot.collision_meshes(),
        dropped_points=np.asarray(ctx.dropped_points, dtype=float).reshape(-1, 3),
        radius_range=scn.sphere.radius_range,
    )
