"""Progress of a run and of a sweep on the command line: a rich bar on a terminal, plain lines
otherwise (a log, a pipe, CI). Each renderer is the callback its runner calls: :class:`Progress`
after every generation of :func:`sensorplan.plan`, :class:`SweepProgress` as each run of
:func:`sensorplan.sweep.run_sweep` ends."""

from __future__ import annotations

import math
import sys
import time
from typing import Any

import numpy as np
from numpy.typing import NDArray

__all__ = ["PLAIN_EVERY", "Progress", "SweepProgress"]

#: Plain progress: one line every this many generations when stdout is not a terminal.
PLAIN_EVERY = 10


class Progress:
    """Per-generation progress: a rich bar on a terminal, plain lines every PLAIN_EVERY generations
    otherwise. Shows the generation, evaluations per second, the feasible fraction of the population,
    the hypervolume of its feasible plans and the time left.

    The hypervolume is that of the population's feasible plans with both objectives normalised by
    the range seen so far in the run (f1 on a log scale, since it spans orders of magnitude), to the
    reference point (1.1, 1.1): it rises as the front spreads and advances, but the final front's
    figure (convergence.png) is normalised by the final front and differs.
    """

    def __init__(self, generations: int, terminal: bool, out: Any = None) -> None:
        self.generations = generations
        self.terminal = terminal
        self.out = out if out is not None else sys.stdout
        self.started = time.perf_counter()
        self.lo = np.full(2, np.inf)
        self.hi = np.full(2, -np.inf)
        self.bar: Any = None
        self.task: Any = None
        self.feasible = math.nan  # of the last generation

    def __enter__(self) -> Progress:
        if self.terminal:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeRemainingColumn
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(
                TextColumn("generation"),
                MofNCompleteColumn(),
                BarColumn(),
                TextColumn("{task.fields[status]}"),
                TextColumn("left"),
                TimeRemainingColumn(),
                console=Console(file=self.out),
                transient=False,
            )
            self.bar.__enter__()
            self.task = self.bar.add_task("plan", total=self.generations, status="")
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def hypervolume(self, front: NDArray[np.float64]) -> float:
        from .quality import log10_f1, normalised_hypervolume

        if len(front) == 0:
            return 0.0
        G = log10_f1(front)
        if self.lo.shape != (G.shape[1],):  # three objectives with coverage
            self.lo, self.hi = np.full(G.shape[1], np.inf), np.full(G.shape[1], -np.inf)
        self.lo = np.minimum(self.lo, G.min(axis=0))
        self.hi = np.maximum(self.hi, G.max(axis=0))
        return normalised_hypervolume(front, self.lo, self.hi, log_f1=True)

    def __call__(self, generation: int, evaluations: int, feasible: float, front: NDArray[np.float64]) -> bool:
        self.feasible = feasible
        front = np.asarray(front, dtype=float)
        hv = self.hypervolume(front.reshape(len(front), -1) if front.size else front.reshape(0, 2))
        elapsed = time.perf_counter() - self.started
        rate = evaluations / elapsed if elapsed > 0 else 0.0
        status = f"{rate:8,.0f} eval/s  feasible {100 * feasible:5.1f}%  HV {hv:.3f}"
        if self.bar is not None:
            self.bar.update(self.task, completed=generation, status=status)
        elif generation % PLAIN_EVERY == 0 or generation == self.generations:
            left = f"{elapsed / generation * (self.generations - generation):6.1f} s left" if generation else ""
            line = f"generation {generation:4d}/{self.generations}  {status}  {left}"
            print(line.rstrip(), file=self.out, flush=True)
        return False


class SweepProgress:
    """Per-run progress of a sweep: a rich bar on a terminal (runs finished of all, failed, elapsed),
    otherwise one plain line per finished run."""

    def __init__(self, total: int, terminal: bool, out: Any = None) -> None:
        self.total = total
        self.terminal = terminal
        self.out = out if out is not None else sys.stdout
        self.started = time.perf_counter()
        self.bar: Any = None
        self.task: Any = None

    def __enter__(self) -> SweepProgress:
        if self.terminal:
            from rich.console import Console
            from rich.progress import BarColumn, MofNCompleteColumn, TextColumn, TimeElapsedColumn
            from rich.progress import Progress as RichProgress

            self.bar = RichProgress(
                TextColumn("runs"),
                MofNCompleteColumn(),
                BarColumn(),
                TextColumn("{task.fields[status]}"),
                TextColumn("elapsed"),
                TimeElapsedColumn(),
                console=Console(file=self.out),
                transient=False,
            )
            self.bar.__enter__()
            self.task = self.bar.add_task("sweep", total=self.total, status="")
        return self

    def __exit__(self, *exc: Any) -> None:
        if self.bar is not None:
            self.bar.__exit__(*exc)

    def __call__(self, name: str, outcome: str, finished: int, failed: int, total: int, message: str) -> None:
        elapsed = time.perf_counter() - self.started
        if self.bar is not None:
            self.bar.update(self.task, completed=finished, status=f"failed {failed}")
            if outcome == "failed":
                self.bar.console.print(f"failed: {name}: {message}")
        else:
            print(
                f"run {finished:4d}/{total}  {outcome:7s} {name}  ({message})  failed {failed}  {elapsed:7.1f} s",
                file=self.out,
                flush=True,
            )
