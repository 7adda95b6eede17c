"""Fixtures shared by the test files: one small plan of the paper's experiment, planned once a session.

A fixture promises what its tests loop over: ``small_plan`` asserts that its front holds plans, so
that no test passes vacuously on an empty one."""

from __future__ import annotations

import os
import shutil
from collections.abc import Iterator
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sensorplan as sp

#: The paper's experiment, shortened: 12 plans for 5 generations (seed 1), with a random initial
#: population (no survey seeds: a front of spread-out cameras, whose legs the path tests can block).
SMALL_SCENARIO = 'name = "small"\n\n[nsga2]\npopulation = 12\ngenerations = 5\nsurvey_seeds = 0\n'


@pytest.fixture(scope="session", autouse=True)
def _disk_cache(tmp_path_factory: pytest.TempPathFactory) -> Iterator[None]:
    """The disk cache of the self-collision pre-flight in a directory of the session, never the user's
    (the processes the tests start inherit it)."""
    patch = pytest.MonkeyPatch()
    patch.setenv("SENSORPLAN_CACHE_DIR", str(tmp_path_factory.mktemp("cache")))
    patch.delenv("SENSORPLAN_CACHE", raising=False)
    yield
    patch.undo()


@pytest.fixture(scope="session")
def grid_centres() -> Any:
    """A function of (problem, step in degrees): the grid viewpoints that see the most features, found
    independently of the survey's code by decoding every grid viewpoint one at a time from home (a
    repaired one is not the grid's)."""

    def centres(problem: Any, step: float) -> list[tuple[float, float]]:
        seen = {}
        for a in np.arange(-180.0, 180.0, step):
            for b in np.arange(0.0, 90.0 + 1e-9, step):
                v = problem.decode_viewpoint(float(a), float(b))
                if v["valid"] and not v["repaired"]:
                    seen[(float(a), float(b))] = int(np.sum(v["visible"]))
        most = max(seen.values())
        return [c for c, k in seen.items() if k == most]

    return centres


@pytest.fixture(scope="session")
def small_scenario(tmp_path_factory: pytest.TempPathFactory) -> Path:
    """The small scenario as a file, for the command line."""
    path = tmp_path_factory.mktemp("scenario") / "small.toml"
    path.write_text(SMALL_SCENARIO)
    return path


@pytest.fixture(scope="session")
def small_plan(small_scenario: Path) -> sp.PlanResult:
    """The small scenario planned on one thread, as ``sensorplan run small.toml --threads 1`` plans it."""
    result = sp.plan(sp.Scenario.load(small_scenario), threads=1)
    assert len(result) > 1, f"the small plan's front is too thin to test: {result!r}"
    assert len(result.pick()) > 1, f"the small plan's front is too thin to test: {result!r}"
    return result


@pytest.fixture(scope="session")
def browser() -> Iterator[Any]:
    """Debian's chromium, headless, driven by Playwright (its own browser download cannot work here).
    Without playwright or chromium the test is skipped; in CI (``CI`` set) it fails, never skips."""
    chromium = shutil.which("chromium")
    try:
        import playwright.sync_api as sync_api
    except ImportError:
        sync_api = None
    if sync_api is None or chromium is None:
        message = f"no {'playwright' if sync_api is None else 'chromium'} (scripts/setup.sh --dev installs it)"
        if os.environ.get("CI"):
            pytest.fail(f"{message}: the browser tests must run in CI")
        pytest.skip(message)
    with sync_api.sync_playwright() as p:
        b = p.chromium.launch(executable_path=chromium, args=["--no-sandbox", "--enable-unsafe-swiftshader"])
        yield b
        b.close()
