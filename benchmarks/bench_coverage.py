"""Issue #18's opening case: the bundled bracket with 200 sampled features in the default cell.

Before #18 the run stopped at the pre-flight survey ("feature 3 ... is seen from no viewpoint of the
sphere (and 74 more)"). With ``[network] unseeable = "drop"`` those features are left out; then the
question is which plans 20 generations find with 4 cameras when every kept feature must be seen
twice (min_coverage = 1, the paper's data sufficiency), when only a fraction must
(min_coverage < 1), and with coverage as a third objective; and with 16 cameras for comparison.

Two samplings, 200 features at least 1.2 cm apart (200 do not fit 2 cm apart, the default spacing,
on the bracket; 1.2 cm gives exactly the issue's message, "feature 3 ... (and 74 more)"): the issue's
(``contact_faces = "keep"``: the bottom resting on the table is sampled too) and the default since
#18 (the faces on the table left out). Counts only (dropped features, front sizes, coverage, evaluations):
they do not depend on the machine's load. Prints one table (Markdown).

    .venv/bin/python benchmarks/bench_coverage.py [--generations 20]
"""

from __future__ import annotations

import argparse
import time

import numpy as np

import sensorplan as sp
from sensorplan.planner import build_problem

SAMPLINGS = {
    "bottom kept (the issue's)": {"sample_features": 200, "feature_spacing": 0.012, "contact_faces": "keep"},
    "bottom left out (default)": {"sample_features": 200, "feature_spacing": 0.012},
}
#: (label, cameras, network overrides, objectives overrides)
CASES = [
    ("min_coverage 1", 4, {}, {}),
    ("min_coverage 0.9", 4, {"min_coverage": 0.9}, {}),
    ("min_coverage 0.8", 4, {"min_coverage": 0.8}, {}),
    ("coverage objective (min 0.5)", 4, {"min_coverage": 0.5}, {"coverage": True}),
    ("coverage objective (min 0.5)", 8, {"min_coverage": 0.5}, {"coverage": True}),
    ("coverage objective (min 0.5)", 12, {"min_coverage": 0.5}, {"coverage": True}),
    ("min_coverage 1", 16, {}, {}),
    ("coverage objective (min 0.5)", 16, {"min_coverage": 0.5}, {"coverage": True}),
]


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--generations", type=int, default=20)
    args = parser.parse_args()
    print(
        "| sampling | kept / dropped | cameras | data sufficiency | plans | coverage of the plans | evaluations | s |"
    )
    print("|---|---|---|---|---|---|---|---|")
    for sampling, obj in SAMPLINGS.items():
        base = sp.Scenario.from_dict({"object": obj, "network": {"unseeable": "drop"}})
        _, ctx = build_problem(base)
        kept, dropped = len(ctx.features), len(ctx.dropped)
        for label, n, network, objectives in CASES:
            scn = base.with_overrides(
                network={"cameras": n, **network}, objectives=objectives, nsga2={"generations": args.generations}
            )
            started = time.perf_counter()
            try:
                r = sp.plan(scn)
                plans, evaluations = len(r), r.statistics["evaluations"]
                cover = f"{100 * r.coverage.min():.1f}-{100 * r.coverage.max():.1f} %"
                full = int(np.sum(r.coverage >= 1.0))
                cover += f" ({full} at 100 %)"
            except sp.InfeasibleScenario:
                plans, evaluations, cover = 0, (args.generations + 1) * base.nsga2.population, "-"
            seconds = time.perf_counter() - started
            print(
                f"| {sampling} | {kept} / {dropped} | {n} | {label} | {plans} | {cover} | {evaluations:,} "
                f"| {seconds:.1f} |",
                flush=True,
            )


if __name__ == "__main__":
    main()
