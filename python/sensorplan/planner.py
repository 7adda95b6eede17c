"""Planning: a Scenario in, a Pareto front of sensing plans out (the paper's experiment, §5).

``plan(scenario)`` builds the C++ problem (robot, scene, viewing sphere, objectives, constraint
handling) from the scenario, runs NSGA-II on it in C++ (parallel, GIL released), and re-evaluates
the final population in detail to return the feasible non-dominated plans as a :class:`PlanResult`.
Python does no per-evaluation work.
"""

from __future__ import annotations

import functools
import hashlib
import json
import time
from collections.abc import Callable
from dataclasses import dataclass, field, replace
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from . import _core
from .evolution import non_dominated_sort, nsga2
from .kinematics import BUNDLED_BASE_LINK, BUNDLED_TIP_LINK, Robot
from .quality import normalised_hypervolume
from .scenario import InfeasibleScenario, Scenario, ScenarioError, is_file_path
from .scene import Box, Environment, Features, Mesh, RobotCollision, Scene, bundled_object
from .transforms import pose_matrix, rpy_rotation

__all__ = [
    "PlanResult",
    "PlanningContext",
    "build_problem",
    "check_reachable",
    "disabled_collisions",
    "plan",
    "robot_of",
]

#: Grid step (deg) of the pre-flight check of the viewing sphere.
PREFLIGHT_STEP = 5.0
#: Distances of the pre-flight grid (r_min to r_max) when the camera distance is free.
PREFLIGHT_DISTANCES = 3

#: Called after every generation: (generation, evaluations, feasible fraction, front F) -> stop?
ProgressCallback = Callable[[int, int, float, NDArray[np.float64]], Any]


@dataclass
class PlanningContext:
    """What the problem was built from, in the world frame."""

    scenario: Scenario
    robot: Robot
    scene: Scene
    settings: _core.PlanningSettings
    object_mesh: Mesh  # posed in the world
    features: Features  # posed in the world
    sphere_center: NDArray[np.float64]
    base_pose: NDArray[np.float64]
    #: ``[network] unseeable = "drop"``: the scenario's features that no survey viewpoint sees, left out
    #: of the problem (indices among the scenario's features, and their points in the world)
    dropped: NDArray[np.int64] = field(default_factory=lambda: np.zeros(0, np.int64))
    dropped_points: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 3)))
    all_features: int = 0  # the scenario's features, dropped ones included (0: as many as ``features``)


def robot_of(scn: Scenario) -> Robot:
    """The scenario's robot: its chain, with the camera mount and body when the scenario gives them."""
    robot = _chain(scn)
    if scn.robot.ik != "auto":
        robot = robot.with_ik_solver(scn.robot.ik)
    mount, body = scn.camera.mount, scn.camera.body
    if mount is None and body is None:
        return robot
    try:
        return robot.with_camera_mount(
            np.eye(4) if mount is None else mount.matrix(),
            "" if mount is None else mount.parent,
            None if body is None else body.size,
            None if body is None else body.offset,
        )
    except ValueError as e:
        raise ScenarioError(f"{scn.source}: camera.mount: {e}") from None


def _chain(scn: Scenario) -> Robot:
    r = scn.robot
    if r.urdf:
        return Robot.from_urdf(r.urdf, r.base_link, r.tip_link, r.package_dirs)
    bundled = Robot.bundled(r.model)
    if not (r.base_link or r.tip_link):
        return bundled
    assert bundled.urdf_path is not None, "every bundled robot is a URDF"
    return Robot.from_urdf(bundled.urdf_path, r.base_link or BUNDLED_BASE_LINK, r.tip_link or BUNDLED_TIP_LINK)


def disabled_collisions(srdf: str | Path) -> list[tuple[str, str]]:
    """The link pairs of an SRDF's ``<disable_collisions link1=".." link2=".."/>`` elements."""
    import xml.etree.ElementTree as ET

    try:
        root = ET.parse(srdf).getroot()
    except ET.ParseError as e:
        raise ScenarioError(f"{srdf}: robot.srdf: malformed SRDF: {e}") from None
    pairs = []
    for k, el in enumerate(root.iter("disable_collisions")):
        a, b = el.get("link1"), el.get("link2")
        if not a or not b:
            raise ScenarioError(f"{srdf}: robot.srdf: <disable_collisions> number {k + 1} needs link1 and link2")
        pairs.append((a, b))
    return pairs


@functools.lru_cache(maxsize=8)
def _bundled_object(name: str) -> tuple[Mesh, Features]:
    """A bundled object, read once per process: its files are the package's, a Mesh and its Features
    are immutable, and the read (assimp in a child process) costs 20-30 ms of every plan otherwise."""
    return bundled_object(name)


@functools.lru_cache(maxsize=8)
def _posed_bundled_mesh(name: str, pose: bytes) -> Mesh:
    """A bundled object's mesh in the world, posed once per process and pose (the same arithmetic);
    the pose by its bytes, so poses differing only in a zero's sign are not taken for one another."""
    return _bundled_object(name)[0].transformed(np.frombuffer(pose, dtype=np.float64).reshape(4, 4))


def _object(scn: Scenario, environment: Environment) -> tuple[Mesh, Features]:
    o = scn.object
    bundled = not is_file_path(o.mesh)
    if not bundled:
        mesh = Mesh.load(o.mesh)
        features = None
    else:
        try:
            mesh, features = _bundled_object(o.mesh)
        except ValueError as e:
            raise ScenarioError(f"{scn.source}: object.mesh: {e}") from None
    pose = pose_matrix(o.pose.xyz, o.pose.rpy)
    if o.sample_features > 0:
        # Faces resting on the table or an obstacle cannot be seen: sampling leaves them out.
        resting: NDArray[np.bool_] = (
            _core.contact_faces(mesh.transformed(pose), environment)
            if o.contact_faces == "drop"
            else np.zeros(0, dtype=bool)
        )
        try:
            features = Features.sample(
                mesh, o.sample_features, o.feature_spacing, scn.nsga2.seed, [bool(b) for b in resting]
            )
        except ValueError as e:
            hint = (
                f" (the {int(np.sum(resting))} faces resting on the table or an obstacle are left out: "
                'lower object.feature_spacing, or object.contact_faces = "keep")'
                if np.any(resting)
                else " (lower object.feature_spacing)"
            )
            raise ScenarioError(f"{scn.source}: object.sample_features: {e}{hint}") from None
    elif o.features:
        features = Features.load(o.features)
    if features is None:
        raise ScenarioError(f"{scn.source}: object.features: a mesh file needs a features CSV or sample_features > 0")
    if bundled:
        posed = _posed_bundled_mesh(o.mesh, np.ascontiguousarray(pose, dtype=np.float64).tobytes())
    else:
        posed = mesh.transformed(pose)
    return posed, features.transformed(pose)


def _environment(scn: Scenario) -> Environment:
    t = scn.environment.table
    table = None
    if t.enabled:
        table = Box([t.center[0], t.center[1], t.height - t.thickness / 2], [t.size[0], t.size[1], t.thickness])
    obstacles = [Box(o.center, o.size, rpy_rotation(o.rpy)) for o in scn.environment.obstacles]
    return Environment(table_box=table, obstacles=obstacles)


def build_problem(scn: Scenario) -> tuple[_core.PlanningProblem, PlanningContext]:
    """The C++ planning problem of a scenario, and what it was built from."""
    robot = robot_of(scn)
    if len(scn.robot.home) != robot.dof:
        raise ScenarioError(
            f"{scn.source}: robot.home: {len(scn.robot.home)} values for a robot with {robot.dof} joints"
        )
    home = np.asarray(scn.robot.home, dtype=float)
    if not robot.within_limits(home):
        raise ScenarioError(f"{scn.source}: robot.home: outside the joint limits of {robot}")
    environment = _environment(scn)
    mesh, features = _object(scn, environment)
    scene = Scene(mesh, features, environment, scn.network.max_incidence, scn.network.image_margin)
    lo, hi = np.asarray(mesh.bounds)
    center = np.asarray(scn.sphere.center if scn.sphere.center else (np.asarray(lo) + np.asarray(hi)) / 2, float)
    base_pose = pose_matrix(scn.robot.base_pose.xyz, scn.robot.base_pose.rpy)

    s = _core.PlanningSettings()
    c = scn.camera
    s.cameras = scn.network.cameras
    s.intrinsics = _core.Intrinsics(c.fx, c.fy, c.cx, c.cy, c.width, c.height)
    s.sphere_center = center
    s.sphere_radius = scn.sphere.largest_radius
    if scn.sphere.radius_range:
        s.radius_min, s.radius_max = scn.sphere.radius_range
        s.radius_levels = PREFLIGHT_DISTANCES
    s.azimuth_lower, s.azimuth_upper = scn.sphere.azimuth
    s.elevation_lower, s.elevation_upper = scn.sphere.elevation
    s.min_views = scn.network.min_views
    s.min_coverage = scn.network.min_coverage
    s.coverage_objective = scn.objectives.coverage
    s.accuracy = scn.objectives.accuracy
    s.motion = scn.objectives.motion
    s.joint_weights = np.asarray(scn.objectives.joint_weights, dtype=float)
    s.order = scn.objectives.order
    s.handling = scn.constraints.handling
    s.penalty = scn.constraints.penalty
    s.repair_tries = scn.constraints.repair_tries
    s.repair = scn.constraints.repair
    s.repair_grid = PREFLIGHT_STEP
    s.repair_refinements = scn.constraints.repair_refinements
    s.write_back = float(scn.constraints.write_back)
    s.home = home
    s.base_pose = base_pose
    s.self_collision = scn.constraints.self_collision
    s.path_collision = scn.constraints.path_collisions
    s.path_resolution = scn.constraints.path_resolution
    if scn.robot.srdf:
        s.disabled_collisions = disabled_collisions(scn.robot.srdf)
    try:
        problem = _core.PlanningProblem(robot.native, scene, s)
    except ValueError as e:
        raise ScenarioError(f"{scn.source}: {e}") from None
    ctx = PlanningContext(scn, robot, scene, s, mesh, features, center, base_pose)
    if scn.network.unseeable == "drop":
        problem, ctx = _drop_unseeable(problem, ctx, environment)
    return problem, ctx


def _drop_unseeable(
    problem: _core.PlanningProblem, ctx: PlanningContext, environment: Environment
) -> tuple[_core.PlanningProblem, PlanningContext]:
    """``[network] unseeable = "drop"``: the problem again without the features that no valid viewpoint
    of the pre-flight survey sees (the survey :func:`check_reachable` makes), and the context saying
    which were left out (their indices among the scenario's features)."""
    scn = ctx.scenario
    seen_from = np.asarray(problem.survey(PREFLIGHT_STEP, 0)["seen_from"])
    kept = np.flatnonzero(seen_from > 0)
    if len(kept) == len(seen_from):
        return problem, ctx
    if len(kept) == 0:
        raise InfeasibleScenario(
            f"{scn.source}: network.unseeable: no feature is seen from any viewpoint of the sphere "
            f"(checked on a {PREFLIGHT_STEP:g}-degree grid), so none is left to plan for"
        )
    points, normals = np.asarray(ctx.features.points), np.asarray(ctx.features.normals)
    features = Features(points[kept], normals[kept])
    scene = Scene(ctx.object_mesh, features, environment, scn.network.max_incidence, scn.network.image_margin)
    problem = _core.PlanningProblem(ctx.robot.native, scene, ctx.settings)
    dropped = np.flatnonzero(seen_from == 0)
    return problem, replace(
        ctx, scene=scene, features=features, dropped=dropped, dropped_points=points[dropped], all_features=len(points)
    )


def check_reachable(
    problem: _core.PlanningProblem, ctx: PlanningContext, step: float = PREFLIGHT_STEP, threads: int = 0
) -> dict[str, Any]:
    """Fail early when the scenario cannot have a feasible plan: decodes a ``step``-degree grid of the
    viewing sphere from home (no repair) and raises :class:`InfeasibleScenario` when no grid viewpoint is
    valid, or when some feature is seen from none of them. Returns the survey."""
    survey = problem.survey(step, threads)
    source = ctx.scenario.source
    if survey["valid"] == 0:
        raise InfeasibleScenario(
            f"{source}: no viewpoint on the viewing sphere is reachable, collision-free and sees a "
            f"feature (checked on a {step:g}-degree grid of {survey['viewpoints']} viewpoints)"
        )
    unseen = np.flatnonzero(np.asarray(survey["seen_from"]) == 0)
    if len(unseen):
        j = int(unseen[0])
        x, y, z = np.asarray(ctx.features.points)[j]
        more = f" (and {len(unseen) - 1} more)" if len(unseen) > 1 else ""
        raise InfeasibleScenario(
            f"{source}: feature {j} ({x:.4g}, {y:.4g}, {z:.4g}) is seen from no viewpoint of the sphere "
            f"(checked on a {step:g}-degree grid){more}"
        )
    return dict(survey)


def _home_hint(ctx: PlanningContext) -> str:
    """Why no plan may be feasible although the survey found valid viewpoints: every plan's first leg
    starts at home, so with the path check on, an arm in collision at home fails every plan (a home
    meant for another robot, say). Looked at only once a run has failed."""
    s = ctx.settings
    if not s.path_collision:
        return ""
    pairs = [(str(a), str(b)) for a, b in s.disabled_collisions]
    self_collision: bool | list[tuple[str, str]] = (pairs or True) if s.self_collision else False
    check = RobotCollision(ctx.robot, ctx.scene, ctx.base_pose, self_collision=self_collision)
    contact = check.first_contact(np.asarray(s.home))
    if contact is None:
        return ""
    return (
        f"; the arm at robot.home collides ({contact['link']} with {contact['obstacle']}), so every path "
        "from home does: set robot.home to a collision-free configuration of this robot"
    )


@dataclass
class PlanResult:
    """The feasible non-dominated sensing plans of a run, sorted by f1 (most accurate first).

    k plans of n viewpoints: ``F`` (k, 2) = (f1 [m^2], f2 [the motion metric's unit]), or (k, 3) with
    f3 = 1 - coverage under ``[objectives] coverage``; ``coverage`` (k,) the fraction of the features
    seen by at least ``min_views`` cameras (f1 is over those); ``X`` (k, 2n) the genes, (k, 3n) with a
    free camera distance (``[sphere] radius = [r_min, r_max]``: alpha, beta, r per camera),
    ``viewpoints`` (k, n, 2) the evaluated (repaired) (alpha, beta) in degrees, ``distances`` (k, n)
    each camera's evaluated distance from the sphere's centre [m] (the radius on a fixed sphere),
    ``joints`` (k, n, dof), ``camera_poses`` (k, n, 4, 4) in the world, ``order`` (k, n) the visiting
    order, ``view_counts`` (k, m) per feature, ``covariances`` (k, m, 3, 3) per feature [m^2],
    ``repaired`` (k, n). ``history`` holds per generation the evaluations, the feasible fraction and
    the hypervolume of the feasible front (normalised by the final front, reference 1.1 in each objective).
    """

    scenario: Scenario
    context: PlanningContext
    F: NDArray[np.float64]
    X: NDArray[np.float64]
    viewpoints: NDArray[np.float64]
    joints: NDArray[np.float64]
    camera_poses: NDArray[np.float64]
    order: NDArray[np.int64]
    view_counts: NDArray[np.int64]
    covariances: NDArray[np.float64]
    repaired: NDArray[np.bool_]
    coverage: NDArray[np.float64]
    statistics: dict[str, Any]
    history: list[dict[str, float]]
    population: dict[str, NDArray[np.float64]] = field(repr=False)
    distances: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))

    def __len__(self) -> int:
        return len(self.F)

    def __repr__(self) -> str:
        s = self.statistics
        return (
            (
                f"PlanResult({len(self)} plans, f1 {self.F[:, 0].min():.3g}..{self.F[:, 0].max():.3g}, "
                f"f2 {self.F[:, 1].min():.3g}..{self.F[:, 1].max():.3g}, {s['evaluations']} evaluations, "
                f"{s['seconds']:.2f} s)"
            )
            if len(self)
            else "PlanResult(no feasible plan)"
        )

    def trajectory(self, i: int) -> dict[str, Any]:
        """Plan ``i`` as a JointTrajectory-like dict: ``joint_names``, ``points`` (home, then every
        view in visiting order, with ``positions`` and ``time_from_start`` from the velocity limits)
        and ``views`` (the camera pose and the features each view sees); see
        :mod:`sensorplan.trajectory`."""
        from .trajectory import joint_trajectory

        if not 0 <= i < len(self):
            raise IndexError(f"plan {i} out of range: the front has {len(self)} plans")
        ctx, c = self.context, self.scenario.camera
        K = np.array([[c.fx, 0.0, c.cx], [0.0, c.fy, c.cy], [0.0, 0.0, 1.0]])
        visible, _ = ctx.scene.visibility(self.camera_poses[i], K, c.width, c.height)
        home = np.asarray(self.scenario.robot.home, dtype=float)
        plan = {"index": i, "f1": float(self.F[i, 0]), "f2": float(self.F[i, 1])}
        return joint_trajectory(
            ctx.robot,
            home,
            self.joints[i],
            self.order[i],
            self.camera_poses[i],
            np.asarray(visible),
            self.viewpoints[i],
            plan,
            self.distances[i] if self.scenario.sphere.radius_range else None,
        )

    def pick(self, count: int = 6) -> list[int]:
        """Indices of ``count`` plans along the front like the paper's A-F (Fig. 2, 3): the two
        extremes and plans evenly spaced between them by arc length on the normalised front.

        With three objectives (coverage) the front is a surface and has no arc: the most accurate plan
        first, then each time the plan farthest (Euclidean, in the normalised objectives) from those
        already chosen, the first in front order on a tie; so the extremes of every objective come
        early and the rest spread over the surface."""
        k = len(self)
        if k <= count:
            return list(range(k))
        lo, hi = self.F.min(axis=0), self.F.max(axis=0)
        G = (self.F - lo) / np.where(hi > lo, hi - lo, 1.0)
        if G.shape[1] > 2:
            picked = [0]
            nearest = np.linalg.norm(G - G[0], axis=1)
            while len(picked) < count:
                far = int(np.argmax(nearest))
                picked.append(far)
                nearest = np.minimum(nearest, np.linalg.norm(G - G[far], axis=1))
            return sorted(picked)
        arc = np.concatenate([[0.0], np.cumsum(np.linalg.norm(np.diff(G, axis=0), axis=1))])
        chosen: list[int] = []
        for target in np.linspace(0.0, arc[-1], count):
            for i in np.argsort(np.abs(arc - target), kind="stable"):
                if int(i) not in chosen:
                    chosen.append(int(i))
                    break
        return sorted(chosen)


def _scenario_tag(scn: Scenario) -> str:
    """A fingerprint of everything that defines the problem (not the run's length or seed)."""
    d = scn.to_dict()
    d.pop("nsga2", None)
    d.pop("name", None)
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()[:16]


def _feasible(F: NDArray[np.float64], violations: NDArray[np.float64], scn: Scenario) -> NDArray[np.bool_]:
    """Plans meeting data sufficiency. Under the paper's penalty handling the engine sees no
    violation, and a violating plan is recognised by its penalty objective values."""
    feasible: NDArray[np.bool_]
    if scn.constraints.handling == "penalty":
        feasible = ~np.all(np.asarray(F)[:, :2] == scn.constraints.penalty, axis=1)
    else:
        feasible = np.asarray(violations) == 0
    return feasible


def plan(
    scenario: Scenario | None = None,
    seed: int | None = None,
    callback: ProgressCallback | None = None,
    *,
    threads: int = 0,
    generations: int | None = None,
    population: int | None = None,
    time_limit: float | None = None,
    checkpoint_path: str | Path | None = None,
    checkpoint_every: int = 0,
    resume: bool = False,
) -> PlanResult:
    """Plan the scenario (default: the paper's experiment) and return its Pareto front.

    ``seed``, ``generations``, ``population`` and ``time_limit`` override the scenario's ``[nsga2]``
    values. ``time_limit`` (seconds, 0: none) counts from the start of this call (building the
    problem and the pre-flight survey included; the detailed evaluation of the final front comes
    after it): the run stops after the last generation that ends within it, ``generations`` staying
    an upper bound. Such a run depends on the machine's speed: ``result.statistics["generations"]``
    says how many were run, and planning again with ``generations`` set to it (and no time limit)
    gives the same front.
    ``callback(generation, evaluations, feasible_fraction, front_F)`` runs after every generation;
    a truthy return stops the run. The result is the same for any ``threads``.

    Raises :class:`InfeasibleScenario` when the scenario has no feasible plan: before the run when the
    pre-flight survey (:func:`check_reachable`) refuses it, after it when no plan meets data sufficiency.
    """
    scn = scenario if scenario is not None else Scenario.default()
    given = {"seed": seed, "generations": generations, "population": population, "time_limit": time_limit}
    overrides = {k: v for k, v in given.items() if v is not None}
    if overrides:
        scn = scn.with_overrides(nsga2=overrides)
    started = time.perf_counter()
    problem, ctx = build_problem(scn)
    n = scn.network.cameras
    check_reachable(problem, ctx, threads=threads)

    def on_generation(generation: int, X: Any, F: Any, violations: Any, evaluations: int) -> bool:
        if callback is None:
            return False
        feasible = _feasible(F, violations, scn)
        return bool(callback(generation, evaluations, float(feasible.mean()), np.asarray(F)[feasible]))

    g = scn.nsga2
    run = nsga2(
        problem,
        pop_size=g.population,
        generations=g.generations,
        seed=g.seed,
        crossover_prob=g.crossover_prob,
        crossover_eta=g.crossover_eta,
        mutation_prob=g.mutation_prob,
        mutation_eta=g.mutation_eta,
        callback=on_generation if callback is not None else None,  # none: no arrays made per generation
        threads=threads,
        record_history=True,
        checkpoint_path=checkpoint_path,
        checkpoint_every=checkpoint_every,
        resume=resume,
        checkpoint_tag=_scenario_tag(scn),
        # What is left of the limit after building and surveying (the engine's own clock starts now);
        # a limit already spent still runs the initial population.
        initial=problem.survey_seeds(g.survey_seed_count, g.seed, ladder=g.survey_ladder)
        if g.survey_seed_count
        else None,
        eliminate_duplicates=g.eliminate_duplicates,
        time_limit=max(g.time_limit - (time.perf_counter() - started), 1e-9) if g.time_limit > 0 else 0.0,
    )
    seconds = time.perf_counter() - started

    # The final front: the feasible (by data sufficiency, whatever the handling) non-dominated plans,
    # one per distinct objective vector, evaluated in detail.
    details = [problem.evaluate_plan(x) for x in run.X]
    feasible = np.array([d["feasible"] for d in details], dtype=bool)
    candidates = np.flatnonzero(feasible)
    rank = non_dominated_sort(run.F[candidates]) if len(candidates) else np.zeros(0, int)
    front = candidates[rank == 0]
    _, first = np.unique(run.F[front], axis=0, return_index=True)
    front = front[np.sort(first)]
    front = front[np.lexsort((run.F[front, 1], run.F[front, 0]))]
    if len(front) == 0:
        share = "every feature" if scn.network.min_coverage >= 1 else f"{scn.network.min_coverage:.0%} of the features"
        raise InfeasibleScenario(
            f"{scn.source}: no plan meets data sufficiency ({share} seen by network.min_views = "
            f"{scn.network.min_views} cameras) after {g.generations} generations; check the viewing sphere, "
            f"the obstacles and the features (or lower network.min_coverage){_home_hint(ctx)}"
        )
    chosen = [details[i] for i in front]

    dof = ctx.robot.dof
    m = len(ctx.features)
    k = len(front)

    def stack(key: str, shape: tuple[int, ...], dtype: Any = float) -> NDArray[Any]:
        out = np.zeros((k, n, *shape), dtype=dtype)
        for a, d in enumerate(chosen):
            for b, v in enumerate(d["viewpoints"]):
                out[a, b] = v[key]
        return out

    viewpoints = np.zeros((k, n, 2))
    for a, d in enumerate(chosen):
        viewpoints[a] = [[v["alpha"], v["beta"]] for v in d["viewpoints"]]

    F_front = run.F[front]
    lo, hi = F_front.min(axis=0), F_front.max(axis=0)
    history = []
    for h in run.history:
        ok = _feasible(h.F, h.violations, scn)
        hv = normalised_hypervolume(h.F[ok], lo, hi)
        history.append(
            {
                "generation": h.generation,
                "evaluations": h.evaluations,
                "feasible_fraction": float(ok.mean()),
                "hypervolume": hv,
            }
        )

    stats = dict(problem.statistics())
    stats.update(
        {
            "seconds": seconds,
            "generations": run.generations,
            "stopped_by": run.stopped_by,
            "threads": threads,
            "front_size": k,
            "population": g.population,
            "seed": g.seed,
            "engine_seconds": run.timings,
        }
    )
    return PlanResult(
        scenario=scn,
        context=ctx,
        F=F_front,
        X=run.X[front],
        viewpoints=viewpoints,
        joints=stack("joints", (dof,)),
        camera_poses=stack("camera_pose", (4, 4)),
        order=np.array([d["order"] for d in chosen], dtype=np.int64).reshape(k, n),
        view_counts=np.array([d["view_counts"] for d in chosen], dtype=np.int64).reshape(k, m),
        covariances=np.array([d["covariances"] for d in chosen]).reshape(k, m, 3, 3),
        repaired=stack("repaired", (), bool),
        coverage=np.array([d["coverage"] for d in chosen], dtype=float),
        statistics=stats,
        history=history,
        population={"X": run.X, "F": run.F, "violations": run.violations},
        distances=stack("distance", ()),
    )
