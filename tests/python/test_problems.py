import numpy as np
import pytest

import sensorplan as sp


def test_zdt_pareto_set_evaluates_onto_the_analytic_fronts():
    t = np.linspace(0, 1, 11)
    X = np.zeros((11, 30))
    X[:, 0] = t
    expected = {
        "zdt1": 1 - np.sqrt(t),
        "zdt2": 1 - t**2,
        "zdt3": 1 - np.sqrt(t) - t * np.sin(10 * np.pi * t),
    }
    for name, f2 in expected.items():
        F, v = getattr(sp.problems, name)(30).evaluate(X)
        np.testing.assert_allclose(F[:, 0], t)
        np.testing.assert_allclose(F[:, 1], f2, atol=1e-14)
        assert np.all(v == 0)


def test_fronts_have_the_published_shape():
    front = sp.problems.zdt1().pareto_front(100)
    assert front.shape == (100, 2)
    np.testing.assert_allclose(front[:, 1], 1 - np.sqrt(front[:, 0]))
    zdt3 = sp.problems.zdt3().pareto_front(1000)
    assert zdt3[:, 1].min() == pytest.approx(-0.7733, abs=1e-3)  # Deb 2001's ZDT3 front
    zdt6 = sp.problems.zdt6().pareto_front(50)
    assert zdt6[0, 0] == pytest.approx(0.2807753191)
    d1 = sp.problems.dtlz1().pareto_front(91)
    np.testing.assert_allclose(d1.sum(axis=1), 0.5)
    d2 = sp.problems.dtlz2(n_obj=4).pareto_front(50)
    assert len(d2) >= 50
    np.testing.assert_allclose(np.linalg.norm(d2, axis=1), 1.0)


def test_problem_shapes_and_bounds():
    zdt4 = sp.problems.zdt4()
    assert (zdt4.n_var, zdt4.n_obj) == (10, 2)
    assert zdt4.lower[0] == 0
    assert zdt4.lower[1] == -5
    assert zdt4.upper[1] == 5
    dtlz2 = sp.problems.dtlz2()
    assert (dtlz2.n_var, dtlz2.n_obj) == (12, 3)
    assert sp.problems.dtlz1(n_obj=5).n_var == 9
    tnk = sp.problems.tnk()
    np.testing.assert_allclose(tnk.upper, [np.pi, np.pi])
    assert "zdt4" in repr(zdt4)


def test_tnk_violation_by_hand():
    # (0.1, 0.1): g1 = 0.02 - 1 - 0.1 cos(4 pi) = -1.08; (1, 1) is feasible; (0, 3): g2 = -6.
    F, v = sp.problems.tnk().evaluate(np.array([[0.1, 0.1], [1.0, 1.0], [0.0, 3.0]]))
    np.testing.assert_allclose(v, [1.08, 0.0, 6.0], atol=1e-12)
    np.testing.assert_array_equal(F, [[0.1, 0.1], [1.0, 1.0], [0.0, 3.0]])


def test_dtlz_hypervolume_of_the_front_matches_the_analytic_volume():
    # DTLZ1's front is the simplex sum f = 1/2; from the reference (1, 1, 1) it dominates
    # 1 - (1/2)^3 / 6 of the unit cube, which a dense lattice approaches from below.
    hv = sp.hypervolume(sp.problems.dtlz1().pareto_front(5000), [1, 1, 1])
    assert 1 - 0.5**3 / 6 - 0.01 < hv <= 1 - 0.5**3 / 6 + 1e-12


def test_bad_problem_definitions_raise():
    with pytest.raises(ValueError, match="n_var >= 2"):
        sp.problems.zdt1(n_var=1)
    with pytest.raises(ValueError, match="n_var >= n_obj"):
        sp.problems.dtlz1(n_obj=3, n_var=2)
    with pytest.raises(ValueError, match="columns"):
        sp.problems.zdt1().evaluate(np.zeros((3, 4)))
