"""Motion between views: how many front plans drive the arm through something between two pictures,
without the path check and with it, for the default scenario and for the cluttered cell of issue #14
(the default cell with a pole 0.04 x 0.04 x 0.5 m centred at (0.3, 0.25, 0.6)); and what the check
costs (wall time of the run, with and without).

A front plan's path is judged by the planner's own path check (PathCollision, 5 mm resolution):
the legs home -> first view and view to view in visiting order, with the object, the environment
and the arm itself. Each scenario is planned with the self-collision and the path checks off (the
planner before issue #14), and with each on. Prints one table.

    .venv/bin/python benchmarks/bench_path_collisions.py
"""

from __future__ import annotations

import time

import sensorplan as sp
from sensorplan.planner import build_problem

POLE = {"center": [0.3, 0.25, 0.6], "size": [0.04, 0.04, 0.5]}


def colliding_front_plans(result: sp.PlanResult, scn: sp.Scenario) -> int:
    """Front plans whose joint path collides, judged with the path check on."""
    checker, _ = build_problem(scn.with_overrides(constraints={"path_collisions": True}))
    return sum(1 for x in result.X if checker.evaluate_plan(x)["colliding_legs"] > 0)


def main() -> None:
    scenarios = {
        "default": sp.Scenario.default(),
        "cluttered (pole)": sp.Scenario.default().with_overrides(environment={"obstacles": [POLE]}),
    }
    print(f"{'scenario':<18} {'self':<4} {'path':<4} {'front':>5} {'colliding':>9} {'seconds':>8}")
    for name, scn in scenarios.items():
        for self_check, path_check in ((False, False), (True, False), (False, True), (True, True)):
            s = scn.with_overrides(constraints={"self_collision": self_check, "path_collisions": path_check})
            started = time.perf_counter()
            result = sp.plan(s)
            seconds = time.perf_counter() - started
            bad = colliding_front_plans(result, s.with_overrides(constraints={"self_collision": True}))
            on = {False: "off", True: "on"}
            print(f"{name:<18} {on[self_check]:<4} {on[path_check]:<4} {len(result):>5} {bad:>9} {seconds:>8.2f}")


if __name__ == "__main__":
    main()
