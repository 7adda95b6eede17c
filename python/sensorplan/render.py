"""Drawing a run's figures and its report at once: each in a worker process, forked from this one.

The static figures (:mod:`sensorplan.plotting`) and the report (:mod:`sensorplan.report`) are
independent and mostly single-threaded Python (matplotlib's Agg renderer, JSON): drawn one after the
other they took longer than the plan itself. Forked workers inherit the run data and the imported
modules, so a task costs no pickling and no import; the longest (the networks figure's PNG) sets the
time. Where forking is not possible or not allowed (no ``fork`` start method, a daemonic process such
as a Dask worker, one core) everything is drawn here, one after the other: the files are the same.
"""

from __future__ import annotations

import contextlib
import multiprocessing
import os
import threading
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .run_data import FIGURES, RunData

if TYPE_CHECKING:
    from matplotlib.figure import Figure

__all__ = [
    "SHARED",
    "TASKS",
    "build_figures",
    "draw_tasks",
    "groups",
    "preload_in_background",
    "prepare_worker",
    "render_outputs",
    "worker_count",
]

#: The tasks, with their cost relative to the longest (measured: benchmarks/bench_run.py), longest first:
#: (figure stem, file formats) or ("report", ()).
#: Measured in the figure workers (bench_run_stages.py "workers"), the networks figure built
#: once before them (:data:`SHARED`): its SVG longer than its PNG, the front (built with a layout pass,
#: then two log-axis drawings) between the two, the convergence.
TASKS: tuple[tuple[tuple[str, tuple[str, ...]], float], ...] = (
    (("networks", ("svg",)), 1.0),
    (("front", ("png", "svg")), 0.88),
    (("networks", ("png",)), 0.82),
    (("convergence", ("png", "svg")), 0.56),
    (("report", ()), 0.33),
)

#: The figures the figure workers build once, before the first forks the second, which inherits them:
#: the networks figure, saved as SVG by one worker and as PNG by the other (:mod:`sensorplan.figure_workers`).
SHARED: tuple[str, ...] = ("networks",)

_JOB: dict[str, Any] = {}


def _run(tasks: list[tuple[str, tuple[str, ...]]]) -> list[str]:
    from .plotting import PLOTS, render_figures
    from .report import write_report

    data, outdir, timings = _JOB["data"], _JOB["outdir"], _JOB["timings"]
    built: dict[str, Figure] = _JOB.get("built", {})
    written = []
    for name, formats in tasks:
        if name == "report":
            written.append(str(write_report(data, outdir, timings)))
        else:
            draw = (lambda _data, fig=built[name]: fig) if name in built else PLOTS[name]
            written += [str(p) for p in render_figures({name: draw}, data, outdir, formats)]
    return written


def build_figures(data: RunData, names: tuple[str, ...] = SHARED) -> dict[str, Figure]:
    """The figures ``names`` of ``data``, built and ready to save (:func:`draw_tasks` saves them):
    built once in a process that then forks, each child saving them in its own formats."""
    from .plotting import PLOTS, figure_rc

    built = {}
    with figure_rc():
        for name in names:
            built[name] = fig = PLOTS[name](data)
            _prime(fig)
    return built


def _prime(fig: Figure) -> None:
    """Make the ticks of every axis of ``fig`` now, which its first drawing would make (with its limits
    set, the locator gives their number): about 0.05 s for the 18 axes of the networks figure. Built
    before a fork, they are made once for both formats instead of once in each worker."""
    for ax in fig.axes:
        for axis in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)):
            if axis is not None:
                axis.get_major_ticks()


def draw_tasks(
    data: RunData,
    outdir: str | Path,
    tasks: list[tuple[str, tuple[str, ...]]],
    built: dict[str, Figure] | None = None,
) -> list[str]:
    """Draw ``tasks`` (of :data:`TASKS`) of ``data`` into ``outdir`` here, the figures of ``built``
    (:func:`build_figures`) saved as they are; the paths written."""
    _JOB.update(data=data, outdir=Path(outdir), timings=None, built=built or {})
    try:
        return _run(tasks)
    finally:
        _JOB.clear()


def worker_count() -> int:
    """How many processes :func:`render_outputs` draws in by default (1: no fork here)."""
    return _workers()


def prepare_worker() -> None:
    """Import what the figures need and draw the warm-up figure (:func:`_warm`), in a process that
    will draw figures or fork workers that do."""
    _preload()
    _warm()


def _workers() -> int:
    if "fork" not in multiprocessing.get_all_start_methods() or multiprocessing.current_process().daemon:
        return 1
    return min(len(TASKS), len(os.sched_getaffinity(0)))


def groups(
    workers: int, tasks: tuple[tuple[tuple[str, tuple[str, ...]], float], ...] = TASKS
) -> list[list[tuple[str, tuple[str, ...]]]]:
    """The ``tasks`` shared among ``workers`` processes, longest first onto the least loaded (LPT)."""
    bins: list[list[tuple[str, tuple[str, ...]]]] = [[] for _ in range(max(1, min(workers, len(tasks))))]
    load = [0.0] * len(bins)
    for task, cost in tasks:
        b = load.index(min(load))
        bins[b].append(task)
        load[b] += cost
    return bins


def render_outputs(
    data: RunData, outdir: str | Path, *, timings: dict[str, Any] | None = None, workers: int | None = None
) -> list[Path]:
    """Write the figures (PNG and SVG) and report.html of ``data`` into ``outdir`` with ``workers``
    processes: this one and ``workers - 1`` forked from it (default: one per core, at most one per
    task; 1: all here)."""
    from concurrent.futures import ProcessPoolExecutor

    data.ensure_geometry()  # once, here, rather than in every worker
    shares = groups(_workers() if workers is None else workers)
    _JOB.update(data=data, outdir=Path(outdir), timings=timings)
    _join_preload()  # no import half done in another thread when this process forks
    try:
        if len(shares) == 1:
            done = [_run(shares[0])]
        else:
            _preload()  # imported once here, inherited by every worker
            with ProcessPoolExecutor(len(shares) - 1, mp_context=multiprocessing.get_context("fork")) as pool:
                others = [pool.submit(_run, share) for share in shares[1:]]
                done = [_run(shares[0])] + [f.result() for f in others]
    finally:
        _JOB.clear()
    assert {t[0][0] for t in TASKS} == {*FIGURES, "report"}
    return [Path(p) for paths in done for p in paths]


def _preload() -> None:
    """matplotlib (with its 3-D axes and the Agg canvas) and plotly, imported before the fork."""
    import importlib

    for module in ("matplotlib.figure", "matplotlib.backends.backend_agg", "mpl_toolkits.mplot3d", "plotly.offline"):
        importlib.import_module(module)


def _warm() -> None:
    """Draw a small figure once in each backend (Agg and SVG): the fonts, the log axis (its labels as
    the front writes them, as text: no mathtext parser is built), the 3-D axes and the SVG backend are
    loaded and cached here, once, rather than in every worker forked after this (docs/benchmarks.md).
    Draws nothing to disk."""
    import io

    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    from .plotting import figure_rc, plain_log_labels

    fig = Figure(figsize=(3.0, 2.0), dpi=50)
    FigureCanvasAgg(fig)
    ax = fig.add_subplot(1, 2, 1)
    ax.plot([1e-5, 1e-3], [0.0, 1.0], label="x")
    ax.set_xscale("log")
    plain_log_labels(ax.xaxis)
    ax.set_title("m² 0.1", fontweight="bold")
    ax.annotate("A", (1e-4, 0.5), fontweight="bold", fontsize=13)
    ax.legend()
    ax3 = fig.add_subplot(1, 2, 2, projection="3d")
    ax3.scatter([0.0], [0.0], [0.0])
    ax3.text(0.0, 0.0, 0.0, " 1", fontsize=8)
    ax3.set_xlabel("x [m]", fontsize=8)
    with figure_rc():
        for ext in ("png", "svg"):
            fig.savefig(io.BytesIO(), format=ext)


_PRELOADING: list[threading.Thread] = []


def preload_in_background() -> None:
    """Import what the figures and the report need (:func:`_preload`, about 0.45 s of CPU) in a
    thread, while this one plans: the engine runs without the GIL, so the imports leave the path
    from the end of the plan to the files (docs/benchmarks.md). :func:`render_outputs` waits for it.
    A failed import is left to the drawing, which imports again and reports it."""

    def quietly() -> None:
        with contextlib.suppress(Exception):  # the drawing imports these again and raises there
            _preload()

    if not _PRELOADING:
        _PRELOADING.append(threading.Thread(target=quietly, name="sensorplan-preload", daemon=True))
        _PRELOADING[0].start()


def _join_preload() -> None:
    while _PRELOADING:
        _PRELOADING.pop().join()
