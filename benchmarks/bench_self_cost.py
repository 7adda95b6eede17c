"""What self-collision costs a plan's evaluation (issue #14 §3's target: at most 1.10x without it).

Three steps, each a command, meant to be run under callgrind with the count limited to the
evaluation (the figures of docs/benchmarks.md, "Self-collision's cost"):

    # the genomes a sp.plan(seed=1) of the default scenario evaluates, in order (one thread)
    .venv/bin/python benchmarks/bench_self_cost.py record /tmp/genomes.npz
    # those genomes evaluated again, self-collision on or off (the path check on in both)
    valgrind --tool=callgrind --collect-atstart=no \
        --toggle-collect='sensorplan::PlanningProblem::evaluate_one(*' \
        --toggle-collect='sensorplan::PlanningProblem::evaluate_plan(*' \
        .venv/bin/python benchmarks/bench_self_cost.py replay /tmp/genomes.npz --self on [--no-cache]
    # 400 random plans (uniform genes, seed 3), no cache, evaluate_plan one after another
    ... bench_self_cost.py random 400 --self on
    # a whole sp.plan(seed=1) (one thread), counted from the start: valgrind --tool=callgrind
    .venv/bin/python benchmarks/bench_self_cost.py plan --self on

`replay` evaluates the recorded batches as the run did (`PlanningProblem.evaluate`, its caches
filling as in the run); with `--no-cache` each genome alone by `evaluate_plan` on a problem
without the caches. Each prints the violation sum, the same whether callgrind runs it or not.
"""

from __future__ import annotations

import argparse
from typing import Any

import numpy as np

import sensorplan as sp
from sensorplan import _core
from sensorplan.evolution import Problem, nsga2
from sensorplan.planner import build_problem, check_reachable


def _problem(self_check: bool, cache: bool = True) -> Any:
    scn = sp.Scenario.default().with_overrides(constraints={"self_collision": self_check})
    problem, ctx = build_problem(scn)
    if not cache:
        s = ctx.settings
        s.cache_entries = 0
        problem = _core.PlanningProblem(ctx.robot.native, ctx.scene, s)
    return problem


def record(path: str) -> None:
    """Runs sp.plan(seed=1)'s search (one thread) through a Python problem that forwards each batch
    to the planning problem and keeps it; checks the search's result is the native run's."""
    scn = sp.Scenario.default()
    g = scn.nsga2
    problem, ctx = build_problem(scn)
    check_reachable(problem, ctx, threads=1)
    initial = problem.survey_seeds(g.survey_seed_count, g.seed, ladder=g.survey_ladder) if g.survey_seed_count else None
    batches: list[np.ndarray] = []

    def evaluate(X: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        batches.append(np.array(X, dtype=float))
        F, v = problem.evaluate(X, 1)
        return np.asarray(F), np.asarray(v)

    wrapped = Problem(evaluate, problem.lower, problem.upper, problem.n_obj, problem.periodic)
    settings: dict[str, Any] = {
        "pop_size": g.population,
        "generations": g.generations,
        "seed": g.seed,
        "crossover_prob": g.crossover_prob,
        "crossover_eta": g.crossover_eta,
        "mutation_prob": g.mutation_prob,
        "mutation_eta": g.mutation_eta,
        "initial": initial,
        "eliminate_duplicates": g.eliminate_duplicates,
    }
    run = nsga2(wrapped, threads=1, **settings)
    native_problem, _ = build_problem(scn)
    check_reachable(native_problem, ctx, threads=1)
    native = nsga2(native_problem, threads=1, **settings)
    same = np.array_equal(run.X, native.X) and np.array_equal(run.F, native.F)
    sizes = np.array([len(b) for b in batches])
    np.savez_compressed(path, sizes=sizes, X=np.concatenate(batches))
    print(f"{len(batches)} batches, {sizes.sum()} genomes; the same final population as the native run: {same}")


def replay(path: str, self_check: bool, cache: bool) -> None:
    data = np.load(path)
    X, sizes = data["X"], data["sizes"]
    problem = _problem(self_check, cache)
    total = 0.0
    if cache:
        at = 0
        for n in sizes:
            _, v = problem.evaluate(X[at : at + n], 1)
            total += float(np.sum(v))
            at += n
    else:
        for x in X:
            total += float(problem.evaluate_plan(x)["violation"])
    print(f"{len(X)} genomes, self-collision {'on' if self_check else 'off'}, cache {cache}: violations {total:.6g}")


def random_plans(n: int, seed: int, self_check: bool) -> None:
    problem = _problem(self_check, cache=False)
    rng = np.random.default_rng(seed)
    lo, hi = np.asarray(problem.lower), np.asarray(problem.upper)
    X = lo + rng.random((n, len(lo))) * (hi - lo)
    total = sum(float(problem.evaluate_plan(x)["violation"]) for x in X)
    print(f"{n} random plans, self-collision {'on' if self_check else 'off'}: violations {total:.6g}")


def whole_plan(self_check: bool) -> None:
    scn = sp.Scenario.default().with_overrides(constraints={"self_collision": self_check})
    result = sp.plan(scn, seed=1, threads=1)
    print(f"sp.plan(seed=1), self-collision {'on' if self_check else 'off'}: {len(result)} plans in the front")


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    r = sub.add_parser("record")
    r.add_argument("path")
    p = sub.add_parser("replay")
    p.add_argument("path")
    p.add_argument("--self", choices=("on", "off"), required=True)
    p.add_argument("--no-cache", action="store_true")
    q = sub.add_parser("random")
    q.add_argument("n", type=int)
    q.add_argument("--seed", type=int, default=3)
    q.add_argument("--self", choices=("on", "off"), required=True)
    w = sub.add_parser("plan")
    w.add_argument("--self", choices=("on", "off"), required=True)
    args = ap.parse_args()
    if args.cmd == "record":
        record(args.path)
    elif args.cmd == "replay":
        replay(args.path, args.self == "on", not args.no_cache)
    elif args.cmd == "plan":
        whole_plan(args.self == "on")
    else:
        random_plans(args.n, args.seed, args.self == "on")


if __name__ == "__main__":
    main()
