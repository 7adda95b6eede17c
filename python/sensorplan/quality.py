"""The quality of a front as one number: the hypervolume of its plans with the objectives normalised,
to the reference point (1.1, 1.1) (1.1 in each objective: (1.1, 1.1, 1.1) with coverage the third).
One function for the three places that measure it: the history of a run (normalised by the final
front), the command line's progress (by the range seen so far) and a sweep's comparison of runs (by
the range over every run of the sweep).

f1 spans orders of magnitude when the number of cameras varies, so the progress and the sweep take it
in log10 (``log_f1=True``); a run's history, whose front does not move that far, takes it as it is.
"""

from __future__ import annotations

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .evolution import hypervolume

__all__ = ["HV_REFERENCE", "hypervolume_2d", "log10_f1", "normalised", "normalised_hypervolume"]

#: Hypervolume reference point in the normalised objective space.
HV_REFERENCE = (1.1, 1.1)


def log10_f1(F: NDArray[np.float64]) -> NDArray[np.float64]:
    """The objectives (log10 f1, f2, ...), f1 kept above 1e-300 so that its logarithm is finite."""
    T: NDArray[np.float64] = np.c_[np.log10(np.maximum(F[:, 0], 1e-300)), F[:, 1:]]
    return T


def normalised(G: NDArray[np.float64], lower: NDArray[np.float64], upper: NDArray[np.float64]) -> NDArray[np.float64]:
    """``G`` scaled so that [lower, upper] becomes [0, 1] (a flat objective is only shifted)."""
    return (G - lower) / np.where(upper > lower, upper - lower, 1.0)


def normalised_hypervolume(
    F: NDArray[np.float64],
    lower: NDArray[np.float64],
    upper: NDArray[np.float64],
    *,
    log_f1: bool = False,
    reference: ArrayLike | None = None,
) -> float:
    """Hypervolume of the plans ``F`` (k, 2) = (f1, f2), or (k, 3) = (f1, f2, 1 - coverage), in the
    normalised objective space, to ``reference`` (default 1.1 in each objective).

    ``lower`` and ``upper`` bound the objectives of that space: (f1, f2, ...), or (log10 f1, f2, ...)
    with ``log_f1``. Plans beyond the reference point add nothing; no plan, or none within it, gives 0."""
    if len(F) == 0:
        return 0.0
    if reference is None:
        reference = HV_REFERENCE if F.shape[1] == 2 else (1.1,) * F.shape[1]
    ref = np.asarray(reference, dtype=float)
    G = normalised(log10_f1(F) if log_f1 else F, lower, upper)
    G = G[np.all(G < ref, axis=1)]
    if len(G) == 0:
        return 0.0
    return hypervolume_2d(G, ref) if G.shape[1] == 2 else float(hypervolume(G, ref))


def hypervolume_2d(G: NDArray[np.float64], reference: NDArray[np.float64]) -> float:
    """The hypervolume of the points ``G`` (k, 2) below ``reference`` (finite or -inf; a point not
    below it in both objectives adds nothing), bit for bit the value of moocore's (its
    ``hv2d``: the points sorted by x then y, the staircase's rectangles added in that order), without
    importing moocore: `sensorplan run` computes one a generation (its progress, then the history's)
    and moocore's import (urllib, ssl: 30 ms, and OpenSSL's clean-up at exit) was most of their cost."""
    G = G[np.all(G < reference, axis=1)]  # as moocore: a point not below the reference adds nothing
    order = np.lexsort((G[:, 1], G[:, 0]))
    x, y = G[order, 0], G[order, 1]
    below = np.minimum.accumulate(np.r_[reference[1], y])[:-1]  # the staircase's height before each point
    step = y < below
    areas = (reference[0] - x[step]) * (below[step] - y[step])
    return float(np.add.accumulate(areas)[-1]) if len(areas) else 0.0
