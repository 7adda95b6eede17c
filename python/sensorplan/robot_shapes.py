"""Shapes as triangles for drawing: the URDF primitives (box, cylinder, sphere) and the arm as one mesh.

The arm is the core's own collision geometry (:meth:`Robot.collision_meshes`: the shapes the
collision checks use, meshes resolved through ``package://`` and the camera body included), so what
the figures and the report draw is what the planner checks. Posed by FK (``Robot.link_frames``).
A robot given as a DH table has no shapes: :func:`link_shapes` returns None and the report draws the
chain of link frames.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numpy.typing import NDArray

__all__ = ["LinkShapes", "box_mesh", "cylinder_mesh", "link_shapes", "sphere_mesh"]

#: Facets around a cylinder or a sphere: enough to read as round, few enough to keep the page small.
SEGMENTS = 16


@dataclass
class LinkShapes:
    """Triangles of the arm: vertices in the frame of the link they belong to."""

    vertices: NDArray[np.float64]  # (v, 3) in the link frame
    link: NDArray[np.int64]  # (v,) index into Robot.link_names of each vertex's link
    faces: NDArray[np.int64]  # (f, 3)
    source: str  # which of the robot's shapes: "collision"


def box_mesh(size: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A box of edge lengths ``size`` centred at the origin: 8 vertices, 12 outward triangles."""
    signs = np.array([[x, y, z] for x in (-1, 1) for y in (-1, 1) for z in (-1, 1)], dtype=float)
    quads = [[0, 1, 3, 2], [4, 6, 7, 5], [0, 4, 5, 1], [2, 3, 7, 6], [0, 2, 6, 4], [1, 5, 7, 3]]
    faces = np.array([t for a, b, c, d in quads for t in ((a, b, c), (a, c, d))], dtype=np.int64)
    return signs * np.asarray(size, dtype=float) / 2, faces


def cylinder_mesh(radius: float, length: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A closed cylinder about z centred at the origin (as URDF's ``<cylinder>``)."""
    t = np.linspace(0, 2 * np.pi, SEGMENTS, endpoint=False)
    ring = np.c_[radius * np.cos(t), radius * np.sin(t)]
    h = length / 2
    V = np.vstack([np.c_[ring, np.full(SEGMENTS, -h)], np.c_[ring, np.full(SEGMENTS, h)], [[0, 0, -h], [0, 0, h]]])
    s = np.arange(SEGMENTS)
    n = (s + 1) % SEGMENTS
    bottom, top = 2 * SEGMENTS, 2 * SEGMENTS + 1
    faces = np.vstack(
        [
            np.c_[s, n, n + SEGMENTS],
            np.c_[s, n + SEGMENTS, s + SEGMENTS],
            np.c_[np.full(SEGMENTS, bottom), n, s],
            np.c_[np.full(SEGMENTS, top), s + SEGMENTS, n + SEGMENTS],
        ]
    )
    return V, faces.astype(np.int64)


def sphere_mesh(radius: float) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """A UV sphere centred at the origin."""
    rings = SEGMENTS // 2
    el = np.linspace(-np.pi / 2, np.pi / 2, rings + 1)[1:-1]
    az = np.linspace(0, 2 * np.pi, SEGMENTS, endpoint=False)
    E, A = np.meshgrid(el, az, indexing="ij")
    V = radius * np.c_[(np.cos(E) * np.cos(A)).ravel(), (np.cos(E) * np.sin(A)).ravel(), np.sin(E).ravel()]
    V = np.vstack([V, [[0, 0, -radius], [0, 0, radius]]])
    south, north = len(V) - 2, len(V) - 1
    faces = []
    for r in range(rings - 2):
        for s in range(SEGMENTS):
            a, b = r * SEGMENTS + s, r * SEGMENTS + (s + 1) % SEGMENTS
            faces += [(a, b, b + SEGMENTS), (a, b + SEGMENTS, a + SEGMENTS)]
    last = (rings - 2) * SEGMENTS
    for s in range(SEGMENTS):
        faces += [(south, (s + 1) % SEGMENTS, s), (north, last + s, last + (s + 1) % SEGMENTS)]
    return V, np.array(faces, dtype=np.int64)


def link_shapes(meshes: list[tuple[int, NDArray[np.float64], NDArray[np.int64]]]) -> LinkShapes | None:
    """The arm's triangles as one mesh, from :meth:`Robot.collision_meshes` (the core's collision
    shapes, package:// and mounted camera body resolved as the checks see them); None without shapes
    (a robot given as a DH table)."""
    if not meshes:
        return None
    offsets = np.cumsum([0] + [len(V) for _, V, _ in meshes])
    return LinkShapes(
        vertices=np.vstack([V for _, V, _ in meshes]),
        link=np.concatenate([np.full(len(V), i, dtype=np.int64) for i, V, _ in meshes]),
        faces=np.vstack([F + o for (_, _, F), o in zip(meshes, offsets[:-1], strict=True)]),
        source="collision",
    )
