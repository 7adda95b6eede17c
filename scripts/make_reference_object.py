#!/usr/bin/env python3
"""Generates the bundled reference object: the paper's "complex three dimensional object".

An L-bracket machined from one block: a base plate with a pocket milled into its top, an upright wall
at one end and a step down at the other. The part is a piecewise-constant height field over a 1 cm
grid of its footprint, so its surface is built cell by cell: a top and a bottom quad per cell, and
vertical walls wherever neighbouring cells differ in height, split at every height level in use so
that no vertex lies inside another triangle's edge (the mesh is closed and manifold).

The part is designed in centimetre steps and written scaled by SCALE = 0.8 (0.192 x 0.128 x 0.16 m), so
that the whole part fits the image, with margin, from every point of the paper scenario's viewing
sphere (radius 0.45 m, 640 x 480 pixels, f = 800 px).

The target features sit on faces whose normals all lie within 80 degrees of one direction (up and
toward +x, -y), so that every feature can be seen from one region of the viewing sphere; the upright
wall and the pocket hide many of them from other directions (self-occlusion).

Writes python/sensorplan/data/objects/bracket.obj (metres, z up, the bottom on z = 0, the footprint
centred on the origin) and bracket_features.csv (x, y, z, nx, ny, nz). Only numpy is needed.

    python scripts/make_reference_object.py [--out DIR]
"""

from __future__ import annotations

import argparse
from pathlib import Path

import numpy as np

SCALE = 0.8  # written size / design size; the design's lengths below are in metres before scaling
CELL = 0.01  # grid step of the footprint
NX, NY = 24, 16  # cells: the footprint is 0.24 x 0.16
X0, Y0 = -0.12, -0.08  # footprint corner, so that the footprint is centred on the origin

UPRIGHT_TOP = 0.20  # the L's upright wall: cells 0..3 in x (x in [-0.12, -0.08])
BASE_TOP = 0.05  # the base plate: cells 4..16 (x in [-0.08, 0.05])
STEP_TOP = 0.025  # the step down: cells 17..23 (x in [0.05, 0.12])
POCKET_FLOOR = 0.02  # the pocket: x in [-0.04, 0.01], y in [-0.03, 0.03]


def heights() -> np.ndarray:
    h = np.empty((NX, NY))
    h[0:4, :] = UPRIGHT_TOP
    h[4:17, :] = BASE_TOP
    h[17:24, :] = STEP_TOP
    h[8:13, 5:11] = POCKET_FLOOR
    return h


def height_field_mesh(h: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """A closed triangle mesh of the solid {0 <= z <= h(x, y)} over the grid, outward normals."""
    levels = np.unique(np.concatenate([[0.0], h.ravel()]))
    level_of = {float(v): k for k, v in enumerate(levels)}
    index: dict[tuple[int, int, int], int] = {}
    vertices: list[tuple[float, float, float]] = []
    faces: list[tuple[int, int, int]] = []

    def vertex(ix: int, iy: int, k: int) -> int:
        key = (ix, iy, k)
        if key not in index:
            index[key] = len(vertices)
            vertices.append((X0 + ix * CELL, Y0 + iy * CELL, float(levels[k])))
        return index[key]

    def quad(a: int, b: int, c: int, d: int) -> None:  # counter-clockwise seen from outside
        faces.append((a, b, c))
        faces.append((a, c, d))

    for i in range(NX):
        for j in range(NY):
            top = level_of[float(h[i, j])]
            quad(vertex(i, j, top), vertex(i + 1, j, top), vertex(i + 1, j + 1, top), vertex(i, j + 1, top))
            quad(vertex(i, j, 0), vertex(i, j + 1, 0), vertex(i + 1, j + 1, 0), vertex(i + 1, j, 0))
            # Walls toward each lower neighbour (outside the footprint counts as height 0), with the
            # edge's end points p, q ordered so that (q - p) x z is the outward normal.
            for di, dj, p, q in (
                (1, 0, (i + 1, j), (i + 1, j + 1)),
                (-1, 0, (i, j + 1), (i, j)),
                (0, 1, (i + 1, j + 1), (i, j + 1)),
                (0, -1, (i, j), (i + 1, j)),
            ):
                ni, nj = i + di, j + dj
                outside = not (0 <= ni < NX and 0 <= nj < NY)
                low = 0 if outside else level_of[float(h[ni, nj])]
                for k in range(low, top):
                    quad(vertex(*p, k), vertex(*q, k), vertex(*q, k + 1), vertex(*p, k + 1))
    return np.array(vertices), np.array(faces, dtype=np.int64)


def features() -> np.ndarray:
    """About 40 target features (x, y, z, nx, ny, nz), inset from the edges of their faces."""
    rows: list[tuple[float, ...]] = []

    def face(points: list[tuple[float, float, float]], normal: tuple[float, float, float]) -> None:
        rows.extend((*p, *normal) for p in points)

    up, plus_x, minus_y = (0.0, 0.0, 1.0), (1.0, 0.0, 0.0), (0.0, -1.0, 0.0)
    face([(-0.10, y, UPRIGHT_TOP) for y in (-0.05, 0.0, 0.05)], up)  # top of the upright
    face([(-0.08, y, z) for y in (-0.05, 0.04) for z in (0.07, 0.12, 0.17)], plus_x)  # its inner face
    face([(-0.10, -0.08, z) for z in (0.03, 0.10, 0.17)], minus_y)  # its front face
    face(
        [
            (x, y, BASE_TOP)
            for x, y in (
                (-0.065, -0.055),
                (-0.065, 0.0),
                (-0.065, 0.055),
                (-0.02, -0.06),
                (-0.02, 0.06),
                (0.03, -0.055),
                (0.03, 0.0),
                (0.03, 0.055),
            )
        ],
        up,
    )
    face([(x, -0.08, 0.025) for x in (-0.06, -0.02, 0.02, 0.04)], minus_y)  # front face of the base
    # The pocket floor, toward its far corner (-x, +y): seen over the near walls from up, +x and -y.
    face([(x, y, POCKET_FLOOR) for x in (-0.03, -0.015) for y in (0.005, 0.02)], up)
    face([(-0.04, y, 0.035) for y in (-0.015, 0.015)], plus_x)  # pocket wall facing +x
    face([(x, 0.03, 0.035) for x in (-0.025, -0.005)], minus_y)  # pocket wall facing -y
    face([(0.05, y, 0.0375) for y in (-0.05, 0.0, 0.05)], plus_x)  # the riser of the step
    face([(x, y, STEP_TOP) for x in (0.075, 0.105) for y in (-0.04, 0.04)], up)  # top of the step
    face([(x, -0.08, 0.0125) for x in (0.07, 0.10)], minus_y)  # front face of the step
    return np.array(rows)


def write_obj(path: Path, vertices: np.ndarray, faces: np.ndarray) -> None:
    with path.open("w") as out:
        out.write("# sensorplan reference object: machined L-bracket (scripts/make_reference_object.py)\n")
        out.write("# metres, z up\n")
        for v in vertices:
            out.write(f"v {v[0]:.6f} {v[1]:.6f} {v[2]:.6f}\n")
        for f in faces + 1:
            out.write(f"f {f[0]} {f[1]} {f[2]}\n")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    default_out = Path(__file__).resolve().parents[1] / "python" / "sensorplan" / "data" / "objects"
    parser.add_argument("--out", type=Path, default=default_out)
    out = parser.parse_args().out
    out.mkdir(parents=True, exist_ok=True)
    vertices, faces = height_field_mesh(heights())
    targets = features()
    targets[:, :3] *= SCALE
    write_obj(out / "bracket.obj", SCALE * vertices, faces)
    np.savetxt(out / "bracket_features.csv", targets, delimiter=",", fmt="%.6f", header="x,y,z,nx,ny,nz", comments="")
    print(f"{out / 'bracket.obj'}: {len(vertices)} vertices, {len(faces)} triangles; {len(targets)} features")


if __name__ == "__main__":
    main()
