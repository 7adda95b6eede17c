"""CPU seconds of the stages of `sensorplan run` that are not the plan, per source tree: what a
machine shared with other work can still compare (wall times there are mostly the others' load).

imports        `import sensorplan.cli` and what `run` imports before it plans, in a fresh process
               (best of --repeat); and the figures' modules (matplotlib, its 3-D axes, plotly)
tasks          each task of the render (render.TASKS: a figure in its formats, or the report), drawn
               in one process from the same run's files (plans.json read back), best of --repeat
workers        the figure tasks as `sensorplan run` shares them between its two workers, each share
               drawn in a process forked after the imports (and the warm-up drawing, where the tree
               has one: render._warm), and after the figures built once before the fork (where the
               tree has render.build_figures), as the workers are (figure_workers.layout where the
               tree has it: three shares): best of --repeat

.venv/bin/python benchmarks/bench_run_stages.py [--repeat 5] [--tree /path/to/other/python]
"""

from __future__ import annotations

import argparse
import json
import os
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]

IMPORTS = r"""
import os, sys, json
def cpu():
    t = os.times(); return t.user + t.system
import sensorplan.cli, sensorplan.planner, sensorplan.results, sensorplan.run_data, sensorplan.scenario
a = cpu()
import matplotlib.figure, matplotlib.backends.backend_agg, mpl_toolkits.mplot3d, plotly.offline
print(json.dumps({"sensorplan": a, "figures": cpu() - a, "sweep imported": "sensorplan.sweep" in sys.modules}))
"""

TASKS = r"""
import json, pathlib, sys, tempfile, time
from sensorplan.results import read_results
from sensorplan.render import TASKS, _JOB, _preload, _run
_preload()
data = read_results(sys.argv[1])
data.ensure_geometry()
_JOB.update(data=data, outdir=pathlib.Path(tempfile.mkdtemp()), timings={})
best = {}
for _ in range(int(sys.argv[2])):
    for task, _cost in TASKS:
        t = time.process_time()
        _run([task])
        key = task[0] + (":" + ",".join(task[1]) if task[1] else "")
        best[key] = min(best.get(key, 1e9), time.process_time() - t)
print(json.dumps(best))
"""

WORKERS = r"""
import json, os, pathlib, sys, tempfile, time
from sensorplan.results import read_results
from sensorplan import render
render._preload()
if hasattr(render, "_warm"):
    render._warm()
data = read_results(sys.argv[1])
data.ensure_geometry()
render._JOB.update(data=data, outdir=pathlib.Path(tempfile.mkdtemp()), timings={})
figures = tuple(t for t in render.TASKS if t[0][0] != "report")
shares = render.groups(2, figures) if hasattr(render, "_warm") else render.groups(2)

def forked(work):
    r, w = os.pipe()
    pid = os.fork()
    if pid == 0:
        os.write(w, json.dumps(work()).encode())
        os._exit(0)
    os.close(w)
    os.waitpid(pid, 0)
    with os.fdopen(r) as f:
        return json.load(f)

def share_cpu(share):
    t = time.process_time()
    render._run(share)
    return time.process_time() - t

def first_worker():  # as the first figure worker: the shared figures built before the fork (wave 7)
    out = {}
    if hasattr(render, "build_figures"):
        t = time.process_time()
        render._JOB["built"] = render.build_figures(data)
        out["built before the fork (" + ",".join(render.SHARED) + ")"] = time.process_time() - t
    for share in shares:
        key = " + ".join(n + (":" + ",".join(f) if f else "") for n, f in share)
        out[key] = forked(lambda share=share: share_cpu(share))
    return out

try:  # wave 7: the front and the convergence in a worker of their own, the networks SVG and PNG in two
    from sensorplan.figure_workers import layout
    early, late = layout([t for t, _ in figures])
    shares = [early, *late]
except ImportError:
    pass

best = {}
for _ in range(int(sys.argv[2])):
    for key, cpu in forked(first_worker).items():
        best[key] = min(best.get(key, 1e9), cpu)
print(json.dumps(best))
"""


def _python(code: str, tree: str, *args: str) -> dict[str, object]:
    out = subprocess.run(
        [sys.executable, "-c", code, *args],
        env=dict(os.environ, PYTHONPATH=tree),
        check=True,
        capture_output=True,
        text=True,
    )
    result: dict[str, object] = json.loads(out.stdout)
    return result


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--repeat", type=int, default=5)
    ap.add_argument("--tree", help="another python/ source tree to compare (before)")
    args = ap.parse_args()
    trees = {"this tree": str(ROOT / "python"), **({"--tree": args.tree} if args.tree else {})}
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    with tempfile.TemporaryDirectory() as tmp:
        run = Path(tmp) / "run"
        subprocess.run(
            [sys.executable, "-m", "sensorplan", "run", "-o", str(run)],
            env=dict(os.environ, PYTHONPATH=trees["this tree"]),
            check=True,
            stdout=subprocess.DEVNULL,
        )
        imports: dict[str, list[dict[str, object]]] = {name: [] for name in trees}
        tasks: dict[str, list[dict[str, object]]] = {name: [] for name in trees}
        workers: dict[str, list[dict[str, object]]] = {name: [] for name in trees}
        for _ in range(args.repeat):  # the trees take turns, so that the load falls on both alike
            for name, tree in trees.items():
                imports[name].append(_python(IMPORTS, tree))
        for name, tree in trees.items():
            tasks[name].append(_python(TASKS, tree, str(run), str(args.repeat)))
            workers[name].append(_python(WORKERS, tree, str(run), str(args.repeat)))
    for name in trees:
        sensorplan = min(float(str(r["sensorplan"])) for r in imports[name])
        figures = min(float(str(r["figures"])) for r in imports[name])
        sweep = imports[name][0]["sweep imported"]
        best = tasks[name][0]
        total = sum(float(str(v)) for v in best.values())
        print(f"{name} ({trees[name]}):")
        print(f"  imports: sensorplan {sensorplan:.3f} s (sensorplan.sweep imported: {sweep}), figures {figures:.3f} s")
        print("  tasks: " + ", ".join(f"{k} {float(str(v)):.3f} s" for k, v in best.items()) + f"; all {total:.3f} s")
        shares = workers[name][0]
        print(
            "  workers: "
            + ", ".join(f"{k} {float(str(v)):.3f} s" for k, v in shares.items())
            + f"; longest share {max(float(str(v)) for k, v in shares.items() if not k.startswith('built')):.3f} s"
        )


if __name__ == "__main__":
    main()
