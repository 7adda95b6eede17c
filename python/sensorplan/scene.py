"""The scene of the local restrictions (paper §4.2): object mesh, features, environment, visibility.

The classes are the C++ core's (``sensorplan._core``); this module adds the bundled objects.
"""

from __future__ import annotations

from collections.abc import Sequence
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core
from ._core import Box, Environment, Features, Mesh, Scene

if TYPE_CHECKING:
    from .kinematics import Robot

__all__ = [
    "OBJECTS_DIR",
    "Box",
    "Environment",
    "Features",
    "Mesh",
    "RobotCollision",
    "Scene",
    "bundled_object",
    "bundled_objects",
]

#: Directory of the bundled objects: ``<name>.obj`` and ``<name>_features.csv`` for each.
OBJECTS_DIR = Path(__file__).resolve().parent / "data" / "objects"


def bundled_objects() -> list[str]:
    """Names of the bundled objects."""
    return sorted(p.stem for p in OBJECTS_DIR.glob("*.obj"))


def bundled_object(name: str = "bracket") -> tuple[Mesh, Features]:
    """The mesh and the target features of a bundled object.

    ``"bracket"`` is the reference object: a machined L-bracket (0.192 x 0.128 x 0.16 m, bottom on
    z = 0, footprint centred on the origin) with 41 features, made by
    ``scripts/make_reference_object.py``.
    """
    mesh_path = OBJECTS_DIR / f"{name}.obj"
    if not mesh_path.is_file():
        raise ValueError(f"unknown bundled object {name!r}; available: {', '.join(bundled_objects())}")
    return Mesh.load(mesh_path), Features.load(OBJECTS_DIR / f"{name}_features.csv")


class RobotCollision:
    """The robot's collision shapes (from its URDF) against the scene's object and environment (FCL).

    Parameters
    ----------
    robot : Robot
        Its collision shapes are posed by forward kinematics at each configuration.
    scene : Scene
        The object and the environment, in the world frame.
    base_pose : (4, 4) array, optional
        The robot base in the world; identity by default.
    table_contact_links : sequence of int
        Links (indices into ``robot.link_names``) that may touch the table: the base stands on it.
        Their contacts with the object and the obstacles still count.
    self_collision : bool or sequence of (link, link)
        Also check the arm against itself: True samples which link pairs to check (adjacent ones
        never; pairs in contact in all or none of 2000 random configurations skipped, as MoveIt's
        setup assistant); a sequence of link-name pairs (an SRDF's ``<disable_collisions>``) skips
        those and adjacent ones instead. :attr:`self_collision_matrix` tells which pairs are checked.
    """

    def __init__(
        self,
        robot: Robot,
        scene: Scene,
        base_pose: ArrayLike | None = None,
        table_contact_links: Sequence[int] = (0,),
        self_collision: bool | Sequence[tuple[str, str]] = False,
    ) -> None:
        pose = np.eye(4) if base_pose is None else np.asarray(base_pose, dtype=float)
        self._core = _core._RobotCollision(robot.native, scene, pose, [int(k) for k in table_contact_links])
        self.self_collision_matrix: dict[str, Any] | None = None
        if self_collision is True:
            self.self_collision_matrix = self._core.enable_self_collision()
        elif self_collision is not False:
            pairs = [(str(a), str(b)) for a, b in self_collision]
            self.self_collision_matrix = self._core.enable_self_collision(disabled=pairs, sample=False)

    def path_collides(self, qa: ArrayLike, qb: ArrayLike, resolution: float = 0.005) -> bool:
        """Whether the straight joint path from ``qa`` to ``qb`` collides, checked so that no point of
        the arm moves more than ``resolution`` metres between two checks (or proved free in between)."""
        return bool(self.path_check(qa, qb, resolution)["collides"])

    def path_check(self, qa: ArrayLike, qb: ArrayLike, resolution: float = 0.005) -> dict[str, Any]:
        """The path check of :meth:`path_collides` with its counts: ``collides``; ``strides`` n (the
        path is judged at t = k / n, k = 0 .. n, exactly as the exact check would judge those
        configurations); ``samples`` (grid points visited), ``exact_checks`` (exact FCL tests of one
        shape or self pair) and ``distance_queries`` (FCL distances between convex proxies)."""
        hit, samples, exact, strides, distances = self._core.path_collides(
            np.asarray(qa, dtype=float), np.asarray(qb, dtype=float), resolution
        )
        return {
            "collides": bool(hit),
            "strides": int(strides),
            "samples": int(samples),
            "exact_checks": int(exact),
            "distance_queries": int(distances),
        }

    @property
    def num_shapes(self) -> int:
        """Number of collision shapes of the robot."""
        return int(self._core.num_shapes)

    def in_collision(self, q: ArrayLike, threads: int = 0) -> bool | NDArray[np.bool_]:
        """Whether configuration ``q`` (dof,) collides; for ``q`` of shape (k, dof), a (k,) array
        computed in parallel on ``threads`` threads (0: all)."""
        q = np.asarray(q, dtype=float)
        if q.ndim == 2:
            return self._core.in_collision_batch(q, threads)
        return bool(self._core.in_collision(q))

    def first_contact(self, q: ArrayLike) -> dict[str, int | str] | None:
        """The first contact found at ``q``: ``{"shape": k, "link": name, "obstacle": "object" |
        "table" | "obstacle <k>"}``, or None when clear."""
        return self._core.first_contact(np.asarray(q, dtype=float))

    def in_collision_frames(self, frames: ArrayLike) -> bool:
        """Whether the robot collides with its links at ``frames`` (links, 4, 4), in the base frame
        (as ``Robot.link_frames`` gives them)."""
        return bool(self._core.in_collision_frames(np.asarray(frames, dtype=float)))
