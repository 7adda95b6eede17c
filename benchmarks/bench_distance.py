"""Free camera distance against the paper's fixed sphere (#18 §3), on the default scenario.

Each setting (the fixed 0.45 m sphere, and ranges of distances around it) is run for seeds 1..S at
the paper's budget (population 100, 100 generations; 2 threads). The fronts are compared in one
normalisation: (log10 f1, f2) scaled to [0, 1] by the range of the non-dominated union of every run
of every setting, reference point (1.1, 1.1) (``sensorplan.quality``). Per setting: the median and
worst hypervolume, the median best f1 and best f2, the share of the union's front its runs hold, the
cameras' distances on its fronts, the evaluations and viewpoint decodes, and the wall time
and CPU time (building and the pre-flight survey included; the wall time indicative under load). Prints Markdown tables.

    .venv/bin/python benchmarks/bench_distance.py [--seeds 5] [--generations 100] [--threads 2]
"""

from __future__ import annotations

import argparse
import os
import platform
import resource
import statistics
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

import sensorplan as sp
from sensorplan.evolution import non_dominated_sort
from sensorplan.quality import log10_f1, normalised_hypervolume

SETTINGS: dict[str, float | list[float]] = {
    "fixed 0.45 m (the paper)": 0.45,
    "fixed 0.35 m": 0.35,
    "range [0.35, 0.6] m": [0.35, 0.6],
    "range [0.3, 0.7] m": [0.3, 0.7],
}


def run(radius: float | list[float], seed: int, generations: int, threads: int) -> dict[str, Any]:
    scn = sp.Scenario.default().with_overrides(sphere={"radius": radius}, nsga2={"generations": generations})
    t, cpu = time.perf_counter(), _cpu()
    result = sp.plan(scn, seed=seed, threads=threads)
    wall, cpu = time.perf_counter() - t, _cpu() - cpu
    return {
        "F": result.F,
        "distances": result.distances,
        "wall": wall,
        "cpu": cpu,
        "evaluations": result.statistics["evaluations"],
        "decodes": result.statistics["viewpoint_decodes"],
    }


def _cpu() -> float:
    """CPU seconds of this process, every thread (user and system): less dependent on the machine's
    load than the wall time, since the other sessions' work is not counted."""
    r = resource.getrusage(resource.RUSAGE_SELF)
    return r.ru_utime + r.ru_stime


def union_front(fronts: list[NDArray[np.float64]]) -> NDArray[np.float64]:
    F = np.vstack(fronts)
    front: NDArray[np.float64] = F[non_dominated_sort(F) == 0]
    return front


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    parser.add_argument("--generations", type=int, default=100)
    parser.add_argument("--threads", type=int, default=2)
    args = parser.parse_args()
    runs = {
        name: [run(radius, seed, args.generations, args.threads) for seed in range(1, args.seeds + 1)]
        for name, radius in SETTINGS.items()
    }
    union = union_front([r["F"] for rs in runs.values() for r in rs])
    G = log10_f1(union)
    lo, hi = G.min(axis=0), G.max(axis=0)
    print(f"{platform.node()}, {os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f} at the end; ", end="")
    print(f"{args.seeds} seeds, population 100, {args.generations} generations, {args.threads} threads")
    print(f"union front: {len(union)} plans, f1 {union[:, 0].min():.3g}..{union[:, 0].max():.3g} m^2, ", end="")
    print(f"f2 {union[:, 1].min():.3g}..{union[:, 1].max():.3g} rad\n")
    print(
        "| setting | HV median | HV worst | best f1 median [m^2] | best f2 median [rad] | share of the union front |"
        " camera distance on the fronts: median (min-max) [m] | evaluations | decodes median | CPU median [s] |"
        " wall median [s] |"
    )
    print("|---|---:|---:|---:|---:|---:|---|---:|---:|---:|---:|")
    for name, rs in runs.items():
        hv = [normalised_hypervolume(r["F"], lo, hi, log_f1=True) for r in rs]
        mine = np.vstack([r["F"] for r in rs])
        share = sum(bool(np.any(np.all(mine == p, axis=1))) for p in union) / len(union)
        d = np.concatenate([r["distances"].ravel() for r in rs])
        print(
            f"| {name} | {statistics.median(hv):.3f} | {min(hv):.3f} | "
            f"{statistics.median(float(r['F'][:, 0].min()) for r in rs):.3g} | "
            f"{statistics.median(float(r['F'][:, 1].min()) for r in rs):.3g} | {share:.0%} | "
            f"{np.median(d):.3f} ({d.min():.3f}-{d.max():.3f}) | "
            f"{statistics.median(r['evaluations'] for r in rs):,.0f} | "
            f"{statistics.median(r['decodes'] for r in rs):,.0f} | {statistics.median(r['cpu'] for r in rs):.2f} | "
            f"{statistics.median(r['wall'] for r in rs):.2f} |"
        )


if __name__ == "__main__":
    main()
