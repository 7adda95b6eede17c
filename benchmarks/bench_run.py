"""`sensorplan run` of the default scenario end to end, and where its time goes, on this machine.

end to end     `python -m sensorplan run -o TMP` in a fresh process, wall clock (median of --repeat);
               with --tree DIR, also the same command against another source tree (e.g. main's
               python/ folder, to compare before and after)
plan           sp.plan(Scenario.default()) in this process
run data       RunData.from_result (the geometry: visibility, link frames)
figures+report drawn one after the other (render_outputs(workers=1)) and in forked workers (default)
report         write_report alone: its time and the page's size

.venv/bin/python benchmarks/bench_run.py [--repeat 3] [--tree /path/to/other/python]
"""

from __future__ import annotations

import argparse
import os
import platform
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import sensorplan as sp
from sensorplan.plotting import render_all
from sensorplan.render import render_outputs
from sensorplan.report import write_report
from sensorplan.run_data import RunData


def end_to_end(trees: dict[str, str], repeat: int) -> dict[str, list[float]]:
    """Wall-clock seconds of `sensorplan run` per tree, the trees taking turns (so that a machine
    shared with other work loads each alike)."""
    times: dict[str, list[float]] = {name: [] for name in trees}
    for _ in range(repeat):
        for name, tree in trees.items():
            with tempfile.TemporaryDirectory() as tmp:
                t = time.perf_counter()
                subprocess.run(
                    [sys.executable, "-m", "sensorplan", "run", "-o", str(Path(tmp) / "out")],
                    env=dict(os.environ, PYTHONPATH=tree),
                    check=True,
                    stdout=subprocess.DEVNULL,
                )
                times[name].append(time.perf_counter() - t)
    return times


def timed(f: object, repeat: int) -> tuple[float, object]:
    best, out = float("inf"), None
    for _ in range(repeat):
        t = time.perf_counter()
        out = f()  # type: ignore[operator]
        best = min(best, time.perf_counter() - t)
    return best, out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--tree", help="another python/ source tree to time end to end (before)")
    args = ap.parse_args()
    here = str(Path(sp.__file__).resolve().parent.parent)
    print(
        f"{platform.node()}: {platform.processor() or platform.machine()}, {os.cpu_count()} cores, "
        f"load average {os.getloadavg()[0]:.1f}, sensorplan {sp.__version__}"
    )
    trees = {"this tree": here, **({"--tree": args.tree} if args.tree else {})}
    for name, times in end_to_end(trees, args.repeat).items():
        print(
            f"end to end ({name}, {trees[name]}): median {statistics.median(times):.2f} s, "
            f"min {min(times):.2f} s over {len(times)}"
        )

    t_plan, result = timed(lambda: sp.plan(sp.Scenario.default()), 1)
    t_data, data = timed(lambda: RunData.from_result(result), 1)  # type: ignore[arg-type]
    assert isinstance(data, RunData)
    print(f"plan {t_plan:.2f} s, run data {t_data:.2f} s")
    with tempfile.TemporaryDirectory() as tmp:
        figures_only, _ = timed(lambda: render_all(data, tmp), args.repeat)
        serial, _ = timed(lambda: render_outputs(data, tmp, workers=1), args.repeat)
        concurrent, _ = timed(lambda: render_outputs(data, tmp), args.repeat)
        t_report, path = timed(lambda: write_report(data, tmp), args.repeat)
        size = Path(str(path)).stat().st_size
    print(f"figures alone (plotting.render_all, as before): {figures_only:.2f} s")
    print(
        f"figures + report: one after the other {serial:.2f} s, in forked workers {concurrent:.2f} s (best of "
        f"{args.repeat})"
    )
    print(f"report.html alone: {t_report:.2f} s, {size / 1e6:.2f} MB")


if __name__ == "__main__":
    main()
