"""The figure workers of ``sensorplan run``, started before the plan.

``sensorplan run`` forks one process as it starts (:meth:`FigureWorkers.start`), before it builds
the problem. While this process builds the problem (one core) and the engine plans (every core), that
process imports matplotlib and draws a small figure in each backend (:func:`sensorplan.render.prepare_worker`:
the fonts, the mathtext parser, the 3-D axes), then waits. Given the run's data
(:meth:`FigureWorkers.submit`, pickled: a few MB, without the robot, which the figures do not need)
it forks a worker for the front and the convergence, builds the networks figure (``render.SHARED``:
its artists and ticks, a quarter of its cost), forks another worker, inheriting it, for its PNG and
saves its SVG itself (:func:`layout`); they draw into a directory of their own, while this process
writes plans.json, front.csv and report.html; :meth:`FigureWorkers.render` then moves the figures
into the new set of files. So the imports no longer take CPU from the engine nor time after the
plan, the networks figure is built once, no core waits while it is, and this process imports no
matplotlib.

The files are the ones :func:`sensorplan.render.render_outputs` writes (it is the fallback: no
``fork``, a single core, a daemonic process, or the worker gone). An error in a worker (a full disk,
say) is raised here, after both workers are done, as if the figure had been drawn here.
"""

from __future__ import annotations

import contextlib
import dataclasses
import gc
import multiprocessing
import os
import pickle
import shutil
import tempfile
from multiprocessing.connection import Connection
from pathlib import Path
from typing import Any

from .run_data import RunData

__all__ = ["FigureWorkers", "layout"]

Share = list[tuple[str, tuple[str, ...]]]


class FigureWorkers:
    """A forked process holding matplotlib imported and warm, to draw one run's figures."""

    def __init__(self, conn: Connection, pid: int) -> None:
        self._conn: Connection | None = conn
        self._pid = pid
        self._drawing: Path | None = None  # where the workers draw, once the data is sent

    @classmethod
    def start(cls) -> FigureWorkers | None:
        """Fork the worker now (None where :func:`sensorplan.render.render_outputs` would not fork)."""
        from .render import worker_count

        if worker_count() < 2:
            return None
        parent, child = multiprocessing.Pipe()
        pid = os.fork()
        if pid == 0:  # pragma: no cover (the child; its work is checked through the files it writes)
            parent.close()
            code = 1
            try:
                _serve(child)
                code = 0
            finally:
                os._exit(code)  # no atexit handler, no flush of the parent's buffers
        child.close()
        return cls(parent, pid)

    def submit(self, data: RunData) -> None:
        """Send the run's data: the workers start drawing now, into a directory of their own, while
        this process writes the run's other files; :meth:`render` moves the figures into OUTDIR."""
        from .render import TASKS

        if self._conn is None or self._drawing is not None:
            return
        geo = data.ensure_geometry()
        light = dataclasses.replace(data, geometry=dataclasses.replace(geo, robot=None))
        figures = [t for t, _ in TASKS if t[0] != "report"]
        self._drawing = Path(tempfile.mkdtemp(prefix="sensorplan-figures-"))
        try:
            self._conn.send((light, str(self._drawing), figures))
        except OSError:  # the worker is gone: render() draws here
            self._stop()

    def render(self, data: RunData, outdir: str | Path, timings: dict[str, Any] | None = None) -> list[Path]:
        """Write the figures (drawn by the workers) and report.html (here, meanwhile) into ``outdir``:
        the files of :func:`sensorplan.render.render_outputs`. Once; the workers end after it."""
        from .render import render_outputs
        from .report import write_report

        try:
            self.submit(data)
            conn, self._conn = self._conn, None
            if conn is None:  # the worker is gone: draw here
                return render_outputs(data, outdir, timings=timings)
            replies: list[tuple[str, Any]] | None = None
            try:
                report = write_report(data, outdir, timings)
            finally:  # the workers are done (or dead) before this returns or raises
                with contextlib.suppress(OSError, EOFError):
                    replies = conn.recv()
                self._reap(conn)
            if replies is None:  # the worker died (killed, say): the figures drawn here, as without it
                return render_outputs(data, outdir, timings=timings)
            for status, value in replies:
                if status == "error":
                    raise value
            drawn = [Path(p) for status, value in replies for p in value]
            return [Path(shutil.move(p, Path(outdir) / p.name)) for p in drawn] + [report]
        finally:
            self._remove_drawing()

    def close(self) -> None:
        """End the workers if :meth:`render` did not run (the plan failed, say)."""
        if self._conn is not None:
            with contextlib.suppress(OSError):
                self._conn.send(None)
            self._stop()
        self._remove_drawing()

    def _stop(self) -> None:
        conn, self._conn = self._conn, None
        self._reap(conn)

    def _remove_drawing(self) -> None:
        if self._drawing is not None:
            shutil.rmtree(self._drawing, ignore_errors=True)

    def _reap(self, conn: Connection | None) -> None:
        if conn is not None:
            conn.close()
        with contextlib.suppress(ChildProcessError):
            os.waitpid(self._pid, 0)


def _attempt(data: RunData, outdir: str, share: Share, built: dict[str, Any]) -> tuple[str, Any]:
    from .render import draw_tasks

    try:
        return "ok", draw_tasks(data, outdir, share, built)
    except Exception as e:
        return _error(e)


def _error(e: Exception) -> tuple[str, Any]:
    """An error, as sent back to be raised by the parent (as a RuntimeError if it does not pickle and
    unpickle: an exception whose ``__init__`` takes other arguments than its ``args`` pickles but
    fails to load in the parent)."""
    try:
        pickle.loads(pickle.dumps(e))
    except Exception:
        e = RuntimeError(f"{type(e).__name__}: {e}")
    return "error", e


def layout(tasks: list[tuple[str, tuple[str, ...]]]) -> tuple[Share, list[Share]]:
    """How the figure workers share ``tasks``: the tasks of figures not in ``render.SHARED`` (the
    front, the convergence), drawn by a worker forked as the data arrives; then one share per format
    of the shared figures (the networks SVG, its PNG), drawn once they are built, the first by the
    worker that built them, each other by a worker it forks then. So no core waits while the
    networks figure is built (docs/benchmarks.md)."""
    from .render import SHARED

    early = [t for t in tasks if t[0] not in SHARED]
    late = [[t] for t in tasks if t[0] in SHARED]
    return early, late


def _fork(data: RunData, outdir: str, shares: list[Share], built: dict[str, Any]) -> tuple[int, Connection]:
    """A worker forked to draw ``shares``; its replies come through the connection returned."""
    theirs, mine = multiprocessing.Pipe(duplex=False)
    pid = os.fork()
    if pid == 0:
        theirs.close()
        try:
            mine.send([_attempt(data, outdir, share, built) for share in shares])
        finally:
            os._exit(0)
    mine.close()
    return pid, theirs


def _serve(conn: Connection) -> None:  # pragma: no cover (runs in the forked worker)
    from .render import SHARED, build_figures, prepare_worker

    with contextlib.suppress(Exception):  # a failed import is left to the drawing, which reports it
        prepare_worker()
    # What is imported and warmed now lives until the worker ends: out of the collector's sight, its
    # passes over the figures' many short-lived objects no longer walk the modules' (docs/benchmarks.md).
    gc.freeze()
    try:
        job = conn.recv()
    except (EOFError, OSError, KeyboardInterrupt):
        return
    if job is None:
        return
    data, outdir, tasks = job
    early, late = layout(tasks)
    others = [_fork(data, outdir, [early], {})] if early and late else []  # drawing while this one builds
    replies = []
    if late:
        # The figures saved in several formats (the networks figure: SVG here, PNG in another worker)
        # built once, before the fork.
        try:
            built = build_figures(data, tuple(n for n in SHARED if any(share[0][0] == n for share in late)))
        except Exception as e:
            replies.append(_error(e))
        else:
            others += [_fork(data, outdir, [share], built) for share in late[1:]]
            replies.append(_attempt(data, outdir, late[0], built))
    else:
        replies.append(_attempt(data, outdir, early, {}))
    for pid, theirs in others:
        try:
            replies += theirs.recv()
        except (EOFError, OSError):
            replies.append(("error", RuntimeError("a figure worker ended without a word")))
        theirs.close()
        os.waitpid(pid, 0)
    conn.send(replies)
