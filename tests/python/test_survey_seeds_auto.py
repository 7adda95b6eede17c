"""`[nsga2] survey_seeds = "auto"`: a fifth of the population, the same run as that count given."""

from __future__ import annotations

import numpy as np
import pytest

import sensorplan as sp


@pytest.mark.parametrize(("population", "count"), [(4, 0), (12, 2), (20, 4), (100, 20), (203, 40)])
def test_auto_is_a_fifth_of_the_population(population, count):
    scn = sp.Scenario.default().with_overrides(nsga2={"survey_seeds": "auto", "population": population})
    assert scn.nsga2.survey_seed_count == count
    explicit = scn.with_overrides(nsga2={"survey_seeds": 3})
    assert explicit.nsga2.survey_seed_count == 3


def test_auto_runs_as_the_explicit_count():
    base = sp.Scenario.default().with_overrides(nsga2={"population": 20, "generations": 3})
    auto = sp.plan(base.with_overrides(nsga2={"survey_seeds": "auto"}), seed=4)
    four = sp.plan(base.with_overrides(nsga2={"survey_seeds": 4}), seed=4)
    none = sp.plan(base.with_overrides(nsga2={"survey_seeds": 0}), seed=4)
    np.testing.assert_array_equal(auto.X, four.X)
    assert not np.array_equal(auto.X, none.X)


@pytest.mark.parametrize("value", ["many", -1, True, 2.5])
def test_other_values_are_scenario_errors(value):
    with pytest.raises(sp.ScenarioError, match=r'nsga2\.survey_seeds: must be an integer >= 0 or "auto"'):
        sp.Scenario.default().with_overrides(nsga2={"survey_seeds": value})
