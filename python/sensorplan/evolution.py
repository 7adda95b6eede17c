"""The evolutionary engine: NSGA-II (Deb et al. 2002) on any box-bounded multi-objective problem.

The engine is C++ (``sensorplan._core``); this module gives it a typed, documented face:
:func:`nsga2`, its :class:`Nsga2Result`, :class:`Problem` for problems written in Python, and the
building blocks :func:`non_dominated_sort`, :func:`crowding_distance` and :func:`hypervolume`.
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

__all__ = [
    "GenerationRecord",
    "Nsga2Result",
    "Problem",
    "crowding_distance",
    "hypervolume",
    "non_dominated_sort",
    "nsga2",
]

Callback = Callable[[int, NDArray[np.float64], NDArray[np.float64], NDArray[np.float64], int], Any]


class Problem(_core.CallableProblem):
    """A problem evaluated by a vectorised Python function.

    Parameters
    ----------
    evaluate
        ``evaluate(X) -> F`` or ``-> (F, violations)``: ``X`` is an ``(N, n_var)`` array of
        decision vectors, ``F`` the ``(N, n_obj)`` objectives to minimise and ``violations`` the
        ``(N,)`` aggregated constraint violations (0 = feasible, > 0 = by how much the constraints
        are violated). It runs on the calling thread with the GIL held, one batch per generation.
    lower, upper
        Bounds of the ``n_var`` variables.
    n_obj
        Number of objectives.
    periodic
        Per variable, whether it is an angle that wraps around ``[lower, upper)`` (an azimuth)
        instead of being clamped to its bounds. Default: none.
    """

    def __init__(
        self,
        evaluate: Callable[[NDArray[np.float64]], Any],
        lower: ArrayLike,
        upper: ArrayLike,
        n_obj: int,
        periodic: Sequence[bool] | None = None,
    ) -> None:
        if not callable(evaluate):
            raise TypeError("evaluate must be callable")
        lo = np.atleast_1d(np.asarray(lower, dtype=float))
        hi = np.atleast_1d(np.asarray(upper, dtype=float))
        super().__init__(evaluate, lo, hi, int(n_obj), list(periodic or []))

    def __repr__(self) -> str:
        return f"<sensorplan Problem: n_var={self.n_var}, n_obj={self.n_obj}>"


@dataclass(frozen=True, eq=False)
class GenerationRecord:
    """The parent population after one generation (generation 0: the initial population)."""

    generation: int
    evaluations: int
    X: NDArray[np.float64]
    F: NDArray[np.float64]
    violations: NDArray[np.float64]


@dataclass(frozen=True, repr=False, eq=False)
class Nsga2Result:
    """The final population of an NSGA-II run.

    Attributes
    ----------
    X, F, violations
        Decision vectors ``(N, n_var)``, objectives ``(N, n_obj)`` and constraint violations
        ``(N,)`` of the final population.
    rank, crowding
        Non-domination rank (0 = non-dominated, under constrained domination) and crowding
        distance of each individual, as the engine's selection saw them.
    generations
        Generations run (the initial population is generation 0).
    evaluations
        Problem evaluations, ``pop_size * (generations + 1)``.
    history
        One :class:`GenerationRecord` per generation when ``record_history=True``, else empty.
    timings
        Seconds spent in evaluation, sorting, crowding, variation and in total.
    stopped_by
        Why the run ended: ``"generations"`` (all of them run), ``"callback"`` or ``"time_limit"``.
    """

    X: NDArray[np.float64]
    F: NDArray[np.float64]
    violations: NDArray[np.float64]
    rank: NDArray[np.int32]
    crowding: NDArray[np.float64]
    generations: int
    evaluations: int
    history: list[GenerationRecord] = field(default_factory=list)
    timings: dict[str, float] = field(default_factory=dict)
    stopped_by: str = "generations"

    @property
    def feasible(self) -> NDArray[np.bool_]:
        """Mask of the feasible individuals (violation 0)."""
        feasible: NDArray[np.bool_] = self.violations == 0
        return feasible

    def front(self) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """``(X, F)`` of the feasible non-dominated individuals, ordered by the first objective."""
        mask = self.feasible & (self.rank == 0)
        X, F = self.X[mask], self.F[mask]
        order = np.lexsort(F.T[::-1])
        return X[order], F[order]

    def __repr__(self) -> str:
        n, n_var = self.X.shape
        return (
            f"Nsga2Result(pop_size={n}, n_var={n_var}, n_obj={self.F.shape[1]}, "
            f"generations={self.generations}, evaluations={self.evaluations}, "
            f"feasible={int(self.feasible.sum())}, front={len(self.front()[1])})"
        )


def _record(d: dict[str, Any]) -> GenerationRecord:
    return GenerationRecord(d["generation"], d["evaluations"], d["X"], d["F"], d["violations"])


def nsga2(
    problem: _core.Problem,
    pop_size: int = 100,
    generations: int = 250,
    seed: int = 1,
    crossover_prob: float = 0.9,
    crossover_eta: float = 20.0,
    mutation_prob: float | None = None,
    mutation_eta: float = 20.0,
    callback: Callback | None = None,
    *,
    threads: int = 0,
    record_history: bool = False,
    checkpoint_path: str | os.PathLike[str] | None = None,
    checkpoint_every: int = 0,
    resume: bool = False,
    checkpoint_tag: str = "",
    time_limit: float = 0.0,
    initial: ArrayLike | None = None,
    eliminate_duplicates: bool = False,
) -> Nsga2Result:
    """Minimise a multi-objective problem with NSGA-II (Deb et al. 2002).

    Constrained domination (a feasible solution beats an infeasible one; of two infeasible ones the
    smaller violation wins), crowded binary tournaments, bounded SBX (paper Eq. 7) and polynomial
    mutation (Eq. 8) as in Deb's reference code, (mu + lambda) survival. The result is bit-identical
    for the same seed whatever the thread count, in any process, and across checkpoint and resume.

    Parameters
    ----------
    problem
        A problem from :mod:`sensorplan.problems`, a :class:`Problem` (evaluated in Python) or
        another C++ problem of sensorplan (evaluated in parallel with the GIL released).
    pop_size
        Population size N (>= 2); each generation makes N offspring.
    generations
        Generations after the initial population; evaluations are ``N * (generations + 1)``.
    seed
        Seed of the one random generator the run consumes (a non-negative integer).
    crossover_prob, crossover_eta
        Probability that a pair of parents is crossed (then each variable with probability 0.5),
        and SBX's distribution index.
    mutation_prob, mutation_eta
        Probability that each variable is mutated (``None``: ``1 / n_var``), and the polynomial
        mutation's distribution index.
    callback
        ``callback(generation, X, F, violations, evaluations)``, called with the parents after the
        initial population (generation 0) and after every generation; a truthy return value stops
        the run there. Ctrl-C stops the run between generations with ``KeyboardInterrupt``.
    threads
        Threads evaluating each batch (0: all available). Python problems always run serially.
    record_history
        Keep every generation's parents in ``result.history`` (a resumed run continues the
        history stored in its checkpoint).
    checkpoint_path, checkpoint_every
        Write the whole state of the run to this file every ``checkpoint_every`` generations (0:
        only at the end) and at the end of the run, atomically (temporary file, then rename).
    resume
        Continue the run saved in ``checkpoint_path`` up to ``generations``. The checkpoint must
        belong to the same problem (variables, objectives, bounds, periodicity), ``pop_size`` and
        ``checkpoint_tag``, or a ValueError says what differs. The operators' settings are taken
        from this call.
    checkpoint_tag
        A string identifying the problem beyond its shape, e.g. a hash of the scenario, stored in
        and checked against checkpoints.
    time_limit
        Seconds (0: none), counted from the start of this call: the run stops after the last
        generation that ends within them (``generations`` stays an upper bound; a generation is not
        started when the one before it, repeated, would end past the limit, and one that still does
        is undone). The result then depends on the machine's speed; ``result.generations`` says how
        many generations were run, and a run of that many without a limit gives the same result.
    initial
        Up to ``pop_size`` decision vectors ``(k, n_var)`` within the bounds placed first in the
        initial population; the rest are random as always. Default: none (all random).
    eliminate_duplicates
        Survival takes an individual whose genes equal (bit for bit) an earlier one's only when the
        distinct ones do not fill the population. Default: off (the paper's survival).
    """
    if not isinstance(problem, _core.Problem):
        raise TypeError(
            "problem must be a sensorplan problem (sensorplan.problems.*, sensorplan.Problem, ...), "
            f"got {type(problem).__name__}"
        )
    if isinstance(seed, bool) or not isinstance(seed, int | np.integer) or not 0 <= seed < 2**64:
        raise ValueError(f"seed must be an integer in [0, 2**64), got {seed!r}")
    if mutation_prob is not None and not 0.0 <= mutation_prob <= 1.0:
        raise ValueError(f"mutation_prob must be in [0, 1] or None, got {mutation_prob}")
    if resume and checkpoint_path is None:
        raise ValueError("resume=True needs a checkpoint_path")
    if callback is not None and not callable(callback):
        raise TypeError("callback must be callable")
    if isinstance(time_limit, bool) or not np.isfinite(time_limit) or time_limit < 0:
        raise ValueError(f"time_limit must be a finite number of seconds >= 0, got {time_limit!r}")
    out = _core.nsga2(
        problem,
        int(pop_size),
        int(generations),
        int(seed),
        float(crossover_prob),
        float(crossover_eta),
        -1.0 if mutation_prob is None else float(mutation_prob),
        float(mutation_eta),
        int(threads),
        bool(record_history),
        "" if checkpoint_path is None else os.fspath(checkpoint_path),
        int(checkpoint_every),
        bool(resume),
        str(checkpoint_tag),
        callback,
        float(time_limit),
        None if initial is None else np.ascontiguousarray(np.atleast_2d(np.asarray(initial, dtype=float))),
        bool(eliminate_duplicates),
    )
    return Nsga2Result(
        X=out["X"],
        F=out["F"],
        violations=out["violations"],
        rank=out["rank"],
        crowding=out["crowding"],
        generations=out["generation"],
        evaluations=out["evaluations"],
        history=[_record(h) for h in out["history"]],
        timings=dict(out["timings"]),
        stopped_by=str(out["stopped_by"]),
    )


def _objectives(F: ArrayLike) -> NDArray[np.float64]:
    F = np.asarray(F, dtype=float)
    if F.ndim != 2 or F.shape[1] < 1:
        raise ValueError(f"F must be an (N, n_obj) array, got shape {F.shape}")
    return F


def non_dominated_sort(F: ArrayLike, violations: ArrayLike | None = None) -> NDArray[np.int32]:
    """Rank (0 = non-dominated) of each row of ``F`` under constrained domination."""
    F = _objectives(F)
    v = np.zeros(len(F)) if violations is None else np.asarray(violations, dtype=float)
    if v.shape != (len(F),):
        raise ValueError(f"violations must have shape ({len(F)},), got {v.shape}")
    return np.asarray(_core.non_dominated_sort(F, v))


def crowding_distance(F: ArrayLike) -> NDArray[np.float64]:
    """Crowding distance of each row of ``F`` taken as one front (boundary points: inf)."""
    return np.asarray(_core.crowding_distance(_objectives(F)))


def hypervolume(F: ArrayLike, reference: ArrayLike) -> float:
    """Hypervolume (moocore) dominated by the rows of ``F`` up to the ``reference`` point."""
    import moocore

    F = _objectives(F)
    return float(moocore.hypervolume(F, ref=np.asarray(reference, dtype=float)))
