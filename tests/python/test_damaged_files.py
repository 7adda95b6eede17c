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
#: The same triangle, its primitives element given whole ("{input}" for the vertex input).
DAE_PRIMITIVES = DAE.replace(
    '<triangles count="1"><input semantic="VERTEX" source="#v" offset="0"/><p>{indices}</p></triangles>', "{primitives}"
).replace("{count}", 'count="9"')
VERTEX_INPUT = '<input semantic="VERTEX" source="#v" offset="0"/>'


def _dae(primitives: str) -> str:
    return DAE_PRIMITIVES.replace("{primitives}", primitives.replace("{input}", VERTEX_INPUT))


MESHES = {
    "ply-face-of-no-vertex.ply": PLY_HEAD + "end_header\n" + PLY_VERTICES + "0\n",
    "ply-no-end-header.ply": PLY_HEAD + PLY_VERTICES + "3 0 1 2\n",
    "ply-end-header-ends-a-line.ply": PLY_HEAD.replace("vertex_indices\n", "vertex_end_header\n") + PLY_VERTICES,
    "ply-huge-list-length.ply": PLY_HEAD + "end_header\n" + PLY_VERTICES + "999999999999999999999999 0 1 2\n",
    "dae-float-array-without-count.dae": DAE.format(count='abc="9"', indices="0 1 2"),
    "dae-float-index.dae": DAE.format(count='count="9"', indices="0 1e308 2"),
    "dae-stray-byte.dae": DAE.format(count='count="9"', indices="0 1 \u00ff 2"),
    # Found by the campaign of 2026-12-15 (330,000 cases): each aborted the process in assimp 5.2.
    # A second face element: assimp writes its faces past the array sized for the first (heap
    # overflow; glibc aborts: "munmap_chunk(): invalid pointer").
    "ply-element-face-twice.ply": PLY_HEAD
    + "element face 8\nproperty list uchar int vertex_indices\nend_header\n"
    + PLY_VERTICES
    + "3 0 1 2\n" * 9,
    # The campaign's case: a misspelled end_header, then body lines read as header lines.
    "ply-a-body-line-in-the-header.ply": PLY_HEAD + "end_headr\n0 0 0\nend_header\n" + PLY_VERTICES + "3 0 1 2\n",
    # assimp asserts that the primitives it read are the element's count (ai_assert: abort).
    "dae-triangles-with-two-p-lists.dae": _dae('<triangles count="1">{input}<p>0 1 2</p><p>0 1 2</p></triangles>'),
    "dae-triangles-with-no-p-list.dae": _dae('<triangles count="1">{input}</triangles>'),
    "dae-polylist-with-two-p-lists.dae": _dae(
        '<polylist count="1">{input}<vcount>3</vcount><p>0 1 2</p><p>0 1 2</p></polylist>'
    ),
    "dae-polygons-fewer-p-lists-than-count.dae": _dae('<polygons count="2">{input}<p>0 1 2</p></polygons>'),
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
    ("name", "text"),
    [
        ("good.ply", PLY_HEAD + "end_header\n" + PLY_VERTICES + "3 0 1 2\n"),
        (
            "good-comments.ply",
            PLY_HEAD.replace("1.0\n", "1.0\ncomment made by hand\nobj_info by hand\n")
            + "end_header\n"
            + PLY_VERTICES
            + "3 0 1 2\n",
        ),
        ("good.dae", GOOD_DAE),
        ("good-polylist.dae", _dae('<polylist count="1">{input}<vcount>3</vcount><p>0 1 2</p></polylist>')),
        ("good-polygons.dae", _dae('<polygons count="1">{input}<p>0 1 2</p></polygons>')),
    ],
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


# -- assimp in a child process (mesh.cpp, cpp/src/child_process.cpp) -------------------------------
def test_a_mesh_is_read_in_a_child_process_that_is_reaped(tmp_path: Path) -> None:
    """Every load forks a reader and waits for it: none is left behind, a zombie or alive, and the
    arrays that come back are the file's."""
    out = _outcome(
        "import os, numpy as np, sensorplan as sp\n"
        "from sensorplan.kinematics import data_path\n"
        "m = [sp.Mesh.load(data_path('objects', 'bracket.obj')) for _ in range(20)][-1]\n"
        "try:\n    os.waitpid(-1, os.WNOHANG)\n    print('a child is left')\n"
        "except ChildProcessError:\n    print('no child', m.num_triangles, len(m.vertices))\n"
    )
    obj = data_path("objects", "bracket.obj").read_text().splitlines()
    vertices = sum(1 for line in obj if line.startswith("v "))
    faces = sum(1 for line in obj if line.startswith("f "))
    assert out == f"no child {faces} {vertices}"


def test_a_mesh_loads_with_sigchld_ignored(tmp_path: Path) -> None:
    """With SIGCHLD ignored the kernel reaps the reader itself (waitpid fails, ECHILD): the load
    trusts the reader's complete report."""
    path = tmp_path / "good.ply"
    path.write_text(PLY_HEAD + "end_header\n" + PLY_VERTICES + "3 0 1 2\n")
    out = _outcome(
        "import signal, sensorplan as sp\n"
        "signal.signal(signal.SIGCHLD, signal.SIG_IGN)\n"
        f"print('loaded', sp.Mesh.load({str(path)!r}).num_triangles)\n"
    )
    assert out == "loaded 1"


def test_meshes_load_from_many_threads_at_once(tmp_path: Path) -> None:
    """Loads from eight threads at once (each forks its reader) give what loads one by one give."""
    out = _outcome(
        "import numpy as np, sensorplan as sp\n"
        "from concurrent.futures import ThreadPoolExecutor\n"
        "from sensorplan.kinematics import data_path\n"
        "p = data_path('objects', 'bracket.obj')\n"
        "one = sp.Mesh.load(p)\n"
        "with ThreadPoolExecutor(8) as pool:\n"
        "    many = list(pool.map(lambda s: sp.Mesh.load(p, [s, 1, 1]), [1.0 + k for k in range(32)]))\n"
        "ok = all(np.array_equal(np.asarray(m.vertices)[:, 0], (1.0 + k) * np.asarray(one.vertices)[:, 0])"
        " and np.array_equal(m.faces, one.faces) for k, m in enumerate(many))\n"
        "print('same' if ok else 'different')\n"
    )
    assert out == "same"
