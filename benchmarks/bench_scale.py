#!/usr/bin/env python3
"""A scenario ten times the paper's: population 1000, 8 cameras, 200 features; its time and peak memory.

The 200 features are sampled on the bundled bracket (area-weighted, 8 mm apart, seed 1) and kept only
where some viewpoint of the sphere sees them (a feature on the bottom face, on the table, can never be
seen, and the planner's pre-flight check would refuse it). Run:

    .venv/bin/python benchmarks/bench_scale.py [--generations G] [--threads T]
"""

from __future__ import annotations

import argparse
import os
import resource
import tempfile
import time
from pathlib import Path

import numpy as np

import sensorplan as sp
from sensorplan.planner import build_problem


def visible_features(count: int, tmp: Path) -> np.ndarray:
    """`count` sampled features of the bracket that the robot can see (the planner's own survey of a
    5-degree sphere grid: reachable, collision-free viewpoints), in the object frame."""
    mesh, _ = sp.bundled_object("bracket")
    sampled = sp.Features.sample(mesh, 3 * count, 0.008, 1)
    rows = np.hstack([np.asarray(sampled.points), np.asarray(sampled.normals)])
    csv = tmp / "all.csv"
    np.savetxt(csv, rows, delimiter=",", header="x,y,z,nx,ny,nz", comments="")
    problem, _ = build_problem(sp.Scenario.default().with_overrides(object={"features": str(csv)}))
    seen = np.flatnonzero(np.asarray(problem.survey(5.0, 0)["seen_from"]) >= 2)
    if len(seen) < count:
        raise SystemExit(f"only {len(seen)} of {len(rows)} sampled features are visible")
    return rows[seen[:count]]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--threads", type=int, default=0)
    args = parser.parse_args()

    with tempfile.TemporaryDirectory() as tmp:
        features = visible_features(200, Path(tmp))
        csv = Path(tmp) / "features.csv"
        np.savetxt(csv, features, delimiter=",", header="x,y,z,nx,ny,nz", comments="")
        scn = sp.Scenario.default().with_overrides(
            name="scale10",
            object={"features": str(csv)},
            network={"cameras": 8},
            nsga2={"population": 1000, "generations": args.generations},
        )
        print(
            f"scenario: population {scn.nsga2.population}, {scn.nsga2.generations} generations, "
            f"{scn.network.cameras} cameras, {len(features)} features; memory estimate "
            f"{scn.memory_estimate() / 2**20:.0f} MiB; load average {os.getloadavg()[0]:.1f}"
        )
        before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
        t = time.perf_counter()
        result = sp.plan(scn, threads=args.threads)
        seconds = time.perf_counter() - t
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss  # KiB on Linux
    s = result.statistics
    print(
        f"{len(result)} plans on the front, {s['evaluations']} evaluations in {seconds:.1f} s "
        f"({s['evaluations'] / seconds:,.0f} evaluations/s), {s['repaired_viewpoints']} repaired viewpoints"
    )
    print(f"peak resident memory {peak / 1024:.0f} MiB (before the run {before / 1024:.0f} MiB)")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
