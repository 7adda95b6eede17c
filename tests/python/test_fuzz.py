"""Fuzzing the loaders: whatever a user feeds the URDF, mesh and scenario loaders ends in a result or
a Python exception, never a crash of the interpreter.

Hypothesis draws inputs from structure-aware mutations of real files (the bundled URDFs and the
reference mesh) and from arbitrary bytes and values; each test is bounded by a number of examples.
A crash (a segfault or an abort in the C++ core) would take the test process down, which pytest
reports as a failure of the whole run.
"""

from __future__ import annotations

import re
import string

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

import sensorplan as sp
from sensorplan.kinematics import data_path
from sensorplan.scenario import Scenario, ScenarioError

pytestmark = pytest.mark.slow

FUZZ = settings(
    max_examples=300,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.function_scoped_fixture],
)

URDF = data_path("robots", "puma560.urdf").read_text()
OBJ = data_path("objects", "bracket.obj").read_text()

# Tokens a mutation may put in place of a number, a name or an attribute value.
NASTY = [
    "",
    "nan",
    "inf",
    "-inf",
    "1e308",
    "-1e308",
    "0",
    "-0",
    "1e-320",
    "abc",
    "<",
    "&",
    "\x00",
    " ",
    "1 2",
    "999999999999999999999",
    "-1",
    "0 0 0",
    "1 0 0 0 0",
    "package://x.stl",
    "../../etc/passwd",
]


def mutate(text: str, data: st.DataObject, pattern: str) -> str:
    """Replace some matches of `pattern` in `text` by nasty tokens, or cut the text somewhere."""
    spans = [m.span() for m in re.finditer(pattern, text)]
    out = text
    for start, end in sorted(data.draw(st.lists(st.sampled_from(spans), max_size=6, unique=True)), reverse=True):
        out = out[:start] + data.draw(st.sampled_from(NASTY)) + out[end:]
    if data.draw(st.booleans()):
        cut = data.draw(st.integers(0, len(out)))
        out = out[:cut] + data.draw(st.text(string.printable, max_size=20)) + out[cut + data.draw(st.integers(0, 50)) :]
    return out


def load_urdf(text: str) -> None:
    try:
        robot = sp.Robot.from_urdf_string(text)
    except (ValueError, FileNotFoundError):
        return
    # A robot that loads must also evaluate without crashing.
    q = (robot.lower + robot.upper) / 2
    robot.ik(robot.fk(q))


@FUZZ
@given(st.data())
def test_urdf_loader_survives_mutations(data):
    load_urdf(mutate(URDF, data, r'"[^"]*"|<[a-z_]+|</[a-z_]+>'))


@FUZZ
@given(st.binary(max_size=400))
def test_urdf_loader_survives_arbitrary_bytes(blob):
    load_urdf(blob.decode("utf-8", errors="replace"))


MESH_SUFFIXES = [".obj", ".stl", ".ply", ".dae", ".off"]


@FUZZ
@given(data=st.data())
def test_mesh_loader_survives_mutations(tmp_path_factory, data):
    suffix = data.draw(st.sampled_from(MESH_SUFFIXES))
    if data.draw(st.booleans()):
        body = mutate(OBJ[:4000], data, r"-?\d+(\.\d+)?(e-?\d+)?|[vf] ").encode()
    else:
        body = data.draw(st.binary(max_size=600))
    path = tmp_path_factory.mktemp("mesh") / f"fuzz{suffix}"
    path.write_bytes(body)
    try:
        mesh = sp.Mesh.load(path)
    except (ValueError, FileNotFoundError):
        return
    assert mesh.num_triangles > 0


def scalar_values() -> st.SearchStrategy:
    return st.one_of(
        st.none(),
        st.booleans(),
        st.integers(-(10**20), 10**20),
        st.floats(allow_nan=True),
        st.text(max_size=10),
        st.lists(st.floats(allow_nan=True), max_size=4),
    )


def scenario_dicts() -> st.SearchStrategy:
    defaults = Scenario.default().to_dict()
    sections = [k for k, v in defaults.items() if isinstance(v, dict)]

    @st.composite
    def build(draw):
        d: dict = {}
        for section in draw(st.lists(st.sampled_from(sections + ["bogus"]), max_size=4, unique=True)):
            keys = list(defaults.get(section, {"x": 0}).keys()) + ["unknown_key"]
            chosen = draw(st.lists(st.sampled_from(keys), max_size=3, unique=True))
            d[section] = {k: draw(scalar_values()) for k in chosen}
        return d

    return build()


@FUZZ
@given(scenario_dicts())
def test_scenario_loader_accepts_or_names_the_problem(d):
    try:
        Scenario.from_dict(d, source="fuzz.toml")
    except ScenarioError as e:
        assert str(e).startswith("fuzz.toml: ")
    except FileNotFoundError:
        pass


@FUZZ
@given(st.text(max_size=300))
def test_scenario_files_of_any_text(tmp_path_factory, text):
    path = tmp_path_factory.mktemp("scn") / "s.toml"
    path.write_text(text, encoding="utf-8", errors="replace")
    try:
        Scenario.load(path)
    except ScenarioError as e:
        assert str(e).startswith(f"{path}: ")
