"""Sweep throughput: runs per minute of the paper's experiment (sp.Scenario.default(), seeds 1..S,
each plan on one thread), on this machine.

Three ways to do the same S runs, each ending with the same files (every run directory as
`sensorplan run` writes it, then the combined table, the analysis and the figures):

    serial       one after another in this process (the sweep's own task function, then analyse)
    dask 1       run_sweep on a LocalCluster of 1 worker process
    dask 2       run_sweep on a LocalCluster of 2 worker processes

The Dask figures are end to end (cluster start and shutdown included). Also printed: the plan alone
(sp.plan, no files) per run, and the scaling 1 -> 2 workers.

    .venv/bin/python benchmarks/bench_sweep.py [--seeds 6] [--no-run-figures]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import tempfile
import time
from pathlib import Path

import sensorplan as sp
from sensorplan.sweep import Sweep, analyse, plan_run, run_dir, run_sweep, write_sweep_record


def serial(sweep: Sweep, outdir: Path, figures: bool) -> float:
    t = time.perf_counter()
    write_sweep_record(sweep, outdir)
    for run in sweep.runs():
        plan_run(
            run.scenario.to_dict(), run.scenario.source, run.key, run.values, str(run_dir(outdir, run)), 1, figures
        )
    analyse(outdir)
    return time.perf_counter() - t


def on_dask(sweep: Sweep, outdir: Path, workers: int, figures: bool) -> float:
    t = time.perf_counter()
    result = run_sweep(sweep, outdir, workers=workers, threads=1, figures=figures)
    assert not result.failed, result.failed
    assert len(result.done) == len(sweep)
    return time.perf_counter() - t


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=6, help="runs: seeds 1..SEEDS of the default scenario")
    parser.add_argument("--no-run-figures", action="store_true", help="skip each run's figures (as --no-run-figures)")
    args = parser.parse_args()
    sweep = Sweep.from_dict({"name": "bench", "axes": {"nsga2.seed": f"1..{args.seeds}"}}, source="<bench>")
    n = len(sweep)

    plan_only = []
    for run in sweep.runs()[:2]:
        t = time.perf_counter()
        sp.plan(run.scenario, threads=1)
        plan_only.append(time.perf_counter() - t)

    rows = []
    with tempfile.TemporaryDirectory() as tmp:
        figures = not args.no_run_figures
        rows.append(("serial, one process", serial(sweep, Path(tmp) / "serial", figures)))
        rows.append(("Dask LocalCluster, 1 worker", on_dask(sweep, Path(tmp) / "dask1", 1, figures)))
        rows.append(("Dask LocalCluster, 2 workers", on_dask(sweep, Path(tmp) / "dask2", 2, figures)))
    load = os.getloadavg()
    print(
        f"sensorplan {sp.__version__} sweep benchmark: {n} runs of the default scenario (seeds 1..{n}), "
        f"1 thread per plan, run figures {'on' if figures else 'off'}; {os.cpu_count()} cores, "
        f"{platform.processor() or platform.machine()}; "
        f"load average {load[0]:.2f} {load[1]:.2f} {load[2]:.2f} (1, 5, 15 min) after the runs"
    )
    print(f"sp.plan alone (no files), median of {len(plan_only)}: {statistics.median(plan_only):.2f} s per run")
    print()
    print(f"| {'how':30s} | {'wall [s]':>8s} | {'s/run':>6s} | {'runs/min':>8s} |")
    print(f"|{'-' * 32}|{'-' * 10}:|{'-' * 7}:|{'-' * 9}:|")
    for name, wall in rows:
        print(f"| {name:30s} | {wall:8.1f} | {wall / n:6.2f} | {60 * n / wall:8.2f} |")
    walls = dict(rows)
    print()
    one, two = walls["Dask LocalCluster, 1 worker"], walls["Dask LocalCluster, 2 workers"]
    print(f"scaling 1 -> 2 workers: {one / two:.2f}x; 2 workers vs serial: {walls['serial, one process'] / two:.2f}x")


if __name__ == "__main__":
    main()
