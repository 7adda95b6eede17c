"""Motion between views: a box placed across the straight joint path between two views of a
feasible plan makes the plan infeasible (a colliding leg, counted in the violation like a lost
viewpoint); without the box the same plan is feasible. The leg's collision is confirmed
independently by walking it at 1e-3 of its length with the viewpoint collision check."""

from __future__ import annotations

import itertools

import numpy as np
import pytest

import sensorplan as sp
from sensorplan.planner import build_problem


def _leg_box(result: sp.PlanResult, plan: int, leg: int) -> tuple[dict[str, list[float]], np.ndarray, np.ndarray]:
    """A 4 cm box at the wrist halfway along leg ``leg`` (view order[leg] -> order[leg + 1])."""
    robot, base = result.context.robot, result.context.base_pose
    order = result.order[plan]
    qa, qb = result.joints[plan, order[leg]], result.joints[plan, order[leg + 1]]
    frames = base @ robot.link_frames((qa + qb) / 2)
    wrist = frames[robot.link_names.index("link_5"), :3, 3]
    return {"center": [float(v) for v in wrist], "size": [0.04, 0.04, 0.04]}, qa, qb


def test_a_box_across_the_path_rejects_the_plan(small_plan: sp.PlanResult) -> None:
    scn = small_plan.scenario
    free, _ = build_problem(scn)
    for plan in range(len(small_plan)):
        for leg in range(scn.network.cameras - 1):
            box, qa, qb = _leg_box(small_plan, plan, leg)
            blocked, ctx = build_problem(scn.with_overrides(environment={"obstacles": [box]}))
            e = blocked.evaluate_plan(small_plan.X[plan])
            same_views = all(
                v["valid"] and np.array_equal(v["joints"], small_plan.joints[plan, i])
                for i, v in enumerate(e["viewpoints"])
            )
            if not same_views or e["violation"] != e["colliding_legs"]:
                continue  # the box spoils a view itself here: try another leg
            # Independently: the leg walked at 1e-3 of its length with the viewpoint check collides.
            check = sp.RobotCollision(ctx.robot, ctx.scene, ctx.base_pose)
            qs = qa + np.linspace(0, 1, 1001)[:, None] * (qb - qa)
            assert np.any(check.in_collision(qs)), "the box is not across the leg"
            assert e["colliding_legs"] >= 1
            assert not e["feasible"]
            assert check.path_collides(qa, qb)
            # Without the box: the same plan is feasible, no leg collides.
            f = free.evaluate_plan(small_plan.X[plan])
            assert f["feasible"]
            assert f["colliding_legs"] == 0
            assert not sp.RobotCollision(ctx.robot, free_scene(scn), ctx.base_pose).path_collides(qa, qb)
            return
    pytest.fail("no leg of the small plan's front could be blocked by a box without spoiling a view")


def free_scene(scn: sp.Scenario) -> sp.Scene:
    _, ctx = build_problem(scn)
    return ctx.scene


def test_front_plans_have_free_paths(small_plan: sp.PlanResult) -> None:
    """Every leg of every front plan (home -> first view, then in visiting order) is free, by the
    checks the scenario asks for."""
    _, ctx = build_problem(small_plan.scenario)
    check = sp.RobotCollision(
        ctx.robot, ctx.scene, ctx.base_pose, self_collision=small_plan.scenario.constraints.self_collision
    )
    home = np.asarray(small_plan.scenario.robot.home, dtype=float)
    for plan in range(len(small_plan)):
        q = [home] + [small_plan.joints[plan, i] for i in small_plan.order[plan]]
        for a, b in itertools.pairwise(q):
            assert not check.path_collides(a, b)


def test_path_check_off_keeps_the_old_evaluation(small_plan: sp.PlanResult) -> None:
    scn = small_plan.scenario
    box, _, _ = _leg_box(small_plan, 0, 0)
    off, _ = build_problem(scn.with_overrides(environment={"obstacles": [box]}, constraints={"path_collisions": False}))
    assert off.evaluate_plan(small_plan.X[0])["colliding_legs"] == 0


def test_shortest_order_avoids_the_colliding_leg(small_plan: sp.PlanResult) -> None:
    scn = small_plan.scenario.with_overrides(objectives={"order": "shortest"})
    free, _ = build_problem(scn)
    for plan in range(len(small_plan)):
        before = free.evaluate_plan(small_plan.X[plan])
        order = before["order"]
        for leg in range(len(order) - 1):
            a, b = order[leg], order[leg + 1]
            qa, qb = small_plan.joints[plan, a], small_plan.joints[plan, b]
            robot, base = small_plan.context.robot, small_plan.context.base_pose
            wrist = (base @ robot.link_frames((qa + qb) / 2))[robot.link_names.index("link_5"), :3, 3]
            box = {"center": [float(v) for v in wrist], "size": [0.04, 0.04, 0.04]}
            blocked, ctx = build_problem(scn.with_overrides(environment={"obstacles": [box]}))
            e = blocked.evaluate_plan(small_plan.X[plan])
            same = all(
                v["valid"] and np.array_equal(v["joints"], w["joints"])
                for v, w in zip(e["viewpoints"], before["viewpoints"], strict=True)
            )
            if not same:
                continue  # the box spoils a view itself
            if not e["feasible"]:
                continue  # every order must take a colliding leg here, or the box spoils the views
            check = sp.RobotCollision(ctx.robot, ctx.scene, ctx.base_pose)
            assert check.path_collides(qa, qb)  # the leg the old order took collides ...
            new = e["order"]
            pairs = {frozenset(p) for p in itertools.pairwise(new)}
            assert frozenset((a, b)) not in pairs  # ... and the new order does not take it
            assert e["colliding_legs"] == 0
            assert e["f2"] >= before["f2"] - 1e-12  # the old order was the shortest
            return
    pytest.fail("no leg of the small front could be avoided by another order")


def test_a_home_in_collision_is_named_when_no_plan_is_feasible() -> None:
    # The PUMA 560's home (elbow at -pi) folds a UR5's forearm into its base: every leg from home
    # collides, so no plan can be feasible, and the error says why instead of only "no plan".
    puma_home = sp.Scenario.default().robot.home
    ur5 = sp.Robot.bundled("ur5")
    x, y, z = ur5.link_frames(puma_home)[ur5.link_names.index("link_4"), :3, 3]
    assert np.hypot(x, y) < 0.075  # the wrist inside the pedestal (ur5.json), by FK alone
    assert z < 0.08
    scn = sp.Scenario.default().with_overrides(robot={"model": "ur5"}, nsga2={"generations": 2, "population": 8})
    with pytest.raises(sp.InfeasibleScenario, match=r"robot\.home collides \(base_link with link link_3\)"):
        sp.plan(scn)
    up = [0.0, -np.pi / 2, np.pi / 2, -np.pi / 2, -np.pi / 2, 0.0]
    assert len(sp.plan(scn.with_overrides(robot={"home": up}, nsga2={"generations": 10, "population": 20})).F) > 0
