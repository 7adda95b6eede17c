"""Hostile numbers through every public entry point: each call ends in a Python exception or a result,
never a crash of the interpreter or a hang.

The walk takes every callable of ``sensorplan.__all__`` (functions, classes' constructors and their
static and class methods, and the ``problems`` and ``sweep`` modules' ``__all__``), so a new public
function is walked without a change here. Each is called with hostile values (NaN, inf, huge and
negative numbers and sizes, wrong dtypes and shapes, non-contiguous, read-only and zero-length
arrays, None, strings) put in place of each argument of a valid call where one is known (VALID),
and in every position of calls of 0 to 4 arguments. The calls run in a worker process that reports
each case before making it, so a segfault or an abort is a failure naming the call instead of the
end of pytest; a call over TIMEOUT seconds is a hang.
"""

from __future__ import annotations

import inspect
import json
import os
import select
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest

import sensorplan as sp

TIMEOUT = 60.0  # seconds for one call (hangs only: every call here takes milliseconds)
WORK_SIZES = {"generations", "max_iterations", "restarts", "tries", "samples", "count"}
#: Entry points whose call with no argument (or None first) does long work as documented: plan() plans
#: the paper's whole experiment. Their generic calls of 0 arguments or None first are left out.
LONG_DEFAULTS = {"plan"}


def _readonly(a: np.ndarray) -> np.ndarray:
    a = a.copy()
    a.flags.writeable = False
    return a


def hostile_values(name: str = "") -> list[tuple[str, Any]]:
    """Values in place of one argument. Work sizes (generations...) get no huge values: a huge
    number of generations is a long run, as asked, not a bug."""
    nan3 = np.full(3, np.nan)
    vals: list[tuple[str, Any]] = [
        ("nan", float("nan")),
        ("inf", float("inf")),
        ("-inf", float("-inf")),
        ("-1", -1),
        ("0", 0),
        ("-1.5", -1.5),
        ("None", None),
        ("str", "x"),
        ("bool", True),
        ("empty list", []),
        ("nested list", [[1, 2], [3]]),
        ("dict", {"a": 1}),
        ("array nan(3)", nan3),
        ("array inf(4,4)", np.full((4, 4), np.inf)),
        ("array (0,)", np.zeros(0)),
        ("array (0,3)", np.zeros((0, 3))),
        ("array (3,0)", np.zeros((3, 0))),
        ("array int8 (4,4)", np.eye(4, dtype=np.int8)),
        ("array complex (3,)", np.zeros(3, dtype=complex)),
        ("array object (3,)", np.array([1, "a", None], dtype=object)),
        ("array str (3,)", np.array(["a", "b", "c"])),
        ("array bool (4,4)", np.eye(4, dtype=bool)),
        ("non-contiguous (4,4)", np.eye(8)[::2, ::2]),
        ("transposed (3,5)", np.arange(15.0).reshape(5, 3).T),
        ("read-only (4,4)", _readonly(np.eye(4))),
        ("read-only (6,)", _readonly(np.zeros(6))),
        ("array (2,2,2,2)", np.zeros((2, 2, 2, 2))),
        ("scalar array", np.float64(1.0)),
        ("0-d array", np.array(2.0)),
    ]
    if name not in WORK_SIZES:
        vals += [
            ("1e308", 1e308),
            ("-1e308", -1e308),
            ("2**62", 2**62),
            ("-2**62", -(2**62)),
            ("10**30", 10**30),
            ("2**31", 2**31),
        ]
    return vals


K = np.array([[800.0, 0.0, 320.0], [0.0, 800.0, 240.0], [0.0, 0.0, 1.0]])


def _camera(x: float) -> sp.Camera:
    pose = sp.look_at_pose(x, 20.0, np.zeros(3), 1.0)
    return sp.Camera(K, pose, 640, 480)


def valid_calls() -> dict[str, tuple[tuple[Any, ...], dict[str, Any]]]:
    """A valid call of each entry point where one is known (positional args, keyword args)."""
    mesh, features = sp.bundled_object()
    robot = sp.Robot.bundled("puma560")
    q = (robot.lower + robot.upper) / 2
    F = np.array([[0.0, 1.0], [1.0, 0.0], [0.5, 0.5]])
    return {
        "Box": ((np.zeros(3), np.ones(3)), {}),
        "Camera": ((K, np.eye(4), 640, 480), {}),
        "Intrinsics": ((800.0, 800.0, 320.0, 240.0), {}),
        "NoiseModel": ((79.74, 1.31e-3, 8e-3), {}),
        "Scene": ((mesh, features, sp.Environment(), 80.0, 0.0), {}),
        "Environment": ((0.0,), {}),
        "Mesh": ((np.asarray(mesh.vertices), np.asarray(mesh.faces)), {}),
        "Mesh.load": ((str(sp.scene.OBJECTS_DIR / "bracket.obj"),), {}),
        "Features": ((np.asarray(features.points), np.asarray(features.normals)), {}),
        "Robot.bundled": (("puma560",), {}),
        "Robot.from_dh": (([0.3, 0.3], [0.0, 0.0], [0.0, 0.0]), {}),
        "Robot.from_urdf": ((str(robot.urdf_path),), {}),
        "image_noise": ((30.0,), {}),
        "incidence_angle": ((np.array([0.0, 0.0, 1.0]), np.zeros(3), np.array([0.0, 0.0, 1.0])), {}),
        "look_at_pose": ((30.0, 20.0, np.zeros(3), 1.0), {}),
        "viewing_sphere_point": ((30.0, 20.0, np.zeros(3), 1.0), {}),
        "point_covariance": (([_camera(0.0), _camera(40.0)], np.zeros(3), np.array([1.0, 0.0, 0.0])), {}),
        "triangulate": (([_camera(0.0), _camera(40.0)], np.array([[320.0, 240.0], [320.0, 240.0]])), {}),
        "crowding_distance": ((F,), {}),
        "non_dominated_sort": ((F,), {}),
        "hypervolume": ((F, np.array([2.0, 2.0])), {}),
        "motion_cost": ((robot, np.stack([q, q + 0.1])), {}),
        "nsga2": ((sp.problems.zdt1(n_var=4),), {"pop_size": 8, "generations": 2}),
        "bundled_object": (("bracket",), {}),
        "plan": ((sp.Scenario.from_dict({"name": "t", "nsga2": {"population": 4, "generations": 1}}),), {"seed": 1}),
        "problems.zdt1": ((), {"n_var": 4}),
        "problems.dtlz2": ((), {"n_var": 5, "n_obj": 3}),
    }


def entry_points() -> dict[str, Any]:
    """Every public callable: functions and classes of ``__all__`` (modules' own ``__all__``
    included), with the static and class methods of each class."""
    out: dict[str, Any] = {}

    def add(prefix: str, obj: Any) -> None:
        if inspect.ismodule(obj):
            for n in getattr(obj, "__all__", []):
                add(f"{prefix}.{n}", getattr(obj, n))
            return
        if not callable(obj) or (inspect.isclass(obj) and issubclass(obj, BaseException)):
            return
        out[prefix] = obj
        if inspect.isclass(obj):
            for n, attr in vars(obj).items():
                if n.startswith("_"):
                    continue
                if isinstance(attr, staticmethod | classmethod) or type(attr).__name__ == "builtin_function_or_method":
                    out[f"{prefix}.{n}"] = getattr(obj, n)

    for name in sp.__all__:
        add(name, getattr(sp, name))
    return out


def cases() -> list[tuple[str, str, tuple[Any, ...], dict[str, Any]]]:
    """(entry point, what is hostile, args, kwargs) for every call of the walk."""
    valid = valid_calls()
    out = []
    for name in entry_points():
        if name in valid:
            args, kwargs = valid[name]
            out.append((name, "valid call", args, kwargs))
            for i in range(len(args)):
                for label, v in hostile_values():
                    out.append((name, f"arg {i} = {label}", (*args[:i], v, *args[i + 1 :]), kwargs))
            for k in kwargs:
                for label, v in hostile_values(k):
                    out.append((name, f"{k} = {label}", args, {**kwargs, k: v}))
        for n in range(5):
            for label, v in hostile_values():
                if name in LONG_DEFAULTS and (n == 0 or v is None):
                    continue
                out.append((name, f"{n} args, all {label}", (v,) * n, {}))
    return out


def _worker(start: int) -> None:
    """Run the cases from ``start`` on, one "start i" line before each and "done i outcome" after."""
    functions = entry_points()
    for i, (name, _, args, kwargs) in enumerate(cases()):
        if i < start:
            continue
        sys.stdout.write(f"start {i}\n")
        sys.stdout.flush()
        try:
            functions[name](*args, **kwargs)
            outcome = "ok"
        except Exception as e:
            outcome = type(e).__name__
        sys.stdout.write(f"done {i} {outcome}\n")
        sys.stdout.flush()


def test_every_entry_point_is_walked() -> None:
    names = set(entry_points())
    # The walk sees the API a user sees: classes, their loaders, functions, the problems.
    for expected in (
        "Mesh",
        "Mesh.load",
        "Robot.from_urdf",
        "Robot.bundled",
        "Camera",
        "nsga2",
        "plan",
        "problems.zdt1",
    ):
        assert expected in names, expected
    assert set(valid_calls()) <= names, set(valid_calls()) - names


def test_hostile_values_end_in_an_exception_or_a_result(tmp_path: Path) -> None:
    all_cases = cases()
    total = len(all_cases)
    assert total > 3000
    outcomes: dict[str, int] = {}
    crashes: list[str] = []
    start = 0
    env = {**os.environ, "PYTHONPATH": os.pathsep.join(sys.path)}
    hangs: list[str] = []
    while start < total:
        proc = subprocess.Popen(
            [sys.executable, __file__, str(start)],
            stdout=subprocess.PIPE,
            stderr=subprocess.DEVNULL,
            env=env,
            cwd=tmp_path,  # calls given a path such as "x" write there, not into the caller's directory
        )
        assert proc.stdout is not None
        current, buf = None, b""
        while True:
            ready, _, _ = select.select([proc.stdout], [], [], TIMEOUT)
            if not ready:  # no word for TIMEOUT seconds: the current call hangs
                proc.kill()
                name, what, _, _ = all_cases[current if current is not None else start]
                hangs.append(f"{name}({what})")
                break
            chunk = os.read(proc.stdout.fileno(), 65536)
            if not chunk:
                break
            *lines, buf = (buf + chunk).split(b"\n")
            for line in lines:
                word, index, *rest = line.decode().split()
                if word == "start":
                    current = int(index)
                else:
                    current = None
                    outcomes[rest[0]] = outcomes.get(rest[0], 0) + 1
        rc = proc.wait()
        proc.stdout.close()
        if current is not None:
            name, what, _, _ = all_cases[current]
            if rc != -9:
                crashes.append(f"{name}({what}): exit status {rc}")
            start = current + 1
        elif rc != 0:
            pytest.fail(f"the worker failed outside a case: status {rc}")
        else:
            start = total
    assert hangs == [], f"{len(hangs)} calls hang: {hangs[:10]}"
    (tmp_path / "outcomes.json").write_text(json.dumps(outcomes))
    assert crashes == [], f"{len(crashes)} calls crashed the interpreter: {crashes[:10]}"
    assert sum(outcomes.values()) == total
    assert outcomes.get("ok", 0) > 0, outcomes
    assert outcomes.get("ValueError", 0) > 0, outcomes
    print(f"{total} hostile calls over {len(entry_points())} entry points: {outcomes}")


if __name__ == "__main__":
    _worker(int(sys.argv[1]))
