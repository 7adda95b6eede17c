"""A sweep compared: per setting (every axis but the seed) the empirical attainment surfaces and the
hypervolumes of its runs' fronts over the seeds, the accuracy-vs-cameras law, the tables and the
figures, all read from the run directories on disk."""

from __future__ import annotations

import csv
import io
import json
import math
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

from ..quality import log10_f1, normalised, normalised_hypervolume
from .layout import SWEEP_FILE, finished_results, write_atomic
from .spec import value_text

__all__ = [
    "PERCENTILES",
    "SEED_AXIS",
    "Analysis",
    "RunFront",
    "Setting",
    "analyse",
    "attainment_surfaces",
    "front_hypervolume",
    "fronts_table",
    "hv_space",
]

#: The replicate axis: settings are compared over its values.
SEED_AXIS = "nsga2.seed"
#: Attainment levels drawn and written (percent of a setting's runs attaining a point).
PERCENTILES = (25, 50, 75)


@dataclass
class RunFront:
    """A finished run's front as the sweep compares it."""

    name: str
    key: str
    values: dict[str, Any]
    F: NDArray[np.float64]  # (k, 2), or (k, 3) with f3 = 1 - coverage
    viewpoints: NDArray[np.float64]  # (k, n, 2) degrees
    labels: dict[int, str]
    motion_unit: str
    #: (k,) the fraction of the features seen by min_views cameras (1 where the run asks for all)
    coverage: NDArray[np.float64] = field(default_factory=lambda: np.zeros(0))
    reports_coverage: bool = False
    #: (k, n) each camera's distance from the sphere's centre [m]; ``free_distance``: a gene of the run
    distances: NDArray[np.float64] = field(default_factory=lambda: np.zeros((0, 0)))
    free_distance: bool = False

    def objectives(self, three: bool) -> NDArray[np.float64]:
        """(f1, f2), or with ``three`` (f1, f2, 1 - coverage): a run without the coverage objective
        takes its plans' coverage as the third, so every run of a sweep is compared in one space."""
        if not three:
            return self.F[:, :2]
        G: NDArray[np.float64] = np.c_[self.F[:, :2], 1.0 - self.coverage.reshape(len(self.F))]
        return G


@dataclass
class Setting:
    """Every axis but the seed fixed: its runs' fronts over the seeds, and what is derived from them."""

    values: dict[str, Any]
    label: str
    runs: list[str]
    hypervolumes: NDArray[np.float64]
    #: percentile -> (p, 2) points of that attainment surface (p, 3) with coverage, sorted by f1
    attainment: dict[int, NDArray[np.float64]]

    def summary(self) -> dict[str, float]:
        hv = self.hypervolumes
        if len(hv) == 0:
            return {}
        q25, median, q75 = np.percentile(hv, [25, 50, 75])
        return {
            "mean": float(hv.mean()),
            "std": float(hv.std(ddof=1)) if len(hv) > 1 else math.nan,
            "median": float(median),
            "q25": float(q25),
            "q75": float(q75),
            "min": float(hv.min()),
            "max": float(hv.max()),
        }


@dataclass
class Analysis:
    """The sweep compared: per setting the attainment surfaces and hypervolumes over seeds."""

    name: str
    axes: dict[str, list[Any]]
    fronts: list[RunFront]
    settings: list[Setting]
    #: the normalisation of the hypervolume: lo, hi of (log10 f1, f2[, 1 - coverage]) over every front
    hv_lo: NDArray[np.float64]
    hv_hi: NDArray[np.float64]
    #: with a network.cameras axis: per group of the other settings, n -> best f1, and c of f1 ~ c/n
    cameras_law: list[dict[str, Any]]
    missing: list[str]
    files: dict[str, Path] = field(default_factory=dict)
    #: some run has the coverage objective (or a coverage below 1): runs are compared in three objectives,
    #: (f1, f2, 1 - coverage)
    three: bool = False

    @property
    def setting_axes(self) -> list[str]:
        return [a for a in self.axes if a != SEED_AXIS]


def hv_space(F: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> NDArray[np.float64]:
    """Objectives as the sweep's hypervolume measures them: (log10 f1, f2), each scaled so that the
    range over every front of the sweep is [0, 1]. f1 is taken in log10 because it spans orders of
    magnitude across numbers of cameras; the common normalisation makes the hypervolumes of all
    runs comparable."""
    return normalised(log10_f1(F), lo, hi)


def front_hypervolume(F: NDArray[np.float64], lo: NDArray[np.float64], hi: NDArray[np.float64]) -> float:
    """A run's hypervolume as the sweep compares it: in :func:`hv_space`, to (1.1, 1.1)."""
    return normalised_hypervolume(F, lo, hi, log_f1=True)


def attainment_surfaces(
    fronts: list[NDArray[np.float64]], percentiles: tuple[int, ...] = PERCENTILES
) -> dict[int, NDArray[np.float64]]:
    """The empirical attainment surfaces (moocore's EAF) of N fronts (minimised objectives, two or
    three): for each percentile p, the minimal points of the region attained (weakly dominated) by
    at least k = ceil(p N / 100) of the fronts, sorted by f1. An empty front (a run with no plan)
    attains nothing but counts in N."""
    import moocore

    d = max((np.asarray(F).shape[1] for F in fronts if np.asarray(F).ndim == 2 and len(F)), default=2)
    sets = [F for F in (np.asarray(F, dtype=float).reshape(-1, d) for F in fronts) if len(F)]
    levels = {p: max(1, math.ceil(p * len(fronts) / 100 - 1e-9)) for p in percentiles}
    out = {p: np.zeros((0, d)) for p in percentiles}
    if not sets:
        return out
    points = np.concatenate(sets)
    ids = np.concatenate([np.full(len(F), i + 1) for i, F in enumerate(sets)])
    eaf = moocore.eaf(points, ids)  # every level: the last column is 100 k / (number of sets)
    attained_by = np.rint(eaf[:, d] * len(sets) / 100).astype(int)
    for p, k in levels.items():
        surface = eaf[attained_by == k, :d]
        out[p] = surface[np.lexsort(tuple(surface[:, c] for c in reversed(range(d))))]
    return out


def _read_fronts(outdir: Path, record: dict[str, Any]) -> tuple[list[RunFront], list[str]]:
    fronts, missing = [], []
    for r in record["runs"]:
        data = finished_results(outdir / "runs" / r["name"], r["key"])
        if data is None:
            missing.append(r["name"])
            continue
        fronts.append(
            RunFront(
                r["name"],
                r["key"],
                r["values"],
                data.F,
                data.viewpoints,
                data.labels,
                data.motion_unit,
                data.coverage if data.reports_coverage else np.ones(len(data.F)),
                data.reports_coverage,
                data.distances,
                data.free_distance,
            )
        )
    return fronts, missing


def _label(values: dict[str, Any]) -> str:
    return ", ".join(f"{k.split('.')[-1]}={value_text(v)}" for k, v in values.items()) or "all runs"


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
    three = any(f.reports_coverage for f in fronts)
    d = 3 if three else 2
    everything = np.concatenate([f.objectives(three) for f in fronts]) if fronts else np.zeros((0, d))
    if len(everything):
        lo, hi = log10_f1(everything).min(axis=0), log10_f1(everything).max(axis=0)
    else:
        lo, hi = np.zeros(d), np.ones(d)
    hv = {f.name: front_hypervolume(f.objectives(three), lo, hi) for f in fronts}

    groups: dict[tuple[tuple[str, str], ...], list[RunFront]] = {}
    for f in fronts:
        groups.setdefault(tuple((k, json.dumps(v)) for k, v in f.values.items() if k != SEED_AXIS), []).append(f)
    settings = []
    for key, members in groups.items():
        values = {k: json.loads(v) for k, v in key}
        settings.append(
            Setting(
                values,
                _label(values),
                [m.name for m in members],
                np.array([hv[m.name] for m in members]),
                attainment_surfaces([m.objectives(three) for m in members]),
            )
        )
    analysis = Analysis(record["name"], axes, fronts, settings, lo, hi, _cameras_law(fronts, axes), missing)
    analysis.three = three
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
        full = f.coverage >= 1.0  # f1 of a plan of partial coverage is over fewer features: not comparable
        if not full.any():
            continue
        n = int(f.values["network.cameras"])
        best = groups.setdefault(g, {})
        best[n] = min(best.get(n, math.inf), float(f.F[full, 0].min()))
    law = []
    for g, best in groups.items():
        cameras = np.array(sorted(best), dtype=float)
        f1 = np.array([best[int(k)] for k in cameras])
        c = float(np.median(cameras * f1))
        slope = float(np.polyfit(np.log(cameras), np.log(f1), 1)[0]) if len(cameras) > 1 else math.nan
        law.append(
            {
                "values": values_of[g],
                "label": _label(values_of[g]),
                "cameras": cameras.astype(int).tolist(),
                "best_f1": f1.tolist(),
                "c": c,
                "slope": slope,
            }
        )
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
    # A sweep with a free camera distance in some run lists every camera's distance too.
    free = any(f.free_distance for f in analysis.fronts)
    names = ("alpha_{}_deg", "beta_{}_deg", *(("distance_{}_m",) if free else ()))
    views = [name.format(i + 1) for i in range(n) for name in names]
    cover = ["coverage"] if analysis.three else []
    header = ["run", "key", *axes, "plan", "label", "f1_m2", "f2", "f2_unit", *cover, *views]
    rows = []
    for f in analysis.fronts:
        for a in range(len(f.F)):
            c = [_cell(float(f.coverage[a]))] if cover else []
            cams = f.viewpoints[a]
            if free and f.viewpoints.ndim == 3:
                cams = np.c_[cams, f.distances[a].reshape(-1, 1)]
            vp = [_cell(float(v)) for v in cams.ravel()] if f.viewpoints.ndim == 3 else []
            rows.append(
                [
                    f.name,
                    f.key,
                    *(_cell(f.values[k]) for k in axes),
                    a,
                    f.labels.get(a, ""),
                    _cell(float(f.F[a, 0])),
                    _cell(float(f.F[a, 1])),
                    f.motion_unit,
                    *c,
                    *vp,
                    *([""] * (len(views) - len(vp))),
                ]
            )
    return _csv_text(header, rows)


def _write_analysis(outdir: Path, analysis: Analysis, record: dict[str, Any], hv: dict[str, float]) -> dict[str, Path]:
    axes = list(analysis.axes)
    set_axes = analysis.setting_axes
    failures = _failures(outdir)
    status = {f.name: ("done", len(f.F)) for f in analysis.fronts}
    run_rows = []
    for r in record["runs"]:
        state, k = status.get(r["name"], ("failed" if r["name"] in failures else "missing", ""))
        run_rows.append(
            [
                r["name"],
                r["key"],
                *(_cell(r["values"][a]) for a in axes),
                state,
                k,
                _cell(hv[r["name"]]) if r["name"] in hv else "",
            ]
        )
    hv_rows: list[list[Any]] = []
    at_rows: list[list[Any]] = []
    for s in analysis.settings:
        summary = s.summary()
        cells = [_cell(s.values[a]) for a in set_axes]
        hv_rows.append(
            [*cells, len(s.runs), *(_cell(summary[k]) for k in ("mean", "std", "median", "q25", "q75", "min", "max"))]
        )
        for p, surface in s.attainment.items():
            at_rows.extend([*cells, len(s.runs), p, *(_cell(float(v)) for v in point)] for point in surface)
    tables = {
        "fronts.csv": fronts_table(analysis),
        "runs.csv": _csv_text(["run", "key", *axes, "status", "front_size", "hypervolume"], run_rows),
        "hypervolume.csv": _csv_text([*set_axes, "runs", "mean", "std", "median", "q25", "q75", "min", "max"], hv_rows),
        "attainment.csv": _csv_text(
            [*set_axes, "runs", "percentile", "f1_m2", "f2", *(["uncovered"] if analysis.three else [])], at_rows
        ),
    }
    if analysis.cameras_law:
        others = [a for a in set_axes if a != "network.cameras"]
        rows = [
            [
                *(_cell(g["values"][a]) for a in others),
                n,
                _cell(f1),
                _cell(n * f1),
                _cell(g["c"] / n),
                _cell(g["c"]),
                _cell(g["slope"]),
            ]
            for g in analysis.cameras_law
            for n, f1 in zip(g["cameras"], g["best_f1"], strict=True)
        ]
        tables["cameras_law.csv"] = _csv_text(
            [*others, "cameras", "best_f1_m2", "n_times_f1", "fit_c_over_n", "c", "loglog_slope"], rows
        )
    files = {}
    for name, text in tables.items():
        write_atomic(outdir / name, text)
        files[name] = outdir / name
    if analysis.fronts:
        from ..plotting import render_sweep

        for path in render_sweep(analysis, outdir):
            files[path.name] = path
    return files


def _failures(outdir: Path) -> set[str]:
    try:
        return {f["name"] for f in json.loads((outdir / "failures.json").read_text())}
    except (OSError, ValueError, KeyError, TypeError):
        return set()
