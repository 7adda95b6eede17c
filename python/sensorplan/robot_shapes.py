"""The arm's shapes for drawing: each link's geometry from the robot's URDF, as triangles in the link frame.

The core checks collisions against the URDF's ``<collision>`` shapes but does not hand them out, so
the drawing reads them from the same file: per link of the chain (``Robot.link_names``), its
``<visual>`` geometry where the link has one (a robot's own meshes), else its ``<collision>`` geometry
(boxes, cylinders, spheres, meshes), each placed by its ``<origin>``. Posed by FK
(``Robot.link_frames``), they are the arm as the planner sees it. A robot without a URDF (a DH table)
has no shapes: :func:`link_shapes` returns None and the report draws the chain of link frames.
"""

from __future__ import annotations

import xml.etree.ElementTree as ET
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from numpy.typing import NDArray

from .transforms import pose_matrix

__all__ = ["LinkShapes", "box_mesh", "cylinder_mesh", "link_shapes", "sphere_mesh"]

#: Facets around a cylinder or a sphere: enough to read as round, few enough to keep the page small.
SEGMENTS = 16


@dataclass
class LinkShapes:
    """Triangles of the arm: vertices in the frame of the link they belong to."""

    vertices: NDArray[np.float64]  # (v, 3) in the link frame
    link: NDArray[np.int64]  # (v,) index into Robot.link_names of each vertex's link
    faces: NDArray[np.int64]  # (f, 3)
    source: str  # "visual", "collision" or "visual and collision": what the URDF gave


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


def _resolve(filename: str, urdf: Path) -> Path:
    """A mesh file named in the URDF: relative to the URDF's folder, or package://pkg/... searched for
    in the folders above it."""
    if filename.startswith("file://"):
        return Path(filename[len("file://") :])
    if filename.startswith("package://"):
        package, _, rest = filename[len("package://") :].partition("/")
        for folder in [urdf.parent, *urdf.parents]:
            for candidate in (folder / package / rest, folder / rest):
                if candidate.is_file():
                    return candidate
        return urdf.parent / rest
    return urdf.parent / filename


def _geometry(element: ET.Element, urdf: Path) -> tuple[NDArray[np.float64], NDArray[np.int64]] | None:
    """The triangles of one ``<visual>`` or ``<collision>`` element, placed by its origin; None if
    it has no geometry this module draws (or its mesh file cannot be read)."""
    g = element.find("geometry")
    if g is None or len(g) == 0:
        return None
    shape = g[0]
    try:
        if shape.tag == "box":
            V, T = box_mesh(np.array(shape.get("size", "0 0 0").split(), dtype=float))
        elif shape.tag == "cylinder":
            V, T = cylinder_mesh(float(shape.get("radius", 0)), float(shape.get("length", 0)))
        elif shape.tag == "sphere":
            V, T = sphere_mesh(float(shape.get("radius", 0)))
        elif shape.tag == "mesh":
            from ._core import Mesh

            scale = np.array((shape.get("scale") or "1 1 1").split(), dtype=float)
            mesh = Mesh.load(str(_resolve(shape.get("filename", ""), urdf)), scale)
            V, T = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)
        else:
            return None
    except (ValueError, OSError, RuntimeError):
        return None
    origin = element.find("origin")
    xyz = (origin.get("xyz") if origin is not None else None) or "0 0 0"
    rpy = (origin.get("rpy") if origin is not None else None) or "0 0 0"
    M = pose_matrix(xyz.split(), rpy.split())
    return V @ M[:3, :3].T + M[:3, 3], T


def link_shapes(urdf: Path | None, link_names: list[str]) -> LinkShapes | None:
    """The shapes of the chain's links read from ``urdf`` (visual where given, else collision); None
    without a URDF or when no link of the chain has a shape."""
    if urdf is None or not Path(urdf).is_file():
        return None
    try:
        root = ET.parse(urdf).getroot()
    except ET.ParseError:
        return None
    links = {e.get("name"): e for e in root.iter("link")}
    parts: list[tuple[int, NDArray[np.float64], NDArray[np.int64]]] = []
    used = set()
    for index, name in enumerate(link_names):
        link = links.get(name)
        if link is None:
            continue
        for kind in ("visual", "collision"):
            shapes = [s for s in (_geometry(e, Path(urdf)) for e in link.findall(kind)) if s is not None]
            if shapes:
                parts += [(index, V, T) for V, T in shapes]
                used.add(kind)
                break
    if not parts:
        return None
    offsets = np.cumsum([0] + [len(V) for _, V, _ in parts])
    return LinkShapes(
        vertices=np.vstack([V for _, V, _ in parts]),
        link=np.concatenate([np.full(len(V), i, dtype=np.int64) for i, V, _ in parts]),
        faces=np.vstack([T + o for (_, _, T), o in zip(parts, offsets, strict=False)]),
        source=" and ".join(k for k in ("visual", "collision") if k in used),
    )
