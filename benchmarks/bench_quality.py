"""Front quality per second: how close a run at a scenario's own budget comes to the best front known.

For each scenario (the paper's experiment; the UR5; six cameras with a pole between the robot and the
object) a reference front is the non-dominated union of long runs (population 200, 1000
generations, four seeds: three with write-back and survey seeds, one with neither: REFERENCE_RUNS), stored in
benchmarks/reference/<scenario>.csv with the key of the scenario it belongs to (the SHA-256 of the
resolved problem: robot, camera, object, cell, sphere, network, objectives, the self- and
path-collision settings, files by their contents, the IK the robot uses and the evaluation's
version; not the search settings, see SEARCH_ONLY): a reference whose key differs from the
scenario's is stale and is remade, as with --remake.

Then seeds 1-10 at the scenario's own budget, with sensorplan and with pymoo's NSGA-II driving the
same C++ evaluation (the baseline a user would otherwise reach for), each reporting per seed:
- the hypervolume ratio to the reference: the hypervolume in (log10 f1, f2), both scaled to [0, 1] by
  the reference front's range, reference point (1.1, 1.1), divided by the reference's own;
- the gaps of the two extremes: the run's best f1 over the reference's best f1, and the same for f2
  (1.0 = the reference's extreme reached);
- (in --json only) the accuracy the least motion comes with: the f1 of the run's least-f2 plan over
  that of the reference's;
- the least motion at a usable accuracy: the run's least f2 among its plans with f1 <= USABLE_F1 over
  the reference's (the front is asymptotic in f2, as the paper says: its best-f2 end creeps on toward
  f2 = 0 the longer a search runs, through plans whose f1 is metres squared, so the plain best-f2 gap
  measures how long the reference ran as much as the run);
- the wall time (building the problem and the pre-flight survey included).
The table gives the median, the worst and the spread (max - min) over the seeds.

    .venv/bin/python benchmarks/bench_quality.py [--scenarios paper,ur5,obstacle] [--seeds 10] [--first-seed 1]
                                                  [--remake] [--references-only] [--no-pymoo] [--jobs J]
                                                  [--set SECTION.KEY=VALUE ...] [--json OUT.json]

--set changes the measured runs only (the references are the problem's, whatever the search), e.g.
--set constraints.repair='"survey"' or --set nsga2.time_limit=1.0 --set nsga2.generations=10000.
"""

from __future__ import annotations

import argparse
import concurrent.futures
import csv
import hashlib
import json
import math
import os
import platform
import statistics
import time
import tomllib
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
from numpy.typing import NDArray

import sensorplan as sp
from sensorplan.kinematics import data_path
from sensorplan.planner import build_problem, check_reachable, robot_of
from sensorplan.scenario import is_file_path

REFERENCE_DIR = Path(__file__).resolve().parent / "reference"
#: The strongest settings measured (docs/benchmarks.md#front-quality), the defaults since: Lamarckian
#: write-back and a fifth of the initial population seeded from the survey.
STRONG: dict[str, dict[str, Any]] = {"constraints": {"write_back": True}, "nsga2": {"survey_seeds": "auto"}}
#: The paper's search (no write-back, a random initial population): another search, for diversity.
PAPER_SEARCH: dict[str, dict[str, Any]] = {"constraints": {"write_back": False}, "nsga2": {"survey_seeds": 0}}
#: The long runs whose non-dominated union is a reference front: (seed, settings laid over the scenario).
REFERENCE_RUNS: dict[str, Any] = {
    "population": 200,
    "generations": 1000,
    "runs": ((101, STRONG), (102, STRONG), (103, STRONG), (104, PAPER_SEARCH)),
}


UR5_HOME = [0.0, -math.pi / 2, math.pi / 2, -math.pi / 2, -math.pi / 2, 0.0]


def scenarios() -> dict[str, sp.Scenario]:
    paper = sp.Scenario.default()
    pole = {"center": [0.3, 0.25, 0.6], "size": [0.04, 0.04, 0.5], "rpy": [0.0, 0.0, 0.0]}
    return {
        "paper": paper,
        # The PUMA's home folds a UR5 into its own base (self-collision): the UR's upright pose instead.
        "ur5": _override(paper, "ur5", robot={"model": "ur5", "home": UR5_HOME}),
        "obstacle": _override(paper, "obstacle", network={"cameras": 6}, environment={"obstacles": [pole]}),
    }


def _override(scn: sp.Scenario, name: str, **sections: dict[str, Any]) -> sp.Scenario:
    d = scn.to_dict()
    d["name"] = name
    for section, values in sections.items():
        d[section].update(values)
    return sp.Scenario.from_dict(d, source=f"<bench_quality {name}>")


#: Keys that only change how the search goes, not the problem: the reference front is the best known
#: front of the problem, so changing them must not make it stale. A section mapped to None is left
#: out whole; one mapped to a set loses those keys only. Everything else (robot, camera, object, cell,
#: sphere, network, objectives, the self-collision and path-collision settings of [constraints], and
#: any key added later) is part of the key: a key not listed here errs on the side of remaking. The
#: repair keys are search only: a repair maps an invalid viewpoint to a valid one and leaves valid
#: ones alone, so every repair scheme (and repair_tries, repair_refinements, write_back, the
#: constraint handling and its penalty) can reach the same plans of valid viewpoints, and the
#: reported front is the feasible one whatever the handling.
SEARCH_ONLY: dict[str, set[str] | None] = {
    "name": None,
    "nsga2": None,
    "constraints": {"handling", "penalty", "repair_tries", "repair", "repair_refinements", "write_back"},
}

#: The version of the evaluation's semantics: raise it when the C++ evaluation changes which plans
#: are feasible or what they score for the same scenario (then every reference is stale). 2: data
#: sufficiency counts coincident cameras once. 3: the off-axis roll search ends nearer the roll
#: closest to the seed, which lowers f2.
EVALUATION = 3


def _file_digest(path: Path) -> str:
    return hashlib.sha256(path.read_bytes()).hexdigest()


def scenario_key(scn: sp.Scenario) -> str:
    """What defines the problem and so its best front. Files enter by their contents (the bundled robot
    and object included), not by their paths, so the key is the same on every machine and changes
    when a robot description or a mesh changes; the seed enters only when it samples the features."""
    d = scn.to_dict()
    for section, keys in SEARCH_ONLY.items():
        if keys is None:
            d.pop(section, None)
        else:
            for k in keys:
                d.get(section, {}).pop(k, None)
    d["evaluation"] = EVALUATION
    # The IK a chain uses decides which viewpoints are reachable and in which configuration.
    d["ik_solver"] = getattr(robot_of(scn), "ik_solver", "numeric")
    robot_file = Path(scn.robot.urdf) if scn.robot.urdf else data_path("robots", f"{scn.robot.model}.urdf")
    d["robot"]["urdf"] = _file_digest(robot_file)
    obj = scn.object
    if is_file_path(obj.mesh):
        d["object"]["mesh"] = _file_digest(Path(obj.mesh))
    else:
        d["object"]["mesh"] = _file_digest(data_path("objects", f"{obj.mesh}.obj"))
        if not obj.features:
            d["object"]["features"] = _file_digest(data_path("objects", f"{obj.mesh}_features.csv"))
    if obj.features:
        d["object"]["features"] = _file_digest(Path(obj.features))
    if scn.robot.srdf:
        d["robot"]["srdf"] = _file_digest(Path(scn.robot.srdf))
    if obj.sample_features > 0:
        d["object"]["sample_seed"] = scn.nsga2.seed
    return hashlib.sha256(json.dumps(d, sort_keys=True).encode()).hexdigest()


def non_dominated(F: NDArray[np.float64]) -> NDArray[np.float64]:
    F = np.unique(np.asarray(F, dtype=float).reshape(-1, 2), axis=0)
    if len(F) == 0:
        return F
    return F[sp.non_dominated_sort(F) == 0]


def read_reference(path: Path, key: str) -> NDArray[np.float64] | None:
    if not path.exists():
        return None
    with path.open() as f:
        first = f.readline().strip()
        if first != f"# key: {key}":
            return None
        rows = [[float(r["f1_m2"]), float(r["f2"])] for r in csv.DictReader(f)]
    return np.array(rows).reshape(-1, 2)


def _reference_run(scn: sp.Scenario, seed: int, settings: dict[str, Any], threads: int) -> NDArray[np.float64]:
    t = time.perf_counter()
    result = sp.plan(
        scn.with_overrides(**settings) if settings else scn,
        seed=seed,
        population=REFERENCE_RUNS["population"],
        generations=REFERENCE_RUNS["generations"],
        threads=threads,
    )
    print(
        f"  reference {scn.name} seed {seed} ({settings}): {len(result)} plans, {time.perf_counter() - t:.1f} s",
        flush=True,
    )
    return np.asarray(result.F)


def make_reference(name: str, scn: sp.Scenario, key: str, path: Path, jobs: int = 1) -> NDArray[np.float64]:
    """The reference front of a scenario, written to ``path``; ``jobs`` > 1 runs the long runs in that
    many processes of one thread each (the fronts are the same for any thread count)."""
    runs = REFERENCE_RUNS["runs"]
    if jobs > 1:
        with concurrent.futures.ProcessPoolExecutor(min(jobs, len(runs))) as pool:
            fronts = list(
                pool.map(_reference_run, *zip(*[(scn, seed, settings, 1) for seed, settings in runs], strict=True))
            )
    else:
        fronts = [_reference_run(scn, seed, settings, 0) for seed, settings in runs]
    front = non_dominated(np.vstack(fronts))
    front = front[np.argsort(front[:, 0], kind="stable")]
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_suffix(".csv.tmp")
    with tmp.open("w", newline="") as f:
        f.write(f"# key: {key}\n")
        w = csv.writer(f)
        w.writerow(["f1_m2", "f2"])
        w.writerows([[repr(float(a)), repr(float(b))] for a, b in front])
    tmp.replace(path)
    return front


#: m^2: the f1 of a usable reconstruction for the least-motion comparison: a 1 cm standard deviation
#: of the worst feature (the bracket is about 10 cm across).
USABLE_F1 = 1e-4


def least_motion(F: NDArray[np.float64], f1_max: float) -> float:
    """The least f2 among the plans of F with f1 <= f1_max (inf if none)."""
    usable = F[F[:, 0] <= f1_max, 1]
    return float(usable.min()) if len(usable) else float("inf")


class Quality:
    """The hypervolume space of one scenario, fixed by its reference front."""

    def __init__(self, reference: NDArray[np.float64]) -> None:
        self.reference = reference
        T = self._space(reference)
        self.lo, self.hi = T.min(axis=0), T.max(axis=0)
        self.reference_hv = self.hypervolume(reference)

    @staticmethod
    def _space(F: NDArray[np.float64]) -> NDArray[np.float64]:
        return np.column_stack([np.log10(F[:, 0]), F[:, 1]])

    def hypervolume(self, F: NDArray[np.float64]) -> float:
        if len(F) == 0:
            return 0.0
        G = (self._space(F) - self.lo) / np.where(self.hi > self.lo, self.hi - self.lo, 1.0)
        G = G[np.all(G < 1.1, axis=1)]
        return sp.hypervolume(G, [1.1, 1.1]) if len(G) else 0.0

    def measure(self, F: NDArray[np.float64], wall: float) -> dict[str, float]:
        if len(F) == 0:
            return {
                "hv_ratio": 0.0,
                "f1_gap": float("inf"),
                "f2_gap": float("inf"),
                "f2_usable_gap": float("inf"),
                "f1_at_best_f2_gap": float("inf"),
                "wall": wall,
                "plans": 0,
            }
        return {
            "hv_ratio": self.hypervolume(F) / self.reference_hv,
            "f1_gap": float(F[:, 0].min() / self.reference[:, 0].min()),
            "f2_gap": float(F[:, 1].min() / self.reference[:, 1].min()),
            "f2_usable_gap": least_motion(F, USABLE_F1) / least_motion(self.reference, USABLE_F1),
            "f1_at_best_f2_gap": float(F[np.argmin(F[:, 1]), 0] / self.reference[np.argmin(self.reference[:, 1]), 0]),
            "wall": wall,
            "plans": len(F),
        }


def run_sensorplan(scn: sp.Scenario, seed: int) -> tuple[NDArray[np.float64], float]:
    t = time.perf_counter()
    result = sp.plan(scn, seed=seed)
    wall = time.perf_counter() - t
    GENERATIONS_RUN.append(int(result.statistics["generations"]))
    return result.F, wall


#: The generations each sensorplan run ran (a time limit may stop it early), in run order.
GENERATIONS_RUN: list[int] = []


def with_settings(scn: sp.Scenario, settings: list[str]) -> sp.Scenario:
    """The scenario with ``section.key=value`` settings (values in TOML syntax) laid over it."""
    sections: dict[str, dict[str, Any]] = {}
    for item in settings:
        where, _, value = item.partition("=")
        section, _, key = where.partition(".")
        if not (section and key and value):
            raise SystemExit(f"--set {item!r}: expected section.key=value")
        sections.setdefault(section, {})[key] = tomllib.loads(f"v = {value}")["v"]
    return scn.with_overrides(**sections) if sections else scn


def pymoo_minimize(scn: sp.Scenario, seed: int) -> tuple[Any, float]:
    """pymoo's NSGA-II with the paper's operators on the C++ evaluation, with the same constraint
    (the total missing views): pymoo's result and the wall time (building and the pre-flight survey
    included, as sp.plan counts them). bench_planner.py uses it too."""
    from pymoo.algorithms.moo.nsga2 import NSGA2
    from pymoo.core.problem import Problem
    from pymoo.operators.crossover.sbx import SBX
    from pymoo.operators.mutation.pm import PM
    from pymoo.optimize import minimize

    g = scn.nsga2
    t = time.perf_counter()
    planning, ctx = build_problem(scn)
    check_reachable(planning, ctx)

    class Planning(Problem):  # type: ignore[misc]
        def __init__(self) -> None:
            super().__init__(
                n_var=planning.n_var,
                n_obj=2,
                n_ieq_constr=1,
                xl=np.asarray(planning.lower),
                xu=np.asarray(planning.upper),
            )

        def _evaluate(self, X: Any, out: dict[str, Any], *args: Any, **kwargs: Any) -> None:
            F, V = planning.evaluate(np.ascontiguousarray(X), threads=0)
            out["F"], out["G"] = F, V[:, None]

    algorithm = NSGA2(
        pop_size=g.population,
        crossover=SBX(prob=g.crossover_prob, eta=g.crossover_eta),
        mutation=PM(prob=1.0, prob_var=g.mutation_prob, eta=g.mutation_eta),
    )
    # pymoo counts the initial population as generation 1.
    result = minimize(Planning(), algorithm, ("n_gen", g.generations + 1), seed=seed, verbose=False)
    return result, time.perf_counter() - t


def run_pymoo(scn: sp.Scenario, seed: int) -> tuple[NDArray[np.float64], float]:
    """The feasible front of pymoo's final population (as sp.plan reports its own)."""
    result, wall = pymoo_minimize(scn, seed)
    pop = result.algorithm.pop
    F, G = pop.get("F"), pop.get("G")
    feasible = np.asarray(G).reshape(-1) <= 0
    return non_dominated(np.asarray(F)[feasible]), wall


def summarise(rows: list[dict[str, float]]) -> dict[str, dict[str, float]]:
    out: dict[str, dict[str, float]] = {}
    for metric, worst in (("hv_ratio", min), ("f1_gap", max), ("f2_gap", max), ("f2_usable_gap", max), ("wall", max)):
        values = [r[metric] for r in rows]
        out[metric] = {"median": statistics.median(values), "worst": worst(values), "spread": max(values) - min(values)}
    return out


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--scenarios", default="paper,ur5,obstacle")
    parser.add_argument("--seeds", type=int, default=10)
    parser.add_argument("--first-seed", type=int, default=1, help="seeds first-seed .. first-seed + seeds - 1")
    parser.add_argument("--remake", action="store_true", help="remake the reference fronts")
    parser.add_argument(
        "--references-only", action="store_true", help="make missing or stale references, run nothing else"
    )
    parser.add_argument("--no-pymoo", action="store_true")
    parser.add_argument("--jobs", type=int, default=1, help="processes for the reference runs (one thread each)")
    parser.add_argument("--json", type=Path, help="also write every per-seed figure here")
    parser.add_argument(
        "--set",
        action="append",
        default=[],
        metavar="SECTION.KEY=VALUE",
        help="a scenario setting for the measured runs (not the references), e.g. constraints.repair='\"survey\"' "
        "or nsga2.time_limit=1.0; repeatable",
    )
    args = parser.parse_args()

    available = scenarios()
    names = args.scenarios.split(",")
    unknown = sorted(set(names) - set(available))
    if unknown:
        parser.error(f"unknown scenario(s) {unknown}; known: {sorted(available)}")
    planners: dict[str, Callable[[sp.Scenario, int], tuple[NDArray[np.float64], float]]] = {
        "sensorplan": run_sensorplan
    }
    if not args.no_pymoo:
        planners["pymoo NSGA-II"] = run_pymoo

    report: dict[str, Any] = {
        "machine": platform.processor() or platform.machine(),
        "cpus": os.cpu_count(),
        "scenarios": {},
    }
    for name in names:
        scn = available[name]
        key = scenario_key(scn)
        path = REFERENCE_DIR / f"{name}.csv"
        reference = None if args.remake else read_reference(path, key)
        if reference is None:
            print(f"{name}: making the reference front ({path.name} missing, stale or --remake)", flush=True)
            reference = make_reference(name, scn, key, path, jobs=args.jobs)
        if args.references_only:
            continue
        quality = Quality(reference)
        entry: dict[str, Any] = {"key": key, "reference_plans": len(reference), "settings": args.set, "planners": {}}
        measured = with_settings(scn, args.set)
        for label, run in planners.items():
            rows = []
            for seed in range(args.first_seed, args.first_seed + args.seeds):
                GENERATIONS_RUN.clear()
                F, wall = run(measured, seed)
                row = {"seed": seed, **quality.measure(F, wall)}
                if GENERATIONS_RUN:
                    row["generations"] = GENERATIONS_RUN[-1]
                rows.append(row)
            entry["planners"][label] = {"seeds": rows, "summary": summarise(rows)}
        report["scenarios"][name] = entry

    if args.references_only:
        return
    g = with_settings(sp.Scenario.default(), args.set).nsga2
    budget = f"population {g.population}, {g.generations} generations"
    if g.time_limit > 0:
        budget += f" at most, time limit {g.time_limit:g} s"
    seeds = f"{args.first_seed}-{args.first_seed + args.seeds - 1}"
    print()
    print(
        f"Front quality at each scenario's own budget ({budget}), seeds {seeds}, {report['cpus']} threads; "
        f"settings {' '.join(args.set) or 'the defaults'}; load average {os.getloadavg()[0]:.1f}"
    )
    print()
    print(
        "| scenario | planner | HV ratio median | worst | spread | best f1 / ref median | worst "
        f"| best f2 / ref median | worst | f2 at f1 <= {USABLE_F1:g} / ref median | worst | wall [s] median | worst |"
    )
    print("|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
    for name, entry in report["scenarios"].items():
        for label, p in entry["planners"].items():
            s = p["summary"]
            print(
                f"| {name} | {label} | {s['hv_ratio']['median']:.3f} | {s['hv_ratio']['worst']:.3f} "
                f"| {s['hv_ratio']['spread']:.3f} | {s['f1_gap']['median']:.2f} | {s['f1_gap']['worst']:.2f} "
                f"| {s['f2_gap']['median']:.2f} | {s['f2_gap']['worst']:.2f} "
                f"| {s['f2_usable_gap']['median']:.2f} | {s['f2_usable_gap']['worst']:.2f} | {s['wall']['median']:.2f} "
                f"| {s['wall']['worst']:.2f} |"
            )
    for name, entry in report["scenarios"].items():
        ran = [r["generations"] for r in entry["planners"].get("sensorplan", {}).get("seeds", []) if "generations" in r]
        if ran and g.time_limit > 0:
            print(f"{name}: sensorplan ran {min(ran)}-{max(ran)} generations (median {statistics.median(ran):g})")
    if args.json:
        args.json.write_text(json.dumps(report, indent=1))


if __name__ == "__main__":
    main()
