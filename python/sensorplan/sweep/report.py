"""The sweep's report: one self-contained HTML page (``report.html`` in the sweep's OUTDIR).

Per setting: the median attainment surface over the seeds with its 25 % and 75 % surfaces and each
run's front (a click on a run's point opens that run's own report, when the run drew one), the
hypervolumes over the seeds, and the accuracy-vs-cameras law when there is a ``network.cameras``
axis; a click on a setting in a legend hides or shows it. A table lists every run with a link to its
page. The page is built as :mod:`sensorplan.report` builds a run's (plotly inline, no request).
"""

from __future__ import annotations

import html
from pathlib import Path
from typing import TYPE_CHECKING, Any

from ..report import page, write_page
from ..run_data import REPORT, plain

if TYPE_CHECKING:
    from .analysis import Analysis

__all__ = ["sweep_payload", "write_sweep_report"]


def sweep_payload(analysis: Analysis, outdir: Path) -> dict[str, Any]:
    """What the sweep's page draws."""
    setting_of = {name: s.label for s in analysis.settings for name in s.runs}
    return {
        "name": analysis.name,
        "axes": plain(analysis.axes),
        "unit": analysis.fronts[0].motion_unit if analysis.fronts else "",
        "three": analysis.three,
        "settings": [
            {
                "label": s.label,
                "values": plain(s.values),
                "runs": s.runs,
                "hypervolumes": plain(s.hypervolumes),
                "summary": plain(s.summary()),
                "attainment": {str(p): plain(surface) for p, surface in s.attainment.items()},
            }
            for s in analysis.settings
        ],
        "runs": [
            {
                "name": f.name,
                "setting": setting_of.get(f.name, ""),
                "values": plain(f.values),
                "F": plain(f.F),
                "report": f"runs/{f.name}/{REPORT}" if (outdir / "runs" / f.name / REPORT).is_file() else None,
            }
            for f in analysis.fronts
        ],
        "missing": analysis.missing,
        "cameras_law": plain(analysis.cameras_law),
    }


def write_sweep_report(analysis: Analysis, outdir: str | Path) -> Path:
    """Write ``outdir/report.html`` for the sweep."""
    outdir = Path(outdir)
    title = f"sensorplan sweep report: {analysis.name}"
    body = (Path(__file__).parent.parent / "report_assets" / "report_sweep.html").read_text()
    text = page(
        title, body.replace("{{title}}", html.escape(title)), sweep_payload(analysis, outdir), "report_sweep.js"
    )
    return write_page(text, outdir / REPORT)
