"""Running a sweep on Dask: one task per run not done yet, each planning and writing its run
directory itself, so that a killed sweep resumes where it stopped; then the analysis."""

from __future__ import annotations

import json
import logging
import os
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from ..outdir import OutputError, check, read_manifest, write_manifest
from ..run_data import REPORT
from ..scenario import Scenario, ScenarioError
from .analysis import Analysis, analyse
from .layout import ERROR_FILE, FORMAT, RUN_FILE, SWEEP_FILE, is_done, run_dir, write_atomic
from .report import write_sweep_report
from .spec import Sweep, SweepError, SweepRun, scenario_key

__all__ = [
    "CONNECT_TIMEOUT",
    "SweepProgress",
    "SweepResult",
    "default_workers",
    "describe_runs",
    "plan_run",
    "run_sweep",
    "write_sweep_record",
]

#: Seconds to wait for an existing scheduler (--scheduler).
CONNECT_TIMEOUT = 10

#: Called as each run ends: (run name, "skipped" | "done" | "failed", finished, failed, total, message).
SweepProgress = Callable[[str, str, int, int, int, str], Any]


@dataclass
class SweepResult:
    """What a sweep did: run names done now, skipped (done before), failed (name -> one-line error)."""

    outdir: Path
    done: list[str]
    skipped: list[str]
    failed: dict[str, str]
    files: dict[str, Path]
    analysis: Analysis | None = field(default=None, repr=False)


def plan_run(
    scenario: dict[str, Any],
    source: str,
    key: str,
    values: dict[str, Any],
    directory: str,
    threads: int,
    figures: bool = True,
) -> dict[str, Any]:
    """The task of one run (on a worker): plan the scenario and write its directory as ``sensorplan
    run`` does, then run.json last, so that a directory with run.json is complete."""
    from ..planner import plan
    from ..results import write_results

    scn = Scenario.from_dict(scenario, source=source)
    if scenario_key(scn) != key:
        raise ScenarioError(
            f"{source}: the worker resolves the scenario differently from the driver "
            "(another sensorplan version on the cluster?)"
        )
    result = plan(scn, threads=threads)  # InfeasibleScenario when it has no feasible plan: a failed run
    s = result.statistics
    record = {
        "format": FORMAT,
        "key": key,
        "values": values,
        "front_size": len(result),
        "seconds": s["seconds"],
        "evaluations": s["evaluations"],
        "worker_pid": os.getpid(),
    }
    # run.json is one of the set (and in its manifest), so a directory with run.json is complete. The
    # run directory is the sweep's own: force, so that an error.txt of an earlier try does not stop it.
    extra = {RUN_FILE: (json.dumps(record, indent=2) + "\n").encode()}
    write_results(result, directory, figures=figures, force=True, extra=extra)
    return record


def write_sweep_record(sweep: Sweep, outdir: str | Path) -> Path:
    """OUTDIR/sweep.json: the sweep as expanded (axes; every run's name, key and axis values), which
    :func:`analyse` reads."""
    record = {
        "format": FORMAT,
        "name": sweep.name,
        "source": sweep.source,
        "base": sweep.base.source,
        "axes": sweep.axes,
        "threads": sweep.threads,
        "figures": sweep.figures,
        "runs": [{"name": r.name, "key": r.key, "values": r.values} for r in sweep.runs()],
    }
    path = Path(outdir) / SWEEP_FILE
    write_atomic(path, json.dumps(record, indent=2) + "\n")
    return path


def default_workers() -> int:
    return os.cpu_count() or 1


def run_sweep(
    sweep: Sweep,
    outdir: str | Path,
    scheduler: str | None = None,
    workers: int | None = None,
    threads: int | None = None,
    progress: SweepProgress | None = None,
    figures: bool | None = None,
    force: bool = False,
) -> SweepResult:
    """Run every run not done yet on Dask, then write the combined table, the analysis and the figures.

    ``scheduler``: the address of an existing Dask scheduler (its workers must have sensorplan and see
    ``outdir``); default: a LocalCluster of ``workers`` single-threaded processes (default one per
    core). ``threads``: threads of each plan (default: the sweep's ``[run].threads``); ``figures``: draw
    each run's figures (default: ``[run].figures``; the sweep's own figures are always drawn). A failed run is
    recorded (failures.json, its error.txt) and the others go on; it is retried on the next call.
    ``outdir`` must be new, empty or a sweep's output (its manifest); ``force``: any directory, whose
    files other than the sweep's are kept.
    """
    outdir = _prepare(outdir, force)
    threads = sweep.threads if threads is None else threads
    figures = sweep.figures if figures is None else figures
    runs = sweep.runs()
    write_sweep_record(sweep, outdir)
    total = len(runs)
    finished = [is_done(outdir, r) for r in runs]
    skipped = [r.name for r, f in zip(runs, finished, strict=True) if f]
    todo = [r for r, f in zip(runs, finished, strict=True) if not f]
    done: list[str] = []
    failed: dict[str, str] = {}
    for i, name in enumerate(skipped):
        if progress:
            progress(name, "skipped", i + 1, 0, total, "done before")
    if todo:
        with _client(scheduler, workers) as client:
            for run, outcome, message in _submit(client, outdir, todo, threads, figures):
                if outcome == "done":
                    done.append(run.name)
                else:
                    failed[run.name] = message
                if progress:
                    progress(run.name, outcome, len(skipped) + len(done) + len(failed), len(failed), total, message)
    failures = [
        {
            "name": r.name,
            "key": r.key,
            "values": r.values,
            "error": failed[r.name],
            "traceback": str(run_dir(outdir, r) / ERROR_FILE),
        }
        for r in runs
        if r.name in failed
    ]
    write_atomic(outdir / "failures.json", json.dumps(failures, indent=2) + "\n")
    analysis = analyse(outdir)
    if analysis.fronts:
        analysis.files[REPORT] = write_sweep_report(analysis, outdir)
    write_manifest(outdir, "sweep", [SWEEP_FILE, "failures.json", *analysis.files])
    return SweepResult(outdir, done, skipped, failed, analysis.files, analysis)


def rewrite_sweep_report(outdir: str | Path, *, force: bool = False) -> Path:
    """Write a sweep's report.html again from its finished runs (``sensorplan report``), and its
    manifest with it (the report's new SHA-256; every other file kept)."""
    outdir = check(outdir, "sweep", force=force)
    manifest = read_manifest(outdir)
    listed = list(manifest["files"]) if manifest else []
    path = write_sweep_report(analyse(outdir), outdir)
    write_manifest(outdir, "sweep", [*listed, REPORT])
    return path


def _prepare(outdir: str | Path, force: bool) -> Path:
    """Refuse an OUTDIR that is not a sweep's (sensorplan.outdir.check); create it with its manifest."""
    target = check(outdir, "sweep", force=force)
    try:
        target.mkdir(parents=True, exist_ok=True)
        try:
            manifest = read_manifest(target)
        except OutputError:  # damaged: only with force
            manifest = None
        if manifest is None or manifest.get("kind") != "sweep":
            write_manifest(target, "sweep", ())
    except OSError as e:
        raise OutputError(f"{target}: cannot be created: {e.strerror or e}") from None
    return target


class _client:
    """A Dask client: of an existing scheduler, or of a LocalCluster closed on exit."""

    def __init__(self, scheduler: str | None, workers: int | None) -> None:
        self.scheduler, self.workers = scheduler, workers
        self.cluster: Any = None
        self.client: Any = None

    def __enter__(self) -> Any:
        from distributed import Client, LocalCluster

        if self.scheduler:
            try:
                self.client = Client(self.scheduler, timeout=CONNECT_TIMEOUT)
            except (OSError, ValueError) as e:
                raise SweepError(f"--scheduler {self.scheduler}: cannot connect to a Dask scheduler: {e}") from None
            return self.client
        # One single-threaded process per core: a plan holds its worker for its whole run, and the
        # parallelism is across runs. No dashboard (its port may be taken, and nobody looks at it);
        # no memory limit: a plan's memory is bounded by the scenario's own check (scenario.py); and
        # no log lines from the workers: a failed run is reported by the sweep, once, in its words.
        self.cluster = LocalCluster(
            n_workers=self.workers or default_workers(),
            threads_per_worker=1,
            processes=True,
            dashboard_address=None,
            memory_limit=0,
            silence_logs=logging.CRITICAL,
        )
        self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc: Any) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _submit(
    client: Any, outdir: Path, runs: list[SweepRun], threads: int, figures: bool
) -> Iterator[tuple[SweepRun, str, str]]:
    """One task per run; yields (run, "done" | "failed", one-line message) as each ends."""
    from distributed import as_completed

    futures = {
        client.submit(
            plan_run,
            run.scenario.to_dict(),
            run.scenario.source,
            run.key,
            run.values,
            str(run_dir(outdir, run)),
            threads,
            figures,
            pure=False,
        ): run
        for run in runs
    }
    for future in as_completed(futures):
        run = futures[future]
        error = future.exception()
        if error is None:
            record = future.result()
            (run_dir(outdir, run) / ERROR_FILE).unlink(missing_ok=True)
            yield run, "done", f"{record['front_size']} plans, {record['seconds']:.1f} s"
        else:
            message = f"{type(error).__name__}: {' '.join(str(error).split())}"
            text = "".join(traceback.format_exception(type(error), error, future.traceback()))
            d = run_dir(outdir, run)
            d.mkdir(parents=True, exist_ok=True)
            write_atomic(d / ERROR_FILE, text)
            yield run, "failed", message


def describe_runs(sweep: Sweep, outdir: str | Path) -> list[tuple[SweepRun, str]]:
    """Every run with its state in ``outdir``: "done", "failed" (error.txt of a failed try) or "to do"."""
    out = []
    for r in sweep.runs():
        if is_done(outdir, r):
            state = "done"
        elif (run_dir(outdir, r) / ERROR_FILE).is_file():
            state = "failed"
        else:
            state = "to do"
        out.append((r, state))
    return out
