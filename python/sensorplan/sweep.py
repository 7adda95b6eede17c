"""Sweeps: many plans over the Cartesian product of scenario settings, run on Dask, then compared.

A sweep file (TOML) names a base scenario and the axes to vary::

    name = "cameras"
    base = "my_scenario.toml"          # optional, relative to this file; absent: the paper experiment
    [axes]
    "network.cameras" = [2, 4, 6, 8, 12]
    "nsga2.seed" = "1..10"              # an inclusive integer range, or a list
    [run]
    threads = 1                         # threads of each plan
    figures = true                      # each run's figures (as `sensorplan run`); false saves ~2.5 s a run

Every run is an ordinary plan of the base scenario with one value of every axis. Runs go to a
``distributed`` cluster (a LocalCluster of one single-threaded worker process per core by default,
or an existing scheduler), one task per run; each task plans and writes its run directory itself, so
finished runs are on disk as soon as they finish and a killed sweep resumes where it stopped.

``OUTDIR`` after a sweep::

    sweep.json          the sweep as expanded: axes, and every run's name, key and axis values
    runs/<name>/        what ``sensorplan run`` writes, plus run.json (key and axis values, written last)
                        or error.txt (the traceback of a failed run)
    failures.json       the failed runs: name, key, axis values, one-line error
    fronts.csv          every front plan of every finished run, with its run's axis values
    runs.csv            per run: status, front size, hypervolume
    attainment.csv      per setting: the 25/50/75 % attainment surfaces of its runs' fronts over seeds
    hypervolume.csv     per setting: hypervolume over seeds (mean, std, quartiles)
    cameras_law.csv     with a network.cameras axis: the best f1 per number of cameras and its c/n fit
    fronts.png/.svg, hypervolume.png/.svg   the figures

A run's identity is its key: the SHA-256 of its resolved scenario (``Scenario.to_dict()``, keys
sorted). A run is done when its run.json holds that key and its plans.json reads back; anything else
is planned (again) on the next ``run_sweep`` of the same OUTDIR.

A *setting* is one combination of every axis but ``nsga2.seed``, which is the replicate axis: the
attainment surfaces and the spread of the hypervolume are taken over the seeds of a setting.
"""

from __future__ import annotations

import csv
import hashlib
import io
import itertools
import json
import logging
import math
import os
import re
import tempfile
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Annotated, Any

import numpy as np
from numpy.typing import NDArray
from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from .kinematics import data_path
from .scenario import Scenario, ScenarioError, _describe, _overlay, read_toml

if TYPE_CHECKING:
    from .results import RunData

__all__ = ["Analysis", "Sweep", "SweepError", "SweepResult", "SweepRun", "analyse", "run_sweep"]

#: The replicate axis: settings are compared over its values.
SEED_AXIS = "nsga2.seed"
#: Attainment levels drawn and written (percent of a setting's runs attaining a point).
PERCENTILES = (25, 50, 75)
#: Hypervolume reference point in the sweep's normalised objective space (see :func:`hv_space`).
HV_REFERENCE = (1.1, 1.1)
RUN_FILE = "run.json"
ERROR_FILE = "error.txt"
SWEEP_FILE = "sweep.json"
FORMAT = "sensorplan-sweep/1"
#: Seconds to wait for an existing scheduler (--scheduler).
CONNECT_TIMEOUT = 10

#: Called as each run ends: (run name, "skipped" | "done" | "failed", finished, failed, total, message).
SweepProgress = Callable[[str, str, int, int, int, str], Any]


class SweepError(ScenarioError):
    """A sweep that cannot be run: the message names the file, the axis and the reason (or the
    scheduler that cannot be reached)."""


_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*$")


class _RunSection(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    threads: Annotated[int, Field(ge=0)] = 1  # 0: all cores for each plan
    figures: bool = True  # each run's figures, as `sensorplan run` draws them (about 2.5 s a run)


class _SweepFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    name: Annotated[str, Field(min_length=1)]
    base: str = ""
    axes: dict[str, Any]
    run: _RunSection = Field(default_factory=_RunSection)

    @field_validator("axes")
    @classmethod
    def _axes(cls, axes: dict[str, Any]) -> dict[str, list[Any]]:
        if not axes:
            raise ValueError("name at least one axis, e.g. \"network.cameras\" = [2, 4, 6]")
        return {key: _axis_values(key, values) for key, values in axes.items()}


def _axis_values(key: str, values: Any) -> list[Any]:
    """An axis's values from a list or an inclusive integer range "a..b"."""
    if isinstance(values, str):
        m = _RANGE.match(values)
        if not m:
            raise ValueError(f"axis {key}: {values!r} is neither a list nor an integer range 'low..high'")
        lo, hi = int(m.group(1)), int(m.group(2))
        if lo > hi:
            raise ValueError(f"axis {key}: empty range {values!r} (low > high)")
        return list(range(lo, hi + 1))
    if isinstance(values, dict):  # TOML read an unquoted network.cameras = [...] as a table
        inner = next(iter(values), "key")
        raise ValueError(f"axis {key}: quote a dotted axis key, e.g. \"{key}.{inner}\" = [...]")
    if not isinstance(values, list):
        raise ValueError(f"axis {key}: give a list of values or a range 'low..high', got {values!r}")
    if not values:
        raise ValueError(f"axis {key}: no values")
    seen = [json.dumps(v, sort_keys=True, default=str) for v in values]
    dup = next((v for v, s in zip(values, seen, strict=True) if seen.count(s) > 1), None)
    if dup is not None:
        raise ValueError(f"axis {key}: value {dup!r} given twice")
    return list(values)


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its directory name, its axis values, its scenario and its key."""

    name: str
    values: dict[str, Any]
    scenario: Scenario = field(repr=False)
    key: str


def bundled_sweeps() -> list[str]:
    """Names of the sweep files shipped in the package (``data/sweeps``)."""
    return sorted(p.stem for p in data_path("sweeps").glob("*.toml"))


def scenario_key(scenario: Scenario) -> str:
    """A run's identity: the SHA-256 of its resolved scenario (canonical JSON, keys sorted)."""
    text = json.dumps(scenario.to_dict(), sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode()).hexdigest()


class Sweep:
    """A validated sweep: the base scenario, the axes and every run (all validated at construction)."""

    def __init__(self, spec: _SweepFile, base: Scenario, source: str, base_dir: Path | None) -> None:
        self.name = spec.name
        self.base = base
        self.axes: dict[str, list[Any]] = dict(spec.axes)
        self.threads = spec.run.threads
        self.figures = spec.run.figures
        self.source = source
        self._runs = self._expand(base_dir)

    @classmethod
    def load(cls, path: str | Path) -> Sweep:
        """Read and validate a sweep file (or a bundled sweep by name, e.g. ``cameras``); every run's
        scenario is validated too."""
        path = Path(path)
        if not path.exists() and path.name == str(path) and not path.suffix and path.name in bundled_sweeps():
            path = data_path("sweeps", f"{path.name}.toml")
        data = read_toml(path, "sweep", SweepError)
        return cls.from_dict(data, source=str(path), base_dir=path.resolve().parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>", base_dir: Path | None = None) -> Sweep:
        unknown = sorted(set(data) - set(_SweepFile.model_fields))
        if unknown:  # before pydantic, which would first say what is missing
            raise SweepError(f"{source}: {unknown[0]}: unknown key (known: {', '.join(_SweepFile.model_fields)})")
        try:
            spec = _SweepFile.model_validate(data)
        except ValidationError as e:
            raise SweepError(_describe(e, source)) from None
        if spec.base:
            p = Path(spec.base).expanduser()
            base_path = p if p.is_absolute() or base_dir is None else base_dir / p
            try:
                base = Scenario.load(base_path)
            except FileNotFoundError:
                raise FileNotFoundError(f"{source}: base: scenario file not found: {base_path}") from None
        else:
            base = Scenario.default()
        return cls(spec, base, source, base_dir)

    def runs(self) -> list[SweepRun]:
        """Every run, in the order of the Cartesian product (the last axis varying fastest)."""
        return list(self._runs)

    def __len__(self) -> int:
        return len(self._runs)

    def __repr__(self) -> str:
        axes = ", ".join(f"{k} ({len(v)})" for k, v in self.axes.items())
        return f"Sweep({self.name!r}, {len(self)} runs over {axes})"

    def _expand(self, base_dir: Path | None) -> list[SweepRun]:
        base = self.base.model_dump(mode="json")
        for key in self.axes:
            _check_axis_key(base, key, self.source)
        combos = list(itertools.product(*self.axes.values()))
        names = _run_names(list(self.axes), combos)
        runs: list[SweepRun] = []
        keys: dict[str, str] = {}
        for name, combo in zip(names, combos, strict=True):
            values = dict(zip(self.axes, combo, strict=True))
            source = f"{self.source} (run {name})"
            try:
                scn = Scenario.from_dict(_overlay(base, _nested(values), source), source=source, base_dir=base_dir)
            except ScenarioError as e:
                raise SweepError(str(e)) from None
            key = scenario_key(scn)
            if key in keys:
                raise SweepError(f"{self.source}: runs {keys[key]} and {name} are the same scenario")
            keys[key] = name
            runs.append(SweepRun(name, values, scn, key))
        return runs


def _check_axis_key(base: dict[str, Any], key: str, source: str) -> None:
    node: Any = base
    parts = key.split(".")
    for depth, part in enumerate(parts):
        if not isinstance(node, dict) or part not in node:
            where = ".".join(parts[:depth]) or "the scenario"
            known = ", ".join(sorted(node)) if isinstance(node, dict) else "none: it is a value"
            raise SweepError(f"{source}: axes: {key!r} is not a scenario key (keys of {where}: {known})")
        node = node[part]


def _nested(values: dict[str, Any]) -> dict[str, Any]:
    """{"network.cameras": 4} -> {"network": {"cameras": 4}}."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        *sections, leaf = key.split(".")
        node = out
        for s in sections:
            node = node.setdefault(s, {})
        node[leaf] = value
    return out


def _short(value: Any) -> str:
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return ",".join(_short(v) for v in value)
    text = repr(value) if isinstance(value, float) else str(value)
    return re.sub(r"[^A-Za-z0-9.,+-]+", "-", text).strip("-") or "-"


def _run_names(axes: list[str], combos: list[tuple[Any, ...]]) -> list[str]:
    """Readable, filesystem-safe, unique directory names: cameras=4_seed=3. An axis is named by its
    last part unless two axes share it; names that still collide get the value's hash."""
    last = [a.split(".")[-1] for a in axes]
    labels = [lbl if last.count(lbl) == 1 else a.replace(".", "-") for a, lbl in zip(axes, last, strict=True)]
    names = ["_".join(f"{lbl}={_short(v)}" for lbl, v in zip(labels, combo, strict=True))[:200] for combo in combos]
    return [name + "_" + hashlib.sha256(json.dumps(combo, default=str).encode()).hexdigest()[:8]
            if names.count(name) > 1 else name for name, combo in zip(names, combos, strict=True)]


# -- running ----------------------------------------------------------------------------------------
@dataclass
class SweepResult:
    """What a sweep did: run names done now, skipped (done before), failed (name -> one-line error)."""

    outdir: Path
    done: list[str]
    skipped: list[str]
    failed: dict[str, str]
    files: dict[str, Path]
    analysis: Analysis | None = field(default=None, repr=False)


def run_dir(outdir: str | Path, run: SweepRun) -> Path:
    return Path(outdir) / "runs" / run.name


def _finished(directory: Path, key: str) -> RunData | None:
    """The results in a run directory if they are the finished results of the run with this key:
    run.json holds the key, and plans.json and front.csv read back."""
    from .results import read_results

    try:
        if json.loads((directory / RUN_FILE).read_text()).get("key") != key or not (directory / "front.csv").is_file():
            return None
        return read_results(directory)
    except (OSError, ValueError, KeyError, TypeError, AttributeError):
        return None


def is_done(outdir: str | Path, run: SweepRun) -> bool:
    """Whether the run's directory holds its finished results (then a sweep skips it)."""
    return _finished(run_dir(outdir, run), run.key) is not None


def plan_run(scenario: dict[str, Any], source: str, key: str, values: dict[str, Any], directory: str,
             threads: int, figures: bool = True) -> dict[str, Any]:
    """The task of one run (on a worker): plan the scenario and write its directory as ``sensorplan
    run`` does, then run.json last, so that a directory with run.json is complete."""
    from .planner import plan
    from .results import write_results

    scn = Scenario.from_dict(scenario, source=source)
    if scenario_key(scn) != key:
        raise ScenarioError(f"{source}: the worker resolves the scenario differently from the driver "
                            "(another sensorplan version on the cluster?)")
    result = plan(scn, threads=threads)
    if len(result) == 0:
        raise ScenarioError(f"{source}: no plan meets data sufficiency (every feature seen by network.min_views = "
                            f"{scn.network.min_views} cameras) after {scn.nsga2.generations} generations")
    write_results(result, directory, figures=figures)
    s = result.statistics
    record = {"format": FORMAT, "key": key, "values": values, "front_size": len(result),
              "seconds": s["seconds"], "evaluations": s["evaluations"], "worker_pid": os.getpid()}
    _write_atomic(Path(directory) / RUN_FILE, json.dumps(record, indent=2) + "\n")
    return record


def _write_atomic(path: Path, text: str) -> None:
    path.parent.mkdir(parents=True, exist_ok=True)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.")
    try:
        with os.fdopen(fd, "w", newline="") as f:
            f.write(text)
        os.replace(tmp, path)
    except BaseException:
        Path(tmp).unlink(missing_ok=True)
        raise


def write_sweep_record(sweep: Sweep, outdir: str | Path) -> Path:
    """OUTDIR/sweep.json: the sweep as expanded (axes; every run's name, key and axis values), which
    :func:`analyse` reads."""
    record = {"format": FORMAT, "name": sweep.name, "source": sweep.source, "base": sweep.base.source,
              "axes": sweep.axes, "threads": sweep.threads, "figures": sweep.figures,
              "runs": [{"name": r.name, "key": r.key, "values": r.values} for r in sweep.runs()]}
    path = Path(outdir) / SWEEP_FILE
    _write_atomic(path, json.dumps(record, indent=2) + "\n")
    return path


def default_workers() -> int:
    return os.cpu_count() or 1


def run_sweep(sweep: Sweep, outdir: str | Path, scheduler: str | None = None, workers: int | None = None,
              threads: int | None = None, progress: SweepProgress | None = None,
              figures: bool | None = None) -> SweepResult:
    """Run every run not done yet on Dask, then write the combined table, the analysis and the figures.

    ``scheduler``: the address of an existing Dask scheduler (its workers must have sensorplan and see
    ``outdir``); default: a LocalCluster of ``workers`` single-threaded processes (default one per
    core). ``threads``: threads of each plan (default: the sweep's ``[run].threads``); ``figures``: draw
    each run's figures (default: ``[run].figures``; the sweep's own figures are always drawn). A failed run is
    recorded (failures.json, its error.txt) and the others go on; it is retried on the next call.
    """
    outdir = Path(outdir)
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
    failures = [{"name": r.name, "key": r.key, "values": r.values, "error": failed[r.name],
                 "traceback": str(run_dir(outdir, r) / ERROR_FILE)} for r in runs if r.name in failed]
    _write_atomic(outdir / "failures.json", json.dumps(failures, indent=2) + "\n")
    analysis = analyse(outdir)
    return SweepResult(outdir, done, skipped, failed, analysis.files, analysis)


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
        self.cluster = LocalCluster(n_workers=self.workers or default_workers(), threads_per_worker=1,
                                    processes=True, dashboard_address=None, memory_limit=0,
                                    silence_logs=logging.CRITICAL)
        self.client = Client(self.cluster)
        return self.client

    def __exit__(self, *exc: Any) -> None:
        if self.client is not None:
            self.client.close()
        if self.cluster is not None:
            self.cluster.close()


def _submit(client: Any, outdir: Path, runs: list[SweepRun], threads: int,
            figures: bool) -> Iterator[tuple[SweepRun, str, str]]:
    """One task per run; yields (run, "done" | "failed", one-line message) as each ends."""
    from distributed import as_completed

    futures = {client.submit(plan_run, run.scenario.to_dict(), run.scenario.source, run.key, run.values,
                             str(run_dir(outdir, run)), threads, figures, pure=False): run for run in runs}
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
            _write_atomic(d / ERROR_FILE, text)
            yield run, "failed", message


# -- the combined table and the analysis ------------------------------------------------------------
@dataclass
class RunFront:
    """A finished run's front as the sweep compares it."""

    name: str
    key: str
    values: dict[str, Any]
    F: NDArray[np.float64]  # (k, 2)
    viewpoints: NDArray[np.float64]  # (k, n, 2) degrees
    labels: dict[int, str]
    motion_unit: str


@dataclass
class Setting:
    """Every axis but the seed fixed: its runs' fronts over the seeds, and what is derived from them."""

    values: dict[str, Any]
    label: str
    runs: list[str]
    hypervolumes: NDArray[np.float64]
    #: percentile -> (p, 2) points of that attainment surface, sorted by f1
    attainment: dict[int, NDArray[np.float64]]

    def summary(self) -> dict[str, float]:
        hv = self.hypervolumes
        if len(hv) == 0:
            return {}
        q25, median, q75 = np.percentile(hv, [25, 50, 75])
        return {"mean": float(hv.mean()), "std": float(hv.std(ddof=1)) if len(hv) > 1 else math.nan,
                "median": float(median), "q25": float(q25), "q75": float(q75),
                "min": float(hv.min()), "max": float(hv.max())}


@dataclass
class Analysis:
    """The sweep compared: per setting the attainment surfaces and hypervolumes over seeds."""

    name: str
    axes: dict[str, list[Any]]
    fronts: list[RunFront]
    settings: list[Setting]
    #: the normalisation of the hypervolume: lo, hi of (log10 f1, f2) over every front of the sweep
    hv_lo: NDArray[np.float64]
    hv_hi: NDArray[np.float64]
    #: with a network.cameras axis: per group of the other settings, n -> best f1, and c of f1 ~ c/n
    cameras_law: list[dict[str, Any]]
    missing: list[str]
    files: dict[str, Path] = field(default_factory=dict)

    @property
    def setting_axes(self) -> list[str]:
        return [a for a in self.axes if a != SEED_AXIS]


def hv_space(F: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Objectives as the sweep's hypervolume measures them: (log10 f1, f2), each scaled so that the
    range over every front of the sweep is [0, 1]. f1 is taken in log10 because it spans orders of
    magnitude across numbers of cameras; the common normalisation makes the hypervolumes of all
    runs comparable."""
    return (_log_f1(F) - lo) / np.where(hi > lo, hi - lo, 1.0)


def _log_f1(F: NDArray[np.float64]) -> NDArray[np.float64]:
    G: NDArray[np.float64] = np.c_[np.log10(np.maximum(F[:, 0], 1e-300)), F[:, 1]]
    return G


def front_hypervolume(F: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    from .evolution import hypervolume

    if len(F) == 0:
        return 0.0
    return float(hypervolume(hv_space(F, lo, hi), list(HV_REFERENCE)))


def attainment_surfaces(fronts: list[NDArray[np.float64]],
                        percentiles: tuple[int, ...] = PERCENTILES) -> dict[int, NDArray[np.float64]]:
    """The empirical attainment surfaces (moocore's EAF) of N fronts (minimised objectives): for each
    percentile p, the minimal points of the region attained (weakly dominated) by at least
    k = ceil(p N / 100) of the fronts, sorted by f1. An empty front (a run with no plan) attains
    nothing but counts in N."""
    import moocore

    sets = [F for F in (np.asarray(F, dtype=float).reshape(-1, 2) for F in fronts) if len(F)]
    levels = {p: max(1, math.ceil(p * len(fronts) / 100 - 1e-9)) for p in percentiles}
    out = {p: np.zeros((0, 2)) for p in percentiles}
    if not sets:
        return out
    points = np.concatenate(sets)
    ids = np.concatenate([np.full(len(F), i + 1) for i, F in enumerate(sets)])
    eaf = moocore.eaf(points, ids)  # every level: the last column is 100 k / (number of sets)
    attained_by = np.rint(eaf[:, 2] * len(sets) / 100).astype(int)
    for p, k in levels.items():
        surface = eaf[attained_by == k, :2]
        out[p] = surface[np.lexsort((surface[:, 1], surface[:, 0]))]
    return out


def _read_fronts(outdir: Path, record: dict[str, Any]) -> tuple[list[RunFront], list[str]]:
    fronts, missing = [], []
    for r in record["runs"]:
        data = _finished(outdir / "runs" / r["name"], r["key"])
        if data is None:
            missing.append(r["name"])
            continue
        fronts.append(RunFront(r["name"], r["key"], r["values"], data.F, data.viewpoints, data.labels,
                               data.motion_unit))
    return fronts, missing


def _label(values: dict[str, Any]) -> str:
    return ", ".join(f"{k.split('.')[-1]}={_short(v)}" for k, v in values.items()) or "all runs"


def analyse(outdir: str | Path) -> Analysis:
    """Read a sweep's finished runs from ``outdir`` and write fronts.csv, runs.csv, attainment.csv,
    hypervolume.csv (and cameras_law.csv) and the figures fronts and hypervolume (.png, .svg).

    Usable on its own, on a finished or partial sweep."""
    outdir = Path(outdir)
    path = outdir / SWEEP_FILE
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no sweep here (run one with `sensorplan sweep SWEEP.toml -o {outdir}`)")
    record = json.loads(path.read_text())
    axes: dict[str, list[Any]] = record["axes"]
    fronts, missing = _read_fronts(outdir, record)
    everything = np.concatenate([f.F for f in fronts]) if fronts else np.zeros((0, 2))
    if len(everything):
        lo, hi = _log_f1(everything).min(axis=0), _log_f1(everything).max(axis=0)
    else:
        lo, hi = np.zeros(2), np.ones(2)
    hv = {f.name: front_hypervolume(f.F, lo, hi) for f in fronts}

    groups: dict[tuple[tuple[str, str], ...], list[RunFront]] = {}
    for f in fronts:
        groups.setdefault(tuple((k, json.dumps(v)) for k, v in f.values.items() if k != SEED_AXIS), []).append(f)
    settings = []
    for key, members in groups.items():
        values = {k: json.loads(v) for k, v in key}
        settings.append(Setting(values, _label(values), [m.name for m in members],
                                np.array([hv[m.name] for m in members]), attainment_surfaces([m.F for m in members])))
    analysis = Analysis(record["name"], axes, fronts, settings, lo, hi, _cameras_law(fronts, axes), missing)
    analysis.files = _write_analysis(outdir, analysis, record, hv)
    return analysis


def _cameras_law(fronts: list[RunFront], axes: dict[str, list[Any]]) -> list[dict[str, Any]]:
    """The accuracy-vs-cameras law: for symmetric networks f1 falls roughly as 1/n, so n f1 is about
    constant. Per group of the other settings: the best f1 per n over the seeds, c of f1 = c/n as the
    median of n f1 over the n (robust to one degenerate n, such as 2 cameras that must both see every
    feature), and the free log-log slope beside it."""
    if "network.cameras" not in axes:
        return []
    groups: dict[str, dict[int, float]] = {}
    values_of: dict[str, dict[str, Any]] = {}
    for f in fronts:
        if not len(f.F):
            continue
        others = {k: v for k, v in f.values.items() if k not in (SEED_AXIS, "network.cameras")}
        g = json.dumps(others, sort_keys=True)
        values_of[g] = others
        n = int(f.values["network.cameras"])
        best = groups.setdefault(g, {})
        best[n] = min(best.get(n, math.inf), float(f.F[:, 0].min()))
    law = []
    for g, best in groups.items():
        cameras = np.array(sorted(best), dtype=float)
        f1 = np.array([best[int(k)] for k in cameras])
        c = float(np.median(cameras * f1))
        slope = float(np.polyfit(np.log(cameras), np.log(f1), 1)[0]) if len(cameras) > 1 else math.nan
        law.append({"values": values_of[g], "label": _label(values_of[g]), "cameras": cameras.astype(int).tolist(),
                    "best_f1": f1.tolist(), "c": c, "slope": slope})
    return law


def _csv_text(header: list[str], rows: list[list[Any]]) -> str:
    out = io.StringIO()
    w = csv.writer(out, lineterminator="\n")
    w.writerow(header)
    w.writerows(rows)
    return out.getvalue()


def _cell(value: Any) -> str:
    if isinstance(value, float):
        return "" if math.isnan(value) else repr(value)
    if isinstance(value, list | dict):
        return json.dumps(value)
    if isinstance(value, bool):
        return str(value).lower()
    return str(value)


def fronts_table(analysis: Analysis) -> str:
    """fronts.csv: one row per front plan of every finished run, its run's axis values beside it."""
    axes = list(analysis.axes)
    n = max((f.viewpoints.shape[1] for f in analysis.fronts if f.viewpoints.ndim == 3), default=0)
    views = [f"{ab}_{i + 1}_deg" for i in range(n) for ab in ("alpha", "beta")]
    header = ["run", "key", *axes, "plan", "label", "f1_m2", "f2", "f2_unit", *views]
    rows = []
    for f in analysis.fronts:
        for a in range(len(f.F)):
            vp = [_cell(float(v)) for v in f.viewpoints[a].ravel()] if f.viewpoints.ndim == 3 else []
            rows.append([f.name, f.key, *(_cell(f.values[k]) for k in axes), a, f.labels.get(a, ""),
                         _cell(float(f.F[a, 0])), _cell(float(f.F[a, 1])), f.motion_unit,
                         *vp, *([""] * (len(views) - len(vp)))])
    return _csv_text(header, rows)


def _write_analysis(outdir: Path, analysis: Analysis, record: dict[str, Any], hv: dict[str, float]) -> dict[str, Path]:
    axes = list(analysis.axes)
    set_axes = analysis.setting_axes
    failures = _failures(outdir)
    status = {f.name: ("done", len(f.F)) for f in analysis.fronts}
    run_rows = []
    for r in record["runs"]:
        state, k = status.get(r["name"], ("failed" if r["name"] in failures else "missing", ""))
        run_rows.append([r["name"], r["key"], *(_cell(r["values"][a]) for a in axes), state, k,
                         _cell(hv[r["name"]]) if r["name"] in hv else ""])
    hv_rows: list[list[Any]] = []
    at_rows: list[list[Any]] = []
    for s in analysis.settings:
        summary = s.summary()
        cells = [_cell(s.values[a]) for a in set_axes]
        hv_rows.append([*cells, len(s.runs), *(_cell(summary[k]) for k in ("mean", "std", "median", "q25", "q75",
                                                                             "min", "max"))])
        for p, surface in s.attainment.items():
            at_rows.extend([*cells, len(s.runs), p, _cell(float(x)), _cell(float(y))] for x, y in surface)
    tables = {
        "fronts.csv": fronts_table(analysis),
        "runs.csv": _csv_text(["run", "key", *axes, "status", "front_size", "hypervolume"], run_rows),
        "hypervolume.csv": _csv_text([*set_axes, "runs", "mean", "std", "median", "q25", "q75", "min", "max"], hv_rows),
        "attainment.csv": _csv_text([*set_axes, "runs", "percentile", "f1_m2", "f2"], at_rows),
    }
    if analysis.cameras_law:
        others = [a for a in set_axes if a != "network.cameras"]
        rows = [[*(_cell(g["values"][a]) for a in others), n, _cell(f1), _cell(n * f1), _cell(g["c"] / n),
                 _cell(g["c"]), _cell(g["slope"])]
                for g in analysis.cameras_law for n, f1 in zip(g["cameras"], g["best_f1"], strict=True)]
        tables["cameras_law.csv"] = _csv_text([*others, "cameras", "best_f1_m2", "n_times_f1", "fit_c_over_n", "c",
                                               "loglog_slope"], rows)
    files = {}
    for name, text in tables.items():
        _write_atomic(outdir / name, text)
        files[name] = outdir / name
    if analysis.fronts:
        from .plotting import render_sweep

        for path in render_sweep(analysis, outdir):
            files[path.name] = path
    return files


def _failures(outdir: Path) -> set[str]:
    try:
        return {f["name"] for f in json.loads((outdir / "failures.json").read_text())}
    except (OSError, ValueError, KeyError, TypeError):
        return set()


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

