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

The directory is replaced atomically: everything is written into a temporary directory beside it,
which is then exchanged with the old one (``renameat2(RENAME_EXCHANGE)``, or two renames where the
file system cannot exchange), so OUTDIR holds either the complete old set or the complete new set.
A file named ``checkpoint.bin`` already in OUTDIR (the engine's checkpoint of this run) is carried
into the new set.

plans.json is byte-identical for the same scenario and seed whatever the thread count: keys are
written in a fixed order, floats as Python's shortest round-trip repr, and nothing that depends on
the clock or the machine goes into it.
"""

from __future__ import annotations

import ctypes
import glob
import json
import os
import re
import shutil
import tempfile
from pathlib import Path
from typing import TYPE_CHECKING, Any

from .run_data import FIGURE_OUTPUTS, FIGURES, FORMAT, LABELS, VOLATILE_STATISTICS, RunData, plain

if TYPE_CHECKING:
    from .planner import PlanResult

__all__ = ["CHECKPOINT_NAME", "FIGURES", "FORMAT", "LABELS", "RunData", "read_results", "write_results"]

#: The engine's checkpoint inside OUTDIR (``sensorplan run --checkpoint-every K``).
CHECKPOINT_NAME = "checkpoint.bin"


# -- JSON text ------------------------------------------------------------------------------------
_NUMBER_LIST = re.compile(r"\[\s+([^\[\]{}\"]*?)\s+\]")


def dumps(obj: Any) -> str:
    """JSON with two-space indentation, innermost lists of numbers on one line."""
    text = json.dumps(obj, indent=2, ensure_ascii=False, allow_nan=False)
    return _NUMBER_LIST.sub(lambda m: "[" + re.sub(r",\s+", ", ", m.group(1)) + "]", text) + "\n"


# -- the output directory -------------------------------------------------------------------------
def write_results(
    result: PlanResult | RunData, outdir: str | Path, *, figures: bool = True, timings: dict[str, Any] | None = None
) -> dict[str, Path]:
    """Write a run's files into ``outdir`` (replaced atomically). Returns the paths by name."""
    data = result if isinstance(result, RunData) else RunData.from_result(result)
    if timings is None and not isinstance(result, RunData):
        timings = {k: result.statistics[k] for k in VOLATILE_STATISTICS if k in result.statistics}
    outdir = Path(outdir)
    files: dict[str, bytes] = {
        "front.csv": data.front_csv().encode(),
        "plans.json": dumps(data.to_json()).encode(),
    }
    if timings is not None:
        files["timings.json"] = dumps(plain(timings)).encode()
    with _staging(outdir) as staging:
        for name, content in files.items():
            (staging / name).write_bytes(content)
        if figures:
            from .render import render_outputs

            render_outputs(data, staging, timings=timings)
        checkpoint = outdir / CHECKPOINT_NAME
        if checkpoint.is_file():
            shutil.copy2(checkpoint, staging / CHECKPOINT_NAME)
    names = list(files) + (list(FIGURE_OUTPUTS) if figures else [])
    return {name: outdir / name for name in names}


def read_results(outdir: str | Path) -> RunData:
    """The run recorded in ``outdir/plans.json``."""
    path = Path(outdir) / "plans.json"
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no plans.json here (write one with `sensorplan run -o {outdir}`)")
    try:
        d = json.loads(path.read_text())
    except json.JSONDecodeError as e:
        raise ValueError(f"{path}: not valid JSON: {e}") from None
    try:
        return RunData.from_json(d)
    except (KeyError, TypeError, ValueError) as e:
        raise ValueError(f"{path}: not a sensorplan plans file: {e}") from None


class _staging:
    """A temporary directory beside ``outdir`` that replaces it on success and vanishes on failure.

    A write killed half way leaves its staging directory (.<name>.new-*, or the old set parked in
    .<name>.old-*) beside ``outdir``; the next write into ``outdir`` removes it."""

    def __init__(self, outdir: Path) -> None:
        self.outdir = outdir

    def _prefix(self, kind: str) -> str:
        return f".{self.outdir.name}.{kind}-"

    def __enter__(self) -> Path:
        self.outdir.parent.mkdir(parents=True, exist_ok=True)
        for kind in ("new", "old"):
            for left in self.outdir.parent.glob(glob.escape(self._prefix(kind)) + "*"):
                if left.is_dir():
                    shutil.rmtree(left, ignore_errors=True)
        self.path = Path(tempfile.mkdtemp(dir=self.outdir.parent, prefix=self._prefix("new")))
        return self.path

    def __exit__(self, exc_type: Any, exc: Any, tb: Any) -> None:
        if exc_type is not None:
            shutil.rmtree(self.path, ignore_errors=True)
            return
        os.chmod(self.path, 0o777 & ~_umask())
        if not self.outdir.exists():
            os.rename(self.path, self.outdir)
            return
        if not self.outdir.is_dir():
            shutil.rmtree(self.path, ignore_errors=True)
            raise NotADirectoryError(f"{self.outdir}: exists and is not a directory")
        if _exchange(self.path, self.outdir):
            shutil.rmtree(self.path)  # now the old set
            return
        old = Path(tempfile.mkdtemp(dir=self.outdir.parent, prefix=self._prefix("old")))
        os.rename(self.outdir, old / "set")
        os.rename(self.path, self.outdir)
        shutil.rmtree(old)


def _umask() -> int:
    mask = os.umask(0)
    os.umask(mask)
    return mask


def _exchange(a: Path, b: Path) -> bool:
    """Swap two directories in one step (Linux renameat2 RENAME_EXCHANGE); False if unsupported."""
    try:
        libc = ctypes.CDLL(None, use_errno=True)
        renameat2 = libc.renameat2
    except (OSError, AttributeError):
        return False
    at_fdcwd, rename_exchange = -100, 2
    renameat2.argtypes = [ctypes.c_int, ctypes.c_char_p, ctypes.c_int, ctypes.c_char_p, ctypes.c_uint]
    return bool(renameat2(at_fdcwd, os.fsencode(a), at_fdcwd, os.fsencode(b), rename_exchange) == 0)
