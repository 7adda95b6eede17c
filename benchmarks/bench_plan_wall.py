"""The paper's plan on two threads: where one `sp.plan(seed=s)` spends its wall time in a warm process.

Runs seeds 1..N of the default scenario (N = 100, 100 generations) in this process, as
bench_quality.py's wall column does, and gives per run the wall and CPU seconds (all threads) and
the stages around the engine: building the problem (robot, object, scene, the C++ problem with its
survey grid), the pre-flight check, the survey seeds, the engine (its evaluation), and what follows
it (the front's plans evaluated in detail, the history). Then the median and the worst, and the load
average before and after (other work on the machine shows in the wall times, not much in the CPU).

    .venv/bin/python benchmarks/bench_plan_wall.py [--seeds 10] [--threads 2] [--cold] [--json OUT]

--cold also runs one plan first and reports it apart (the first plan in a process: the thread pool,
the robot's files, the self-collision cache read from disk); without it that plan is a warm-up.
"""

from __future__ import annotations

import argparse
import json
import os
import statistics
import time
from pathlib import Path
from typing import Any

import sensorplan as sp
from sensorplan import planner

STAGES = {
    "build_problem": "build",
    "check_reachable": "survey check",
    "nsga2": "engine",
}


def _traced(log: dict[str, float]) -> None:
    for attr, name in STAGES.items():
        f = getattr(planner, attr)

        def traced(*a: Any, _f: Any = f, _name: str = name, **k: Any) -> Any:
            t = time.perf_counter()
            try:
                return _f(*a, **k)
            finally:
                log[_name] = log.get(_name, 0.0) + time.perf_counter() - t

        setattr(planner, attr, traced)


def one(scn: sp.Scenario, seed: int, threads: int, log: dict[str, float]) -> dict[str, float]:
    log.clear()
    t, c = time.perf_counter(), time.process_time()
    result = sp.plan(scn, seed=seed, threads=threads)
    wall, cpu = time.perf_counter() - t, time.process_time() - c
    row = {"seed": seed, "wall": wall, "cpu": cpu, **log}
    row["evaluation"] = result.statistics["engine_seconds"]["evaluation"]
    row["around the engine"] = wall - log.get("engine", 0.0)
    return row


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--cold", action="store_true", help="report the process's first plan apart")
    parser.add_argument("--json", type=Path)
    args = parser.parse_args()
    log: dict[str, float] = {}
    _traced(log)
    scn = sp.Scenario.default()
    load_before = os.getloadavg()
    first = one(scn, 1, args.threads, log)
    if args.cold:
        print("first plan in the process: " + ", ".join(f"{k} {v:.3f}" for k, v in first.items() if k != "seed"))
    rows = [one(scn, s, args.threads, log) for s in range(1, args.seeds + 1)]
    load_after = os.getloadavg()
    keys = [k for k in rows[0] if k != "seed"]
    print(f"{args.seeds} plans, {args.threads} threads, load average {load_before[0]:.2f} -> {load_after[0]:.2f}")
    print("| seed | " + " | ".join(keys) + " |")
    print("|---:|" + "---:|" * len(keys))
    for r in rows:
        print(f"| {r['seed']} | " + " | ".join(f"{r[k]:.3f}" for k in keys) + " |")
    print("| median | " + " | ".join(f"{statistics.median(r[k] for r in rows):.3f}" for k in keys) + " |")
    print("| worst | " + " | ".join(f"{max(r[k] for r in rows):.3f}" for k in keys) + " |")
    if args.json:
        args.json.write_text(json.dumps({"first": first, "rows": rows, "load": [load_before, load_after]}, indent=1))


if __name__ == "__main__":
    main()
