"""The normalised hypervolume against areas worked out by hand."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from sensorplan.quality import hypervolume_2d, log10_f1, normalised_hypervolume


def test_hypervolume_of_a_hand_made_front_in_both_spaces() -> None:
    # Normalised by lo = (0, 0), hi = (10, 1): the points (0.2, 0.9), (0.5, 0.4), (0.8, 0.1); to
    # (1.1, 1.1) the area is 0.3 * 0.2 + 0.3 * 0.7 + 0.3 * 1.0 = 0.57.
    F = np.array([[2.0, 0.9], [5.0, 0.4], [8.0, 0.1]])
    assert normalised_hypervolume(F, np.zeros(2), np.array([10.0, 1.0])) == pytest.approx(0.57, rel=1e-12)
    # The same points with f1 taken in log10 (lo = 0, hi = 1 in that space).
    L = np.c_[10 ** (F[:, 0] / 10), F[:, 1]]
    np.testing.assert_allclose(log10_f1(L), np.c_[F[:, 0] / 10, F[:, 1]], rtol=1e-15)
    assert normalised_hypervolume(L, np.zeros(2), np.ones(2), log_f1=True) == pytest.approx(0.57, rel=1e-12)


def test_plans_beyond_the_reference_add_nothing() -> None:
    F = np.array([[0.5, 0.5]])
    alone = normalised_hypervolume(F, np.zeros(2), np.ones(2))
    assert alone == pytest.approx(0.36, rel=1e-12)  # 0.6 * 0.6
    beyond = np.r_[F, [[1.2, 0.0], [0.0, 1.5]]]
    assert normalised_hypervolume(beyond, np.zeros(2), np.ones(2)) == pytest.approx(alone, rel=1e-12)
    assert normalised_hypervolume(np.array([[2.0, 2.0]]), np.zeros(2), np.ones(2)) == 0.0
    assert normalised_hypervolume(np.zeros((0, 2)), np.zeros(2), np.ones(2)) == 0.0
    # A flat objective (lo == hi) is shifted, not scaled.
    assert normalised_hypervolume(np.array([[0.5, 3.0]]), np.array([0.0, 3.0]), np.array([1.0, 3.0])) == pytest.approx(
        0.6 * 1.1
    )


def test_the_2d_hypervolume_is_moocores_bit_for_bit() -> None:
    """hypervolume_2d (the run's per-generation hypervolume, without importing moocore) against
    moocore's own on random staircases: equal as floats, not only close; ties in x and in y, repeated
    points and points on the reference's edges included."""
    import moocore

    rng = np.random.default_rng(7)
    ref = np.array([1.1, 1.1])
    for trial in range(400):
        k = int(rng.integers(1, 120))
        G = rng.uniform(-0.2, 1.1, size=(k, 2))
        if trial % 3 == 0:  # ties: a coarse grid, repeated points
            G = np.round(G * 8) / 8
            G = G[np.all(G < ref, axis=1)]
            if len(G) == 0:
                continue
        G = np.minimum(G, np.nextafter(ref, 0.0))
        assert hypervolume_2d(G, ref) == float(moocore.hypervolume(G, ref=ref)), trial
    assert hypervolume_2d(np.array([[0.0, 0.0]]), ref) == pytest.approx(1.21, rel=1e-15)
    assert hypervolume_2d(np.array([[0.1, 1.0], [1.0, 0.1], [0.5, 0.5]]), ref) == pytest.approx(
        1.0 * 0.1 + 0.6 * 0.5 + 0.1 * 0.4, rel=1e-12
    )


def test_the_run_imports_no_moocore(small_scenario: Path) -> None:
    """A run's hypervolumes (progress and history, two objectives) leave moocore unimported, and with
    it urllib and ssl."""
    import subprocess
    import sys

    code = (
        "import sys, sensorplan as sp; from sensorplan.progress import Progress; import io\n"
        f"scn = sp.Scenario.load({str(small_scenario)!r})\n"
        "with Progress(scn.nsga2.generations, False, io.StringIO()) as p: r = sp.plan(scn, callback=p)\n"
        "assert r.history and all(h['hypervolume'] > 0 for h in r.history[-1:]), r.history[-1]\n"
        "print(sorted(m for m in ('moocore', 'ssl', 'urllib.request') if m in sys.modules))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "[]", out.stdout


def test_points_beyond_the_reference_add_nothing_as_in_moocore() -> None:
    import moocore

    ref = np.array([1.0, 1.0])
    for G in ([[1.5, 0.5]], [[0.5, 0.5], [1.5, 0.2]], [[0.2, 1.0], [0.5, 0.5]]):
        pts = np.array(G, dtype=float)
        assert hypervolume_2d(pts, ref) == pytest.approx(float(moocore.hypervolume(pts, ref=ref)), abs=0.0)
