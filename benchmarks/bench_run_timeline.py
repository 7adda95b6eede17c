"""A timeline of `sensorplan run` of the default scenario: when each stage starts and ends, in the
main process and in the forked figure workers, and what the main process waits on.

The command runs in a fresh process with sensorplan's stages wrapped (each logs its start and end,
with its process id, to a file the workers share); nothing else changes. Times are seconds from the
moment this script starts the process (the interpreter's start-up included); CPU is the process's
(all its threads) over the stage.

    .venv/bin/python benchmarks/bench_run_timeline.py [--tree /path/to/python] [--repeat 1]
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

TRACED = r"""
import json, os, sys, time
START = float(sys.argv[1]); LOG = os.open(sys.argv[2], os.O_WRONLY | os.O_APPEND | os.O_CREAT, 0o644)
def cpu():
    t = os.times(); return t.user + t.system
def log(name, t0, t1, c=None):
    os.write(LOG, (json.dumps({"pid": os.getpid(), "name": name, "t0": t0 - START, "t1": t1 - START,
                               "cpu": None if c is None else cpu() - c,
                               "thread": __import__("threading").current_thread().name}) + "\n").encode())
t = time.time()
log("interpreter start-up", START, t)
os.register_at_fork(after_in_child=lambda: log("forked", time.time(), time.time()))
import sensorplan, sensorplan.cli
log("import sensorplan, sensorplan.cli", t, time.time(), 0.0)

def wrap(owner, attr, name=None):
    f = getattr(owner, attr)
    def traced(*a, **k):
        t0, c = time.time(), cpu()
        try:
            return f(*a, **k)
        finally:
            log(name or attr, t0, time.time(), c)
    setattr(owner, attr, traced)

from sensorplan import planner, render, report, results, run_data, plotting, outdir, scenario
wrap(scenario.Scenario, "default", "Scenario.default")
wrap(planner, "plan")
wrap(planner, "build_problem")
wrap(planner, "check_reachable", "survey (check_reachable)")
wrap(planner, "nsga2", "engine (nsga2)")
wrap(run_data.RunData, "from_result", "RunData.from_result")
wrap(run_data.RunData, "ensure_geometry", "ensure_geometry")
wrap(outdir, "publish", "publish (all files)")
wrap(results, "dumps", "results.dumps")
wrap(render, "render_outputs")
wrap(render, "_preload", "preload imports")
if hasattr(render, "_warm"):
    wrap(render, "_warm", "warm-up drawing")
wrap(render, "_join_preload", "wait for preload thread")
if hasattr(render, "build_figures"):  # wave 7: the networks figure built once, before the second worker
    wrap(render, "build_figures", "build shared figures (networks), ticks made")
wrap(report, "payload", "report payload")
wrap(report, "page", "report page text")
wrap(report, "write_report")
for stem, draw in list(plotting.PLOTS.items()):
    def drawn(data, _draw=draw, _stem=stem):
        t0, c = time.time(), cpu()
        fig = _draw(data)
        log(f"draw {_stem}", t0, time.time(), c)
        save = fig.savefig
        def saved(path, *a, _save=save, **k):
            t1, c = time.time(), cpu()
            try:
                return _save(path, *a, **k)
            finally:
                log(f"save {_stem}.{k.get('format')}", t1, time.time(), c)
        fig.savefig = saved
        return fig
    plotting.PLOTS[stem] = drawn
run = render._run
def run_traced(tasks):
    t0, c = time.time(), cpu()
    try:
        return run(tasks)
    finally:
        log("tasks " + " + ".join(n + (":" + ",".join(f) if f else "") for n, f in tasks), t0, time.time(), c)
render._run = run_traced
sys.argv = ["sensorplan", "run", "-o", sys.argv[3]]
t, c = time.time(), cpu()
try:
    code = sensorplan.cli.main()
finally:
    log("cli.main", t, time.time(), c)
log("exit", time.time(), time.time())
sys.exit(code)
"""


def timeline(tree: str) -> tuple[list[dict[str, object]], float]:
    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "events.jsonl"
        start = time.time()
        subprocess.run(
            [sys.executable, "-c", TRACED, repr(start), str(path), str(Path(tmp) / "out")],
            env=dict(os.environ, PYTHONPATH=tree),
            check=True,
            stdout=subprocess.DEVNULL,
        )
        wall = time.time() - start
        events = [json.loads(line) for line in path.read_text().splitlines()]
    return events, wall


def show(events: list[dict[str, object]], wall: float) -> None:
    main_pid = events[0]["pid"]
    pids = [main_pid] + sorted({e["pid"] for e in events} - {main_pid})  # type: ignore[type-var]
    for e in sorted(events, key=lambda e: (pids.index(e["pid"]), float(str(e["t0"])))):
        who = "main" if e["pid"] == main_pid else f"worker {pids.index(e['pid'])}"
        if e["thread"] != "MainThread":
            who += f" ({e['thread']})"
        t0, t1 = float(str(e["t0"])), float(str(e["t1"]))
        c = "" if e.get("cpu") is None else f"CPU {float(str(e['cpu'])):5.2f} s"
        print(f"  {who:28s} {t0:6.2f} -> {t1:6.2f}  ({t1 - t0:5.2f} s)  {c:14s} {e['name']}")
    print(f"  process ended at {wall:.2f} s")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--tree", default=str(ROOT / "python"), help="the python/ source tree to time")
    ap.add_argument("--repeat", type=int, default=1, help="runs; the one of median wall time is shown")
    args = ap.parse_args()
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}, tree {args.tree}")
    runs = [timeline(args.tree) for _ in range(args.repeat)]
    walls = [w for _, w in runs]
    median = statistics.median_low(walls)
    events, wall = runs[walls.index(median)]
    show(events, wall)
    if args.repeat > 1:
        print(f"wall over {args.repeat} runs: " + ", ".join(f"{w:.2f}" for w in walls))


if __name__ == "__main__":
    main()
