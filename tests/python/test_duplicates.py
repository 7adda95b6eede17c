"""NSGA-II's optional duplicate elimination (eliminate_duplicates): survival takes a bit-identical copy
of an earlier individual only when the distinct ones do not fill the population."""

from __future__ import annotations

import hashlib

import numpy as np

import sensorplan as sp


def distinct_rows(X: np.ndarray) -> int:
    return len(np.unique(X, axis=0))


def test_copies_only_never_replace_the_initial_population():
    # Neither crossover nor mutation: every child is a copy of a parent. Without elimination the
    # copies of the best crowd out the rest; with it the parents stay the initial population, as a set.
    kw = {"pop_size": 20, "generations": 15, "seed": 3, "record_history": True}
    kw |= {"crossover_prob": 0.0, "mutation_prob": 0.0}
    plain = sp.nsga2(sp.problems.zdt1(4), **kw)
    dedup = sp.nsga2(sp.problems.zdt1(4), **kw, eliminate_duplicates=True)
    initial = dedup.history[0].X
    assert distinct_rows(initial) == 20
    for h in dedup.history:
        np.testing.assert_array_equal(np.unique(h.X, axis=0), np.unique(initial, axis=0))
    assert distinct_rows(plain.history[-1].X) < 20


def test_populations_are_distinct_and_the_run_is_deterministic(tmp_path):
    kw = {"pop_size": 40, "generations": 30, "seed": 8, "record_history": True, "eliminate_duplicates": True}
    one = sp.nsga2(sp.problems.zdt1(6), threads=1, **kw)
    two = sp.nsga2(sp.problems.zdt1(6), threads=2, **kw)
    for h in one.history:
        assert distinct_rows(h.X) == 40
    np.testing.assert_array_equal(one.X, two.X)
    np.testing.assert_array_equal(one.F, two.F)
    # Checkpoint and resume: the same run.
    path = tmp_path / "run.ckpt"
    sp.nsga2(sp.problems.zdt1(6), **(kw | {"generations": 12}), checkpoint_path=path)
    resumed = sp.nsga2(sp.problems.zdt1(6), **kw, checkpoint_path=path, resume=True)
    digest = [hashlib.sha256(np.ascontiguousarray(r.X).tobytes()).hexdigest() for r in (one, resumed)]
    assert digest[0] == digest[1]


def test_off_is_the_paper_survival():
    a = sp.nsga2(sp.problems.zdt1(6), pop_size=40, generations=20, seed=2)
    b = sp.nsga2(sp.problems.zdt1(6), pop_size=40, generations=20, seed=2, eliminate_duplicates=False)
    np.testing.assert_array_equal(a.X, b.X)
