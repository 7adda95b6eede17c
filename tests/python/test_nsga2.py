import hashlib
import os
import signal
import subprocess
import sys
import threading

import numpy as np
import pytest

import sensorplan as sp

# Hypervolume of ZDT1's analytic front f2 = 1 - sqrt(f1) up to (1.1, 1.1): 0.1 + 2/3 + 0.11.
ZDT1_TRUE_HV = 0.1 + 2 / 3 + 0.11


def test_moocore_hypervolume_of_the_zdt1_front_matches_the_analytic_value():
    front = sp.problems.zdt1().pareto_front(20000)
    assert sp.hypervolume(front, [1.1, 1.1]) == pytest.approx(ZDT1_TRUE_HV, abs=1e-4)


@pytest.mark.parametrize("name", ["zdt1", "zdt2", "zdt3"])
def test_zdt_final_hypervolume_within_one_percent_of_the_true_front(name):
    # The true front is represented by as many points as the population (evenly spaced in f1):
    # 100 points cannot dominate all the continuous front does (for ZDT2 the gaps alone cost 0.9%).
    problem = getattr(sp.problems, name)(n_var=30)
    result = sp.nsga2(problem, pop_size=100, generations=250, seed=1)
    ref = [1.1, 1.1]
    true_hv = sp.hypervolume(problem.pareto_front(100), ref)
    assert sp.hypervolume(result.F, ref) >= 0.99 * true_hv
    assert result.evaluations == 100 * 251


def test_constrained_tnk_reaches_its_front_all_feasible():
    problem = sp.problems.tnk()
    result = sp.nsga2(problem, pop_size=100, generations=250, seed=3)
    assert np.all(result.violations == 0)
    front = problem.pareto_front(5000)
    nearest = np.min(np.linalg.norm(result.F[:, None, :] - front[None, :, :], axis=2), axis=1)
    assert np.median(nearest) < 1e-3
    assert nearest.max() < 0.02
    ref = [1.2, 1.2]
    assert sp.hypervolume(result.F, ref) >= 0.98 * sp.hypervolume(front, ref)


def test_python_problem_with_constraints_finds_its_front():
    # minimise (x, y) subject to x + y >= 1 on [0, 1]^2: the front is x + y = 1.
    def evaluate(X):
        return X[:, :2].copy(), np.maximum(0.0, 1.0 - X[:, 0] - X[:, 1])

    problem = sp.Problem(evaluate, [0, 0, 0], [1, 1, 1], n_obj=2)
    result = sp.nsga2(problem, pop_size=100, generations=150, seed=2)
    assert np.all(result.violations == 0)
    assert np.median(result.F.sum(axis=1)) < 1.005  # random feasible points: about 1.3
    t = np.linspace(0, 1, 100)
    true_hv = sp.hypervolume(np.c_[t, 1 - t], [1.1, 1.1])
    assert sp.hypervolume(result.F, [1.1, 1.1]) >= 0.99 * true_hv


def test_periodic_variable_wraps_around():
    # Two objectives: angular distance to 355 and to 5 degrees; the Pareto set is the short arc
    # through 0 / 360, which only a wrapping variable can fill from both sides.
    def angle(a, b):
        return np.abs((a - b + 180.0) % 360.0 - 180.0)

    def evaluate(X):
        return np.c_[angle(X[:, 0], 355.0), angle(X[:, 0], 5.0)]

    problem = sp.Problem(evaluate, [0.0], [360.0], n_obj=2, periodic=[True])
    result = sp.nsga2(problem, pop_size=40, generations=60, seed=4)
    x = result.X[:, 0]
    assert np.all((x >= 0) & (x < 360))
    assert np.all((x >= 354.999) | (x <= 5.001))
    assert np.any(x > 355)
    assert np.any(x < 5)


def _digest(result):
    return hashlib.sha256(result.X.tobytes() + result.F.tobytes()).hexdigest()


def test_bit_identical_for_any_thread_count():
    problem = sp.problems.zdt3(n_var=30)
    problem.parallel_grain = 1  # split even batches of 100 over the threads
    one = sp.nsga2(problem, generations=20, seed=7, threads=1)
    two = sp.nsga2(problem, generations=20, seed=7, threads=2)
    assert _digest(one) == _digest(two)
    assert _digest(sp.nsga2(problem, generations=20, seed=8, threads=2)) != _digest(one)


def test_bit_identical_across_processes():
    code = (
        "import hashlib, sensorplan as sp\n"
        "r = sp.nsga2(sp.problems.zdt1(30), generations=20, seed=11)\n"
        "print(hashlib.sha256(r.X.tobytes() + r.F.tobytes()).hexdigest())\n"
    )
    other = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    here = sp.nsga2(sp.problems.zdt1(30), generations=20, seed=11)
    assert other.stdout.strip() == _digest(here)


def test_callback_sees_every_generation_and_stops_at_five():
    seen = []

    def callback(generation, X, F, violations, evaluations):
        assert X.shape == (20, 10)
        assert F.shape == (20, 2)
        assert violations.shape == (20,)
        seen.append((generation, evaluations))
        return generation == 5

    result = sp.nsga2(sp.problems.zdt1(10), pop_size=20, generations=50, callback=callback)
    assert result.generations == 5
    assert result.evaluations == 20 * 6
    assert seen == [(g, 20 * (g + 1)) for g in range(6)]


def test_callback_errors_propagate():
    def callback(generation, X, F, violations, evaluations):
        if generation == 2:
            raise RuntimeError("stop here")

    with pytest.raises(RuntimeError, match="stop here"):
        sp.nsga2(sp.problems.zdt1(10), pop_size=20, generations=50, callback=callback)


def test_ctrl_c_stops_the_run_with_keyboard_interrupt():
    timer = threading.Timer(0.3, os.kill, args=(os.getpid(), signal.SIGINT))
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt):
            sp.nsga2(sp.problems.zdt1(30), generations=10**7)
    finally:
        timer.cancel()


def test_history_records_each_generation():
    result = sp.nsga2(sp.problems.zdt2(10), pop_size=12, generations=4, record_history=True)
    assert [h.generation for h in result.history] == [0, 1, 2, 3, 4]
    assert [h.evaluations for h in result.history] == [12, 24, 36, 48, 60]
    np.testing.assert_array_equal(result.history[-1].X, result.X)
    assert sp.nsga2(sp.problems.zdt2(10), pop_size=12, generations=4).history == []


def test_resumed_run_ends_bit_identical(tmp_path):
    problem = sp.problems.zdt1(30)
    path = tmp_path / "run.ckpt"
    whole = sp.nsga2(problem, generations=25, seed=5, record_history=True)
    stopped = sp.nsga2(
        problem,
        generations=25,
        seed=5,
        record_history=True,
        checkpoint_path=path,
        checkpoint_every=4,
        callback=lambda g, *_: g == 10,
    )
    assert stopped.generations == 10
    assert path.exists()
    resumed = sp.nsga2(problem, generations=25, seed=5, record_history=True, checkpoint_path=path, resume=True)
    assert resumed.generations == 25
    assert resumed.evaluations == whole.evaluations
    assert _digest(resumed) == _digest(whole)
    assert len(resumed.history) == 26
    np.testing.assert_array_equal(resumed.history[7].F, whole.history[7].F)
    assert not list(tmp_path.glob("*.tmp*"))  # the atomic write left no temporary behind


def test_checkpoint_of_another_run_is_refused(tmp_path):
    path = tmp_path / "run.ckpt"
    sp.nsga2(sp.problems.zdt1(30), generations=2, checkpoint_path=path, checkpoint_tag="scene-a")
    with pytest.raises(ValueError, match="n_var=20"):
        sp.nsga2(sp.problems.zdt1(20), checkpoint_path=path, resume=True, checkpoint_tag="scene-a")
    with pytest.raises(ValueError, match="tag=scene-b"):
        sp.nsga2(sp.problems.zdt1(30), checkpoint_path=path, resume=True, checkpoint_tag="scene-b")
    path.write_bytes(b"not a checkpoint")
    with pytest.raises(ValueError, match="not a sensorplan NSGA-II checkpoint"):
        sp.nsga2(sp.problems.zdt1(30), checkpoint_path=path, resume=True)
    with pytest.raises(FileNotFoundError):
        sp.nsga2(sp.problems.zdt1(30), checkpoint_path=tmp_path / "missing", resume=True)


def test_front_is_the_feasible_non_dominated_subset_in_order():
    result = sp.nsga2(sp.problems.tnk(), pop_size=40, generations=3, seed=9)
    _X, F = result.front()
    mask = (result.violations == 0) & (sp.non_dominated_sort(result.F, result.violations) == 0)
    assert len(F) == mask.sum()
    assert np.all(np.diff(F[:, 0]) >= 0)
    assert "Nsga2Result(pop_size=40, n_var=2, n_obj=2, generations=3" in repr(result)


def test_bad_arguments_raise():
    zdt1 = sp.problems.zdt1(30)
    with pytest.raises(TypeError):
        sp.nsga2(lambda X: X, generations=1)
    with pytest.raises(ValueError, match="seed"):
        sp.nsga2(zdt1, seed=-1)
    with pytest.raises(ValueError, match="pop_size"):
        sp.nsga2(zdt1, pop_size=1)
    with pytest.raises(ValueError, match="crossover_prob"):
        sp.nsga2(zdt1, crossover_prob=2.0)
    with pytest.raises(ValueError, match="mutation_prob"):
        sp.nsga2(zdt1, mutation_prob=1.5)
    with pytest.raises(ValueError, match="resume"):
        sp.nsga2(zdt1, resume=True)
    with pytest.raises(ValueError, match="bounds"):
        sp.Problem(lambda X: X, [0, 1], [1, 0], n_obj=2)
    bad_shape = sp.Problem(lambda X: X[:, :1], [0, 0], [1, 1], n_obj=2)
    with pytest.raises(ValueError, match=r"shape \(100, 2\)"):
        sp.nsga2(bad_shape, generations=1)
    nan = sp.Problem(lambda X: np.full((len(X), 2), np.nan), [0, 0], [1, 1], n_obj=2)
    with pytest.raises(ValueError, match="finite"):
        sp.nsga2(nan, generations=1)


def _brute_force_ranks(F, v):
    def dominates(a, b):
        if v[a] == 0 and v[b] > 0:
            return True
        if v[a] > 0:
            return v[b] > 0 and v[a] < v[b]
        return v[b] == 0 and np.all(F[a] <= F[b]) and np.any(F[a] < F[b])

    rank = np.full(len(F), -1)
    k = 0
    while np.any(rank < 0):
        left = np.flatnonzero(rank < 0)
        front = [i for i in left if not any(dominates(j, i) for j in left if j != i)]
        rank[front] = k
        k += 1
    return rank


def test_sorting_and_crowding_against_brute_force():
    rng = np.random.default_rng(0)
    for m in (2, 3):
        F = rng.integers(0, 5, size=(60, m)).astype(float)  # many ties and duplicates
        v = np.where(rng.random(60) < 0.3, rng.integers(1, 3, 60), 0).astype(float)
        np.testing.assert_array_equal(sp.non_dominated_sort(F, v), _brute_force_ranks(F, v))
    # Distinct values: each interior point's crowding is the sum of its normalised neighbour gaps.
    F = rng.random((30, 2))
    F[:, 1] = 7.0  # a flat objective contributes nothing, and must not divide by zero
    d = sp.crowding_distance(F)
    order = np.argsort(F[:, 0])
    gaps = (F[order[2:], 0] - F[order[:-2], 0]) / np.ptp(F[:, 0])
    np.testing.assert_allclose(d[order[1:-1]], gaps)
    assert np.isinf(d[order[0]])
    assert np.isinf(d[order[-1]])


def test_time_limit_stops_after_the_last_generation_within_it_and_replays_exactly():
    # Each generation takes at least 20 ms (the callback sleeps), so 10**6 generations cannot fit in
    # 0.5 s: the limit must stop the run.
    import time

    seen = []

    def slow(generation, X, F, violations, evaluations):
        seen.append(generation)
        time.sleep(0.02)

    problem = sp.problems.zdt1(10)
    limited = sp.nsga2(problem, pop_size=20, generations=10**6, seed=5, callback=slow, time_limit=0.5)
    assert limited.stopped_by == "time_limit"
    assert 0 < limited.generations < 10**6
    assert limited.evaluations == 20 * (limited.generations + 1)
    # No generation past the one kept was shown to the callback (an undone one never is).
    assert seen == list(range(limited.generations + 1))
    replay = sp.nsga2(problem, pop_size=20, generations=limited.generations, seed=5)
    assert replay.stopped_by == "generations"
    assert _digest(replay) == _digest(limited)


def test_time_limit_must_be_a_finite_non_negative_number():
    for bad in (-1.0, float("inf"), float("nan")):
        with pytest.raises(ValueError, match="time_limit"):
            sp.nsga2(sp.problems.zdt1(10), pop_size=20, generations=2, time_limit=bad)


def test_initial_plans_open_the_initial_population_and_the_rest_is_unchanged():
    problem = sp.problems.zdt1(10)
    initial = np.full((3, 10), 0.25)
    seeded = sp.nsga2(problem, pop_size=20, generations=1, seed=6, initial=initial, record_history=True)
    plain = sp.nsga2(problem, pop_size=20, generations=1, seed=6, record_history=True)
    np.testing.assert_array_equal(seeded.history[0].X[:3], initial)
    np.testing.assert_array_equal(seeded.history[0].X[3:], plain.history[0].X[3:])
    with pytest.raises(ValueError, match="outside"):
        sp.nsga2(problem, pop_size=20, generations=1, initial=np.full((1, 10), 2.0))
    with pytest.raises(ValueError, match="at most pop_size"):
        sp.nsga2(problem, pop_size=20, generations=1, initial=np.full((21, 10), 0.5))
