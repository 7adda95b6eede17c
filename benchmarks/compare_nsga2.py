"""sensorplan's NSGA-II side by side with pymoo's and pygmo's, in one run, on one machine.

ZDT1 with 30 variables, N = 100, 250 generations after the initial population (25,100 evaluations
each), the same operators: SBX with probability 0.9 per pair and eta 20, polynomial mutation with
probability 1/30 per variable and eta 20; seeds 1-5. Every library evaluates ZDT1 in compiled code
as far as it allows: sensorplan's ZDT1 is C++, pygmo's is C++, pymoo's is numpy-vectorised. All run
on one thread. Prints the median wall time and final hypervolume (moocore, reference (1.1, 1.1)) of
each, and the ratios. Needs the `bench` extra (pymoo, pygmo).

    .venv/bin/python benchmarks/compare_nsga2.py [--seeds 5]
"""

from __future__ import annotations

import argparse
import platform
import time

import numpy as np

import sensorplan as sp

N_VAR, POP, GENERATIONS = 30, 100, 250
REF = [1.1, 1.1]


def run_sensorplan(seed: int) -> tuple[float, np.ndarray]:
    problem = sp.problems.zdt1(N_VAR)
    t = time.perf_counter()
    result = sp.nsga2(problem, POP, GENERATIONS, seed, 0.9, 20.0, 1 / N_VAR, 20.0, threads=1)
    return time.perf_counter() - t, result.F


def run_pygmo(seed: int) -> tuple[float, np.ndarray]:
    import pygmo as pg

    problem = pg.problem(pg.zdt(prob_id=1, param=N_VAR))
    algorithm = pg.algorithm(pg.nsga2(gen=GENERATIONS, cr=0.9, eta_c=20.0, m=1 / N_VAR, eta_m=20.0, seed=seed))
    t = time.perf_counter()
    population = algorithm.evolve(pg.population(problem, POP, seed=seed))
    return time.perf_counter() - t, population.get_f()


def run_pymoo(seed: int) -> tuple[float, np.ndarray]:
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize
    from pymoo.problems import get_problem

    problem = get_problem("zdt1", n_var=N_VAR)
    algorithm = NSGA2(pop_size=POP, crossover=SBX(prob=0.9, eta=20), mutation=PM(prob_var=1 / N_VAR, eta=20))
    t = time.perf_counter()
    # pymoo counts the initial population as generation 1.
    result = minimize(problem, algorithm, ("n_gen", GENERATIONS + 1), seed=seed, verbose=False)
    return time.perf_counter() - t, result.pop.get("F")


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--seeds", type=int, default=5)
    args = parser.parse_args()
    runners = {"sensorplan": run_sensorplan, "pygmo": run_pygmo, "pymoo": run_pymoo}
    for run in runners.values():  # warm up imports and caches outside the timing
        run(0)
    times: dict[str, list[float]] = {name: [] for name in runners}
    hvs: dict[str, list[float]] = {name: [] for name in runners}
    for seed in range(1, args.seeds + 1):
        for name, run in runners.items():  # interleaved, so machine load hits all alike
            seconds, F = run(seed)
            times[name].append(seconds)
            hvs[name].append(sp.hypervolume(F, REF))

    t = {name: float(np.median(v)) for name, v in times.items()}
    hv = {name: float(np.median(v)) for name, v in hvs.items()}
    print(
        f"ZDT1, n_var={N_VAR}, N={POP}, {GENERATIONS} generations, SBX 0.9/20, PM 1/{N_VAR}/20,"
        f" {args.seeds} seeds, one thread; {platform.processor() or platform.machine()},"
        f" Python {platform.python_version()}"
    )
    print(f"{'library':<12}{'median time [s]':>17}{'time / sensorplan':>19}{'median HV':>12}{'HV - sensorplan':>17}")
    for name in runners:
        print(
            f"{name:<12}{t[name]:>17.4f}{t[name] / t['sensorplan']:>19.1f}"
            f"{hv[name]:>12.5f}{hv[name] - hv['sensorplan']:>+17.5f}"
        )
    print()
    print(f"sensorplan / pygmo time: {t['sensorplan'] / t['pygmo']:.2f}x  (target <= 0.5x)")
    print(f"pymoo / sensorplan time: {t['pymoo'] / t['sensorplan']:.0f}x faster  (target >= 20x)")
    print(f"sensorplan HV - pymoo median HV: {hv['sensorplan'] - hv['pymoo']:+.5f}  (target >= -0.001)")


if __name__ == "__main__":
    main()
