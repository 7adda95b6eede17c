"""Results on disk: what a planning run leaves in its output directory, and reading it back.

``write_results(result, outdir)`` writes

    front.csv       f1, f2 and the genes of every front plan (one row per plan, most accurate first)
    plans.json      every front plan in detail, the chosen plans A-F, the per-generation history, the
                    run statistics, the scenario as resolved, the sensorplan version and the seed
    timings.json    wall-clock figures of the run (kept apart so that plans.json is reproducible)
    front.png/.svg, networks.png/.svg, convergence.png/.svg   the figures (``sensorplan.plotting``)
    report.html     the interactive report, one self-contained page (``sensorplan.report``)

and ``read_results(outdir)`` reads plans.json back into the same :class:`RunData` the figures are
drawn from, so ``sensorplan plot`` redraws exactly what ``sensorplan run`` drew.

plus ``sensorplan-manifest.json``, the list of these files with their SHA-256 (``sensorplan.outdir``).
:func:`run_outputs` is the one list of what a run writes. sensorplan's files are replaced in one step
(all old or all new) and every other file in OUTDIR is kept; an OUTDIR that is not empty and not a
sensorplan output is refused unless ``force``. A file named ``checkpoint.bin`` already in OUTDIR (the
engine's checkpoint of this run) is carried into the new set. :func:`read_results` checks plans.json
against the manifest's SHA-256 before it reads it.

plans.json is byte-identical for the same scenario and seed whatever the thread count: keys are
written in a fixed order, floats as Python's shortest round-trip repr, and nothing that depends on
the clock or the machine goes into it.
"""

from __future__ import annotations

import json
import re
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .outdir import Output, OutputError, check, publish, read_manifest, verified_bytes, write_manifest
from .run_data import FIGURE_OUTPUTS, FIGURES, FORMAT, LABELS, REPORT, VOLATILE_STATISTICS, RunData, plain

if TYPE_CHECKING:
    from .figure_workers import FigureWorkers
    from .planner import PlanResult

__all__ = [
    "CHECKPOINT_NAME",
    "FIGURES",
    "FORMAT",
    "LABELS",
    "RunData",
    "figure_outputs",
    "prepare_outdir",
    "read_results",
    "redraw_figures",
    "report_output",
    "run_outputs",
    "write_results",
]

#: The engine's checkpoint inside OUTDIR (``sensorplan run --checkpoint-every K``).
CHECKPOINT_NAME = "checkpoint.bin"


# -- JSON text ------------------------------------------------------------------------------------
_NUMBER_LIST = re.compile(r"\[\s+([^\[\]{}\"]*?)\s+\]")


_LEAF = json.JSONEncoder(ensure_ascii=False, allow_nan=False).encode


def dumps(obj: Any) -> str:
    """JSON with two-space indentation, innermost lists of numbers on one line.

    The text of ``json.dumps(obj, indent=2)`` with each list of numbers (booleans, nulls) joined onto
    one line, written here with json's C encoder for those lists and every other leaf: half the time
    of json's indenting encoder (pure Python) for plans.json (0.13 s -> 0.06 s, docs/benchmarks.md).
    A dict with keys other than strings is left to json (its conversion of such keys)."""
    try:
        return _indented(obj, "") + "\n"
    except _NotPlain:
        text = json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=False)
        return _NUMBER_LIST.sub(lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text) + "\n"


class _NotPlain(Exception):
    """A dict key that is not a string: json converts it."""


def _indented(o: Any, pad: str) -> str:
    if isinstance(o, dict):
        if not o:
            return "{}"
        inner = pad + "  "
        items = []
        for k, v in o.items():
            if not isinstance(k, str):
                raise _NotPlain
            items.append(f"{inner}{_LEAF(k)}: {_indented(v, inner)}")
        return "{\n" + ",\n".join(items) + "\n" + pad + "}"
    if isinstance(o, list | tuple):
        if not o:
            return "[]"
        if all(x is None or isinstance(x, bool | int | float) for x in o):
            return _LEAF(o)  # "[1, 2.5, true]": json's separators are ", "
        inner = pad + "  "
        return "[\n" + ",\n".join(inner + _indented(v, inner) for v in o) + "\n" + pad + "]"
    return _LEAF(o)


# -- the output directory -------------------------------------------------------------------------
def _file(name: str, content: bytes) -> Output:
    return Output((name,), lambda d: (d / name).write_bytes(content))


def figure_outputs(
    data: RunData, timings: dict[str, Any] | None = None, workers: FigureWorkers | None = None
) -> Output:
    """The figures of a run (PNG and SVG) and its report.html, drawn together (in forked workers:
    :func:`sensorplan.render.render_outputs`, or ``workers`` started before the plan)."""
    from .render import render_outputs

    if workers is not None:
        return Output(FIGURE_OUTPUTS, lambda d: workers.render(data, d, timings))
    return Output(FIGURE_OUTPUTS, lambda d: render_outputs(data, d, timings=timings))


def report_output(data: RunData, timings: dict[str, Any] | None = None) -> Output:
    """The run's report.html alone (``sensorplan report``)."""
    from .report import write_report

    return Output((REPORT,), lambda d: write_report(data, d, timings))


def run_outputs(
    data: RunData,
    *,
    figures: bool = True,
    timings: dict[str, Any] | None = None,
    extra: dict[str, bytes] | None = None,
    workers: FigureWorkers | None = None,
) -> list[Output]:
    """Every file a run writes into its OUTDIR, in one place: the manifest lists exactly these (and the
    checkpoint, carried from the run), and a writer that writes a file not declared here fails."""
    outputs = [_file("front.csv", data.front_csv().encode()), _file("plans.json", dumps(data.to_json()).encode())]
    if timings is not None:
        outputs.append(_file("timings.json", dumps(plain(timings)).encode()))
    if figures:
        outputs.append(figure_outputs(data, timings, workers))
    outputs += [_file(name, content) for name, content in (extra or {}).items()]
    return outputs


def write_results(
    result: PlanResult | RunData,
    outdir: str | Path,
    *,
    figures: bool = True,
    timings: dict[str, Any] | None = None,
    force: bool = False,
    extra: dict[str, bytes] | None = None,
    workers: FigureWorkers | None = None,
) -> dict[str, Path]:
    """Write a run's files into ``outdir``, replacing sensorplan's own files there in one step and
    keeping every other file (:func:`sensorplan.outdir.publish`). Returns the paths by name.

    ``outdir`` must be new, empty, or a sensorplan output (its manifest); ``force`` writes into any
    other directory too. ``extra``: more files of the set (a sweep's run.json). ``workers``: the figure
    workers ``sensorplan run`` started before the plan (:mod:`sensorplan.figure_workers`)."""
    data = result if isinstance(result, RunData) else RunData.from_result(result)
    if timings is None and not isinstance(result, RunData):
        timings = {k: result.statistics[k] for k in VOLATILE_STATISTICS if k in result.statistics}
    outputs = run_outputs(data, figures=figures, timings=timings, extra=extra, workers=workers)
    return publish(outdir, "run", outputs, carry=[CHECKPOINT_NAME], force=force)


def prepare_outdir(outdir: str | Path, *, force: bool = False, create: bool = False) -> Path:
    """Refuse, before any planning, an OUTDIR the run could not write (:func:`sensorplan.outdir.check`);
    return the directory to write. ``create``: make it now (with a manifest listing nothing yet), for
    the engine's checkpoint."""
    target = check(outdir, "run", force=force)
    if create:
        try:
            target.mkdir(parents=True, exist_ok=True)
            if read_manifest(target) is None:
                write_manifest(target, "run", ())
        except OSError as e:
            raise OutputError(f"{target}: cannot be created: {e.strerror or e}") from None
    return target


def _recorded_timings(outdir: Path) -> dict[str, Any] | None:
    path = outdir / "timings.json"
    timings: dict[str, Any] | None = json.loads(path.read_text()) if path.is_file() else None
    return timings


def redraw_figures(outdir: str | Path, *, force: bool = False, report_only: bool = False) -> list[Path]:
    """Draw the figures and the report of the run in ``outdir`` again from its plans.json (or with
    ``report_only`` the report alone), and replace the old ones in one step (every other file kept)."""
    data = read_results(outdir)
    data.ensure_geometry(str(Path(outdir) / "plans.json"))
    timings = _recorded_timings(Path(outdir))
    figures = report_output(data, timings) if report_only else figure_outputs(data, timings)
    manifest = read_manifest(Path(outdir)) or {"files": {}}
    carry = [n for n in manifest["files"] if n not in figures.names]
    files = publish(outdir, "run", [figures], carry=carry, force=force)
    return [files[n] for n in figures.names]


def read_results(outdir: str | Path) -> RunData:
    """The run recorded in ``outdir/plans.json``, once its SHA-256 matches the manifest's."""
    path = Path(outdir) / "plans.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no plans.json here (write one with `sensorplan run -o {outdir}`)")
    content = verified_bytes(Path(outdir), "plans.json")
    try:
        d = json.loads(content)
    except (json.JSONDecodeError, UnicodeDecodeError) as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None
    try:
        return RunData.from_json(d)
    except (KeyError, TypeError, ValueError, IndexError, AttributeError, OverflowError) as e:
        raise ValueError(f"{path}: not a sensorplan plans file: {e}") from None
