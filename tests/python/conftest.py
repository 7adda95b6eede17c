"""Fixtures shared by the test files: one small plan of the paper's experiment, planned once a session.

A fixture promises what its tests loop over: ``small_plan`` asserts that its front holds plans, so
that no test passes vacuously on an empty one."""

from __future__ import annotations

from pathlib import Path

import pytest

import sensorplan as sp

#: The paper's experiment, shortened: 12 plans for 5 generations (seed 1), with a random initial
#: population (no survey seeds: a front of spread-out cameras, whose legs the path tests can block).
SMALL_SCENARIO = 'name = "small"\n\n[nsga2]\npopulation = 12\ngenerations = 5\nsurvey_seeds = 0\n'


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
