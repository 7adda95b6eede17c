"""Drawing a run's figures and its report at once: each in a worker process, forked from this one.

The static figures (:mod:`sensorplan.plotting`) and the report (:mod:`sensorplan.report`) are
independent and mostly single-threaded Python (matplotlib's Agg renderer, JSON): drawn one after the
other they took longer than the plan itself. Forked workers inherit the run data and the imported
modules, so a task costs no pickling and no import; the longest (the networks figure's PNG) sets the
time. Where forking is not possible or not allowed (no ``fork`` start method, a daemonic process such
as a Dask worker, one core) everything is drawn here, one after the other: the files are the same.
"""

from __future__ import annotations

import multiprocessing
import os
from pathlib import Path
from typing import Any

from .run_data import FIGURES, RunData

__all__ = ["TASKS", "render_outputs"]

#: The tasks, longest first: (figure stem, file formats), or ("report", ()).
TASKS: tuple[tuple[str, tuple[str, ...]], ...] = (
    ("networks", ("png",)),
    ("front", ("png", "svg")),
    ("networks", ("svg",)),
    ("convergence", ("png", "svg")),
    ("report", ()),
)

_JOB: dict[str, Any] = {}


def _run(task: tuple[str, tuple[str, ...]]) -> list[str]:
    from .plotting import PLOTS, render_figures
    from .report import write_report

    name, formats = task
    data, outdir, timings = _JOB["data"], _JOB["outdir"], _JOB["timings"]
    if name == "report":
        return [str(write_report(data, outdir, timings))]
    return [str(p) for p in render_figures({name: PLOTS[name]}, data, outdir, formats)]


def _workers() -> int:
    if "fork" not in multiprocessing.get_all_start_methods() or multiprocessing.current_process().daemon:
        return 1
    return min(len(TASKS), len(os.sched_getaffinity(0)))


def render_outputs(
    data: RunData, outdir: str | Path, *, timings: dict[str, Any] | None = None, workers: int | None = None
) -> list[Path]:
    """Write the figures (PNG and SVG) and report.html of ``data`` into ``outdir``; ``workers``
    processes (default: one per core, at most one per task; 1: all here)."""
    from concurrent.futures import ProcessPoolExecutor

    data.ensure_geometry()  # once, here, rather than in every worker
    workers = _workers() if workers is None else workers
    _JOB.update(data=data, outdir=Path(outdir), timings=timings)
    try:
        if workers <= 1:
            done = [_run(t) for t in TASKS]
        else:
            with ProcessPoolExecutor(workers, mp_context=multiprocessing.get_context("fork")) as pool:
                done = list(pool.map(_run, TASKS))
    finally:
        _JOB.clear()
    assert {t[0] for t in TASKS} == {*FIGURES, "report"}
    return [Path(p) for paths in done for p in paths]
