"""Screenshots of a run's report.html for the docs (docs/report.png, docs/report_cell.png), taken in
Debian's chromium through Playwright as the browser tests open the page.

    .venv/bin/python scripts/report_screenshots.py OUTDIR [--docs docs]

OUTDIR is a `sensorplan run` output directory (the README's shows the default run's).
"""

from __future__ import annotations

import argparse
import shutil
from pathlib import Path

from playwright.sync_api import sync_playwright


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("outdir", type=Path)
    ap.add_argument("--docs", type=Path, default=Path("docs"))
    args = ap.parse_args()
    chromium = shutil.which("chromium")
    if chromium is None:
        raise SystemExit("no chromium on PATH (apt-get install chromium)")
    with sync_playwright() as p:
        browser = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--enable-unsafe-swiftshader"])
        page = browser.new_page(viewport={"width": 1500, "height": 1000})
        page.route("**/*", lambda r: r.continue_() if r.request.url.startswith("file://") else r.abort())
        page.goto((args.outdir / "report.html").resolve().as_uri())
        page.wait_for_function("window.sensorplan && window.sensorplan.ready === true", timeout=120_000)
        page.wait_for_timeout(1000)
        page.screenshot(path=str(args.docs / "report.png"), clip={"x": 0, "y": 0, "width": 1500, "height": 880})
        # plan A, the arm at its second view
        page.evaluate("window.sensorplan.select(window.SENSORPLAN.chosen[0])")
        page.locator("#slider").fill(str(2 * page.evaluate("window.SENSORPLAN.steps")))
        page.wait_for_timeout(1000)
        page.locator(".cell-card").screenshot(path=str(args.docs / "report_cell.png"))
        browser.close()


if __name__ == "__main__":
    main()
