"""The paper's experiment (sp.Scenario.default(): PUMA 560, the bracket, 4 cameras, N = 100, 100
generations, SBX 0.8 / eta 2, PM 0.012 per variable / eta 2), timed, on this machine.

Prints one table: the default run's wall time (sp.plan, everything included: building the problem,
the pre-flight check, the engine, the detailed re-evaluation of the final population) with 1 and all
threads, median of --runs; evaluations per second of the engine's evaluation; the 1 -> all thread
speed-up; where a run's time goes (one profiled single-thread run: IK, collision, visibility,
covariance, motion inside the evaluation, and the engine's own parts); and pymoo's NSGA-II driving
the same C++ evaluation through Python with the same settings, the baseline a user would otherwise
write. Each run builds a fresh problem, so no cache survives from one run to the next.

    .venv/bin/python benchmarks/bench_planner.py [--runs 3]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import time

import numpy as np

import sensorplan as sp
from sensorplan.planner import build_problem

SEED = 1


def run_plan(threads: int) -> tuple[float, sp.PlanResult]:
    t = time.perf_counter()
    result = sp.plan(sp.Scenario.default(), seed=SEED, threads=threads)
    return time.perf_counter() - t, result


def profiled_split() -> tuple[dict[str, float], dict[str, float], int]:
    """One single-thread engine run with the evaluation's parts timed."""
    scn = sp.Scenario.default()
    problem, _ = build_problem(scn)
    problem.set_profiling(True)
    g = scn.nsga2
    run = sp.nsga2(
        problem,
        g.population,
        g.generations,
        SEED,
        g.crossover_prob,
        g.crossover_eta,
        g.mutation_prob,
        g.mutation_eta,
        threads=1,
    )
    stats = problem.statistics()
    return dict(stats["seconds"]), dict(run.timings), int(stats["evaluations"])


def run_pymoo() -> tuple[float, int, int]:
    """pymoo's NSGA-II with a Problem whose _evaluate calls the C++ PlanningProblem.evaluate."""
    from bench_quality import pymoo_minimize

    result, wall = pymoo_minimize(sp.Scenario.default(), SEED)
    F = np.atleast_2d(result.F) if result.F is not None else np.zeros((0, 2))
    return wall, int(result.algorithm.evaluator.n_eval), len(np.unique(F, axis=0))


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--runs", type=int, default=3)
    args = parser.parse_args()
    threads_all = os.cpu_count() or 1

    rows: dict[int, dict[str, float]] = {}
    for threads in sorted({1, threads_all}):
        walls, rates, last = [], [], None
        for _ in range(args.runs):
            wall, last = run_plan(threads)
            walls.append(wall)
            rates.append(last.statistics["evaluations"] / last.statistics["engine_seconds"]["evaluation"])
        assert last is not None
        rows[threads] = {
            "wall": statistics.median(walls),
            "rate": statistics.median(rates),
            "evaluations": last.statistics["evaluations"],
            "front": len(last),
        }
    parts, engine, evaluations = profiled_split()
    pymoo_wall, pymoo_evaluations, pymoo_front = run_pymoo()

    print(
        f"The paper's experiment (default scenario), seed {SEED}, median of {args.runs} runs; "
        f"{platform.processor() or platform.machine()}, {threads_all} threads available, "
        f"load average {os.getloadavg()[0]:.1f} (timings are only meaningful well below {threads_all})"
    )
    print()
    print("| run | threads | wall [s] | evaluations | evaluations/s (engine) | front |")
    print("|---|---:|---:|---:|---:|---:|")
    for threads, r in rows.items():
        print(
            f"| sp.plan | {threads} | {r['wall']:.2f} | {r['evaluations']:.0f} | {r['rate']:,.0f} | {r['front']:.0f} |"
        )
    print(
        f"| pymoo NSGA-II + C++ evaluation | {threads_all} | {pymoo_wall:.2f} | {pymoo_evaluations} | | {pymoo_front} |"
    )
    print()
    one, many = rows[1], rows[threads_all]
    print(
        f"speed-up 1 -> {threads_all} threads: wall {one['wall'] / many['wall']:.2f}x, "
        f"evaluation {many['rate'] / one['rate']:.2f}x"
    )
    print(f"pymoo / sensorplan wall ({threads_all} threads): {pymoo_wall / many['wall']:.2f}x")
    print()
    total = engine.get("total", 0.0)
    print(f"Time split, one profiled run on 1 thread ({evaluations} evaluations, engine total {total:.2f} s):")
    print("| part | seconds | share |")
    print("|---|---:|---:|")
    inside = sum(parts.values())
    for name, sec in parts.items():
        print(f"| evaluation: {name} | {sec:.3f} | {sec / total:.0%} |")
    other = engine.get("evaluation", 0.0) - inside
    print(f"| evaluation: rest (decode, caches, bookkeeping) | {other:.3f} | {other / total:.0%} |")
    for name in ("sorting", "crowding", "variation"):
        print(f"| engine: {name} | {engine.get(name, 0.0):.3f} | {engine.get(name, 0.0) / total:.0%} |")


if __name__ == "__main__":
    main()
