"""Benchmark problems with known Pareto fronts (evaluated in C++, in parallel).

Each function returns a problem for :func:`sensorplan.nsga2` with ``.pareto_front(k)``: ``k``
points of the true front (exactly ``k`` for two objectives, ordered by the first; for more, the
smallest Das-Dennis simplex lattice with at least ``k`` points).

- ZDT1, ZDT2, ZDT3, ZDT4, ZDT6: Zitzler, Deb & Thiele, Evolutionary Computation 8(2), 2000.
- DTLZ1, DTLZ2: Deb, Thiele, Laumanns & Zitzler, "Scalable test problems for evolutionary
  multiobjective optimization", 2005; ``n_var = n_obj + 4`` and ``n_obj + 9`` by default.
- TNK: Tanaka et al. 1995, two variables in [0, pi], two constraints (as in Deb et al. 2002).
"""

from __future__ import annotations

from . import _core

__all__ = ["dtlz1", "dtlz2", "tnk", "zdt1", "zdt2", "zdt3", "zdt4", "zdt6"]

TestProblem = _core.TestProblem


def zdt1(n_var: int = 30) -> TestProblem:
    """ZDT1: convex front f2 = 1 - sqrt(f1)."""
    return _core.make_zdt(1, n_var)


def zdt2(n_var: int = 30) -> TestProblem:
    """ZDT2: concave front f2 = 1 - f1^2."""
    return _core.make_zdt(2, n_var)


def zdt3(n_var: int = 30) -> TestProblem:
    """ZDT3: front in five disconnected pieces."""
    return _core.make_zdt(3, n_var)


def zdt4(n_var: int = 10) -> TestProblem:
    """ZDT4: ZDT1's front behind 21^9 local fronts (x2..xn in [-5, 5])."""
    return _core.make_zdt(4, n_var)


def zdt6(n_var: int = 10) -> TestProblem:
    """ZDT6: concave front, non-uniformly populated search space."""
    return _core.make_zdt(6, n_var)


def dtlz1(n_obj: int = 3, n_var: int | None = None) -> TestProblem:
    """DTLZ1: linear front sum(f) = 1/2, many local fronts."""
    return _core.make_dtlz(1, n_obj + 4 if n_var is None else n_var, n_obj)


def dtlz2(n_obj: int = 3, n_var: int | None = None) -> TestProblem:
    """DTLZ2: spherical front sum(f^2) = 1."""
    return _core.make_dtlz(2, n_obj + 9 if n_var is None else n_var, n_obj)


def tnk() -> TestProblem:
    """TNK: minimise (x1, x2) outside a wavy unit circle and inside a disc; disconnected front."""
    return _core.make_tnk()
