"""What reading a mesh costs, now that assimp reads it in a child process (mesh.cpp): Mesh.load of
the bundled object and of the real UR5's and Panda's collision meshes (tests/data/example-robot-data),
in a process of the size `sensorplan run` has when it loads them (numpy, sensorplan and matplotlib
imported). Per tree (this one, and with --tree another, e.g. one whose core reads in-process): wall
time per load (median of --repeat rounds over all the files), and the CPU seconds per load of this
process and of its children (the readers), from getrusage.

.venv/bin/python benchmarks/bench_mesh_load.py [--repeat 7] [--tree /path/to/other/python]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

MEASURE = r"""
import glob, json, os, resource, statistics, sys, time
import sensorplan as sp
import matplotlib.figure, mpl_toolkits.mplot3d  # noqa: F401  (a process the size of `sensorplan run`)
from sensorplan.kinematics import data_path
root = sys.argv[1]
files = [str(data_path("objects", "bracket.obj"))] + sorted(
    glob.glob(f"{root}/tests/data/example-robot-data/robots/*/meshes/**/collision/*.stl", recursive=True)
)
def used(who):
    r = resource.getrusage(who)
    return r.ru_utime + r.ru_stime
walls, selves, children = [], [], []
for _ in range(int(sys.argv[2])):
    t, s, c = time.perf_counter(), used(resource.RUSAGE_SELF), used(resource.RUSAGE_CHILDREN)
    triangles = sum(sp.Mesh.load(f).num_triangles for f in files)
    walls.append(time.perf_counter() - t)
    selves.append(used(resource.RUSAGE_SELF) - s)
    children.append(used(resource.RUSAGE_CHILDREN) - c)
rss = int(open("/proc/self/status").read().split("VmRSS:")[1].split()[0])
print(json.dumps({"files": len(files), "triangles": triangles, "rss_kB": rss,
                  "wall_ms": 1e3 * statistics.median(walls) / len(files),
                  "self_ms": 1e3 * statistics.median(selves) / len(files),
                  "children_ms": 1e3 * statistics.median(children) / len(files)}))
"""


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=7)
    ap.add_argument("--tree", help="another python/ source tree to compare (before)")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    trees = {"this tree": str(ROOT / "python"), **({"--tree": args.tree} if args.tree else {})}
    for name, tree in trees.items():
        out = subprocess.run(
            [sys.executable, "-c", MEASURE, str(ROOT), str(args.repeat)],
            env=dict(os.environ, PYTHONPATH=tree),
            check=True,
            capture_output=True,
            text=True,
        ).stdout
        r = json.loads(out)
        print(
            f"{name} ({tree}): {r['files']} meshes ({r['triangles']:,} triangles), "
            f"process {r['rss_kB'] / 1024:.0f} MB: per load wall {r['wall_ms']:.1f} ms, "
            f"CPU {r['self_ms']:.1f} ms here + {r['children_ms']:.1f} ms in the reader"
        )


if __name__ == "__main__":
    main()
