"""The inputs the fuzz campaign (benchmarks/fuzz_campaign.py) found crashing or hanging the process,
each reduced to a few lines: each is now refused with a ValueError naming the file, or (the URDF
joint limit) gives a result. Each runs in a subprocess with a time limit, so that a regression is a
failing test, not a crashed or hung pytest. Their well-formed neighbours still load."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from sensorplan.kinematics import data_path

PLY_HEAD = (
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\nproperty float z\n"
    "element face 1\nproperty list uchar int vertex_indices\n"
)
PLY_VERTICES = "0 0 0\n1 0 0\n0 1 0\n"
DAE = """<?xml version="1.0" encoding="utf-8"?>
<COLLADA xmlns="http://www.collada.org/2005/11/COLLADASchema" version="1.4.1">
  <library_geometries><geometry id="g"><mesh>
    <source id="p"><float_array id="pa" {count}>0 0 0 1 0 0 0 1 0</float_array>
      <technique_common><accessor source="#pa" count="3" stride="3">
        <param name="X" type="float"/><param name="Y" type="float"/><param name="Z" type="float"/>
      </accessor></technique_common></source>
    <vertices id="v"><input semantic="POSITION" source="#p"/></vertices>
    <triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>{indices}</p></triangles>
  </mesh></geometry></library_geometries>
  <library_visual_scenes><visual_scene id="s"><node id="n"><instance_geometry url="#g"/></node></visual_scene>
  </library_visual_scenes>
  <scene><instance_visual_scene url="#s"/></scene>
</COLLADA>
"""
GOOD_DAE = DAE.format(count='count="9"', indices="0 1 2")

MESHES = {
    "ply-face-of-no-vertex.ply": PLY_HEAD + "end_header\n" + PLY_VERTICES + "0\n",
    "ply-no-end-header.ply": PLY_HEAD + PLY_VERTICES + "3 0 1 2\n",
    "ply-end-header-ends-a-line.ply": PLY_HEAD.replace("vertex_indices\n", "vertex_end_header\n") + PLY_VERTICES,
    "ply-huge-list-length.ply": PLY_HEAD + "end_header\n" + PLY_VERTICES + "999999999999999999999999 0 1 2\n",
    "dae-float-array-without-count.dae": DAE.format(count='abc="9"', indices="0 1 2"),
    "dae-float-index.dae": DAE.format(count='count="9"', indices="0 1e308 2"),
    "dae-stray-byte.dae": DAE.format(count='count="9"', indices="0 1 \u00ff 2"),
}


def _outcome(code: str, timeout: float = 60.0) -> str:
    proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=timeout)
    assert proc.returncode == 0, f"the process died: status {proc.returncode}: {proc.stderr[-500:]}"
    return proc.stdout.strip()


def _load_mesh(path: Path) -> str:
    return _outcome(
        "import sensorplan as sp\n"
        f"try:\n    print('loaded', sp.Mesh.load({str(path)!r}).num_triangles)\n"
        "except ValueError as e:\n    print('refused', e)\n"
    )


@pytest.mark.parametrize("name", sorted(MESHES))
def test_a_damaged_mesh_is_refused(name: str, tmp_path: Path) -> None:
    path = tmp_path / name
    path.write_text(MESHES[name], encoding="utf-8")
    out = _load_mesh(path)
    assert out.startswith(f"refused {path}: cannot read the mesh"), out


@pytest.mark.parametrize(
    ("name", "text"), [("good.ply", PLY_HEAD + "end_header\n" + PLY_VERTICES + "3 0 1 2\n"), ("good.dae", GOOD_DAE)]
)
def test_their_well_formed_neighbours_load(name: str, text: str, tmp_path: Path) -> None:
    path = tmp_path / name
    path.write_text(text)
    assert _load_mesh(path) == "loaded 1"


def _load_urdf(path: Path) -> str:
    return _outcome(
        "import numpy as np, sensorplan as sp\n"
        f"try:\n    r = sp.Robot.from_urdf({str(path)!r})\n"
        "    q = (r.lower + r.upper) / 2\n    r.ik(r.fk(q))\n    print('loaded', r.dof)\n"
        "except ValueError as e:\n    print('refused', e)\n"
    )


def test_a_percent_in_a_urdf_is_refused_outside_comments(tmp_path: Path) -> None:
    text = data_path("robots", "puma560.urdf").read_text()
    bad = tmp_path / "percent.urdf"
    bad.write_text(text.replace('xyz="0', 'xyz="%s%s%s%n%n 0', 1))
    out = _load_urdf(bad)
    assert out.startswith(f"refused {bad}: line "), out
    assert "'%'" in out
    fine = tmp_path / "comment.urdf"
    fine.write_text(text.replace("<robot", "<!-- 100% ours -->\n<robot", 1))
    assert _load_urdf(fine) == "loaded 6"


def test_a_joint_limit_of_1e19_rad_does_not_hang_the_ik(tmp_path: Path) -> None:
    text = data_path("robots", "puma560.urdf").read_text()
    path = tmp_path / "wide.urdf"
    head, sep, tail = text.partition('upper="')
    path.write_text(head + sep + "18446744073709551617" + tail[tail.index('"') :])
    out = _load_urdf(path)  # in time: the wrap into the limits no longer walks 1e19 rad
    assert out == "loaded 6" or out.startswith(f"refused {path}"), out
