"""The normalised hypervolume against areas worked out by hand."""

from __future__ import annotations

import numpy as np
import pytest

from sensorplan.quality import log10_f1, normalised_hypervolume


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
