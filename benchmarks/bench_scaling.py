#!/usr/bin/env python3
"""The planner's cost against the number of features and of cameras (issue #18): a table, a log-log
figure and the fitted exponents.

Each point is the paper scenario (population 100, seed 1, the default survey repair, a fifth of the
initial population made from the survey as ``sp.plan`` makes it) with m
features sampled on the bundled bracket (area-weighted, 3 mm apart, seed 1; the first m of those
that at least two valid viewpoints of the 5-degree survey grid see) and n cameras, run for G
generations on T threads as ``sp.plan`` runs the engine. The cost is CPU seconds of the process
per evaluation (the machine may be shared: CPU time is what other work changes least); the wall
time and the load average are given with it.
The exponent is the slope of log(cost) against log(m) at the fixed n, and against log(n) at the
fixed m, fitted by least squares. Only the engine's run is timed (building the problem and the
survey of the sphere are left out). Run:

    .venv/bin/python benchmarks/bench_scaling.py [--generations G] [--threads T] [--figure PNG]
        [--json OUT] [--before EARLIER.json] [--measured POINTS.json]

(--measured and --before also take the C++ bench's output, `sensorplan_bench --section scale` with
SENSORPLAN_BENCH_SCALE set to the points: the same scenario and cost.)
"""

from __future__ import annotations

import argparse
import json
import os
import tempfile
import time
from pathlib import Path

import numpy as np

import sensorplan as sp
from sensorplan.evolution import nsga2
from sensorplan.planner import build_problem

FEATURES = (50, 100, 200, 500, 1000, 2000)
CAMERAS = (2, 4, 8, 16, 32)
FIXED_CAMERAS = 16
FIXED_FEATURES = 1000


def visible_features(count: int, tmp: Path) -> Path:
    """A CSV of `count` features of the bracket that the survey sees twice (object frame)."""
    mesh, _ = sp.bundled_object("bracket")
    sampled = sp.Features.sample(mesh, 3 * count, 0.003, 1)
    rows = np.hstack([np.asarray(sampled.points), np.asarray(sampled.normals)])
    csv = tmp / f"features-{count}.csv"
    np.savetxt(csv, rows, delimiter=",", header="x,y,z,nx,ny,nz", comments="", fmt="%.17g")
    problem, _ = build_problem(sp.Scenario.default().with_overrides(object={"features": str(csv)}))
    seen = np.flatnonzero(np.asarray(problem.survey(5.0, 0)["seen_from"]) >= 2)
    if len(seen) < count:
        raise SystemExit(f"only {len(seen)} of {len(rows)} sampled features are visible")
    np.savetxt(csv, rows[seen[:count]], delimiter=",", header="x,y,z,nx,ny,nz", comments="", fmt="%.17g")
    return csv


def measure(csv: Path, cameras: int, generations: int, threads: int) -> dict[str, float]:
    """The engine's run alone (as ``sp.plan`` runs it; building the problem and the survey left out)."""
    scn = sp.Scenario.default().with_overrides(
        object={"features": str(csv)}, network={"cameras": cameras}, nsga2={"generations": generations}
    )
    problem, _ = build_problem(scn)
    g = scn.nsga2
    # as sp.plan
    initial = problem.survey_seeds(g.survey_seed_count, g.seed, ladder=g.survey_ladder) if g.survey_seed_count else None
    load = os.getloadavg()[0]
    cpu, wall = time.process_time(), time.perf_counter()
    nsga2(
        problem,
        pop_size=g.population,
        generations=g.generations,
        seed=g.seed,
        crossover_prob=g.crossover_prob,
        crossover_eta=g.crossover_eta,
        mutation_prob=g.mutation_prob,
        mutation_eta=g.mutation_eta,
        threads=threads,
        initial=initial,
    )
    cpu, wall = time.process_time() - cpu, time.perf_counter() - wall
    evaluations = problem.statistics()["evaluations"]
    return {
        "evaluations": evaluations,
        "cpu_us": 1e6 * cpu / evaluations,
        "wall_us": 1e6 * wall / evaluations,
        "per_cpu_s": evaluations / cpu,
        "load": load,
    }


def read_points(path: Path) -> list[dict[str, float]]:
    """The points of a --json file, or of the C++ bench's output (``sensorplan_bench --section scale``)."""
    data = json.loads(path.read_text())
    if isinstance(data, list):
        return data
    return [
        {
            "features": r["features"],
            "cameras": r["cameras"],
            "evaluations": r["evaluations"],
            "cpu_us": 1e6 * r["cpu_s"] / r["evaluations"],
            "wall_us": 1e6 * r["wall_s"] / r["evaluations"],
            "per_cpu_s": r["evaluations_per_cpu_s"],
            "load": r["load_average"],
        }
        for r in data["scale"]["runs"]
    ]


def slope(x: list[float], y: list[float]) -> float:
    return float(np.polyfit(np.log(x), np.log(y), 1)[0])


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--generations", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--figure", type=Path, default=None, help="write the log-log figure (PNG) here")
    parser.add_argument("--points", default="", help="only these points, as m:n,m:n (no fit, no figure)")
    parser.add_argument("--json", type=Path, default=None, help="write the measurements here")
    parser.add_argument("--before", type=Path, default=None, help="an earlier run's --json, drawn for comparison")
    parser.add_argument(
        "--measured",
        type=Path,
        default=None,
        help="take the points from this --json (or the C++ bench's scale section) instead of measuring them",
    )
    args = parser.parse_args()

    rows: list[tuple[int, int, dict[str, float]]] = []
    points = [(m, FIXED_CAMERAS) for m in FEATURES] + [(FIXED_FEATURES, n) for n in CAMERAS]
    if args.points:
        points = [(int(a), int(b)) for a, b in (p.split(":") for p in args.points.split(","))]
    done: dict[tuple[int, int], dict[str, float]] = {}
    if args.measured:
        done = {(r["features"], r["cameras"]): r for r in read_points(args.measured)}
        rows = [(m, n, done[(m, n)]) for m, n in points]
    with tempfile.TemporaryDirectory() as tmp:
        csvs = {} if args.measured else {m: visible_features(m, Path(tmp)) for m in sorted({m for m, _ in points})}
        for m, n in [] if args.measured else points:
            if (m, n) not in done:
                done[(m, n)] = measure(csvs[m], n, args.generations, args.threads)
                r = done[(m, n)]
                print(
                    f"m={m:5d} n={n:3d}  {r['evaluations']:6d} evaluations  {r['cpu_us']:8.0f} us CPU/evaluation "
                    f"({r['per_cpu_s']:6.0f}/CPU s)  {r['wall_us']:8.0f} us wall  load {r['load']:.1f}",
                    flush=True,
                )
            rows.append((m, n, done[(m, n)]))

    if args.points:
        return 0
    by_m = [(m, r["cpu_us"]) for m, n, r in rows if n == FIXED_CAMERAS and m in FEATURES]
    by_n = [(n, r["cpu_us"]) for m, n, r in rows if m == FIXED_FEATURES and n in CAMERAS]
    em = slope([float(m) for m, _ in by_m], [c for _, c in by_m])
    en = slope([float(n) for n, _ in by_n], [c for _, c in by_n])
    print(f"\nfitted exponents: features {em:.2f} (n = {FIXED_CAMERAS}), cameras {en:.2f} (m = {FIXED_FEATURES})")
    print("\n| features m | cameras n | evaluations | CPU us / evaluation | evaluations / CPU s | load |")
    print("|---:|---:|---:|---:|---:|---:|")
    for (m, n), r in sorted(done.items()):
        print(
            f"| {m:,} | {n} | {r['evaluations']:,.0f} | {r['cpu_us']:,.0f} | {r['per_cpu_s']:,.0f} | {r['load']:.1f} |"
        )

    if args.json:
        args.json.write_text(json.dumps([{"features": m, "cameras": n, **r} for (m, n), r in sorted(done.items())]))
    before: dict[tuple[int, int], float] = {}
    if args.before:
        before = {(r["features"], r["cameras"]): r["cpu_us"] for r in read_points(args.before)}

    if args.figure:
        import matplotlib
        import matplotlib.ticker

        matplotlib.use("Agg")
        import matplotlib.pyplot as plt

        fig, axes = plt.subplots(1, 2, figsize=(9, 3.6), sharey=True)
        for ax, data, exponent, label, key in (
            (axes[0], by_m, em, f"features m (n = {FIXED_CAMERAS} cameras)", lambda a: (a, FIXED_CAMERAS)),
            (axes[1], by_n, en, f"cameras n (m = {FIXED_FEATURES:,} features)", lambda a: (FIXED_FEATURES, a)),
        ):
            x = np.array([float(a) for a, _ in data])
            y = np.array([c for _, c in data])
            old = [(a, before[key(a)]) for a, _ in data if key(a) in before]
            if old:
                xb = [float(a) for a, _ in old]
                yb = [c for _, c in old]
                ax.loglog(xb, yb, "s", color="grey", mfc="none", label=f"before: x^{slope(xb, yb):.2f}")
            fit = np.exp(np.polyval(np.polyfit(np.log(x), np.log(y), 1), np.log(x)))
            ax.loglog(x, y, "o", label="measured")
            ax.loglog(x, fit, "-", label=f"fit: cost ~ x^{exponent:.2f}")
            ax.loglog(x, y[0] * x / x[0], ":", color="grey", label="linear")
            ax.set_xlabel(label)
            ax.set_xticks(x)
            ax.set_xticklabels([f"{int(a):,}" for a in x])
            ax.xaxis.set_minor_formatter(matplotlib.ticker.NullFormatter())
            ax.grid(True, which="both", alpha=0.3)
            ax.legend(fontsize=8)
        axes[0].set_ylabel("CPU us per evaluation")
        fig.suptitle(f"planner cost ({args.generations} generations, population 100, {args.threads} threads)")
        fig.tight_layout()
        fig.savefig(args.figure, dpi=110)
        print(f"figure: {args.figure}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
