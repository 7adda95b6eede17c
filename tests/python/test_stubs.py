"""_core.pyi is written by hand: these tests hold it to what the compiled extension exports.

For every class the stub must declare the same own members (methods, static methods, properties,
read-write attributes) and bases; for every function and method the same parameters as pybind11's
signature (the first line of ``__doc__``, or the numbered lines of an overloaded function): names,
order, which are keyword-only, which have defaults, and the default values the stub spells out.
"""

from __future__ import annotations

import ast
import inspect
import re
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import pytest

import sensorplan as sp
from sensorplan import _core

STUB = Path(sp.__file__).parent / "_core.pyi"
# Dunder members the stub need not repeat: object declares them already.
INHERITED_FROM_OBJECT = {"__repr__", "__str__", "__hash__", "__eq__"}
NO_DEFAULT: Any = object()
UNKNOWN_DEFAULT: Any = object()  # a default the stub writes as `...`, or pybind11 as a repr


@dataclass(frozen=True)
class Param:
    name: str | None  # None: positional-only, its name not part of the interface
    keyword_only: bool
    default: Any  # NO_DEFAULT, UNKNOWN_DEFAULT or the repr of a literal value (hashable, and 1.31e-3 == 0.00131)


# -- pybind11's side ---------------------------------------------------------------------------------


def _split_top_level(text: str) -> list[str]:
    parts, depth, quote, start = [], 0, "", 0
    for i, ch in enumerate(text):
        if quote:
            quote = "" if ch == quote and text[i - 1] != "\\" else quote
        elif ch in "'\"":
            quote = ch
        elif ch in "([{<":
            depth += 1
        elif ch in ")]}>":
            depth -= 1
        elif ch == "," and depth == 0:
            parts.append(text[start:i].strip())
            start = i + 1
    tail = text[start:].strip()
    return [*parts, tail] if tail else parts


def _literal(text: str) -> Any:
    try:
        return repr(ast.literal_eval(text))
    except (ValueError, SyntaxError):
        return UNKNOWN_DEFAULT


def _pybind_params(signature: str, name: str, method: bool) -> tuple[Param, ...]:
    head = f"{name}("
    assert signature.startswith(head), signature
    inside, _, _ = signature[len(head) :].rpartition(") -> ")
    params, keyword_only = [], False
    for part in _split_top_level(inside):
        if part == "*":
            keyword_only = True
            continue
        if part == "/":
            continue
        declared, _, default = part.partition(" = ")
        pname = declared.partition(":")[0].strip()
        value = _literal(default) if default else NO_DEFAULT
        params.append(Param(None if re.fullmatch(r"arg\d+", pname) else pname, keyword_only, value))
    if method:
        assert params, signature
        assert params[0].name == "self", signature
        params = params[1:]
    return tuple(params)


def _pybind_signatures(func: Any, name: str, method: bool) -> set[tuple[Param, ...]]:
    lines = (func.__doc__ or "").splitlines()
    assert lines, f"{name}: no signature in __doc__"
    if len(lines) > 1 and lines[1] == "Overloaded function.":
        overloads = [line.split(". ", 1)[1] for line in lines if re.match(rf"\d+\. {re.escape(name)}\(", line)]
        assert len(overloads) >= 2, func.__doc__
        return {_pybind_params(s, name, method) for s in overloads}
    return {_pybind_params(lines[0], name, method)}


def _is_pybind_function(value: Any) -> bool:
    return type(value).__name__ in ("instancemethod", "builtin_function_or_method")


def _runtime_members(cls: type) -> dict[str, str]:
    """Own members of a bound class, by kind: method, staticmethod, property or attribute."""
    members = {}
    for name, value in vars(cls).items():
        if name.startswith("_") and not (name.startswith("__") and name.endswith("__")):
            continue
        if name in INHERITED_FROM_OBJECT:
            continue
        if isinstance(value, staticmethod):
            members[name] = "staticmethod"
        elif isinstance(value, property):
            members[name] = "attribute" if value.fset is not None else "property"
        elif _is_pybind_function(value):
            members[name] = "method"
    return members


# -- the stub's side ---------------------------------------------------------------------------------


def _stub_default(node: ast.expr | None) -> Any:
    if node is None:
        return NO_DEFAULT
    if isinstance(node, ast.Constant) and node.value is Ellipsis:
        return UNKNOWN_DEFAULT
    return repr(ast.literal_eval(node))


def _stub_params(fn: ast.FunctionDef, method: bool) -> tuple[Param, ...]:
    a = fn.args
    assert a.vararg is None, f"{fn.name}: *args in the stub"
    assert a.kwarg is None, f"{fn.name}: **kwargs in the stub"
    positional = [*a.posonlyargs, *a.args]
    defaults = [None] * (len(positional) - len(a.defaults)) + list(a.defaults)
    params = [
        Param(None if i < len(a.posonlyargs) else p.arg, False, _stub_default(d))
        for i, (p, d) in enumerate(zip(positional, defaults, strict=True))
    ]
    params += [Param(p.arg, True, _stub_default(d)) for p, d in zip(a.kwonlyargs, a.kw_defaults, strict=True)]
    if method:
        assert positional, f"{fn.name}: no self"
        assert positional[0].arg == "self", f"{fn.name}: no self"
        params = params[1:]
    return tuple(params)


def _decorators(fn: ast.FunctionDef) -> set[str]:
    return {d.id if isinstance(d, ast.Name) else ast.unparse(d) for d in fn.decorator_list}


@dataclass
class StubScope:
    """The functions (their overloads) and annotated names declared in a module or class body."""

    functions: dict[str, list[ast.FunctionDef]]
    names: dict[str, ast.AnnAssign]
    classes: dict[str, ast.ClassDef]


def _scope(body: list[ast.stmt]) -> StubScope:
    scope = StubScope({}, {}, {})
    for node in body:
        if isinstance(node, ast.FunctionDef):
            scope.functions.setdefault(node.name, []).append(node)
        elif isinstance(node, ast.AnnAssign):
            assert isinstance(node.target, ast.Name)
            scope.names[node.target.id] = node
        elif isinstance(node, ast.ClassDef):
            scope.classes[node.name] = node
    return scope


def _stub_members(scope: StubScope) -> dict[str, str]:
    members = dict.fromkeys(scope.names, "attribute")
    for name, overloads in scope.functions.items():
        kinds = {next((d for d in ("property", "staticmethod") if d in _decorators(fn)), "method") for fn in overloads}
        assert len(kinds) == 1, f"{name}: overloads of different kinds"
        members[name] = kinds.pop()
    return {n: k for n, k in members.items() if n not in INHERITED_FROM_OBJECT}


def _stub_signatures(overloads: list[ast.FunctionDef], method: bool) -> set[tuple[Param, ...]]:
    if len(overloads) > 1:
        assert all("overload" in _decorators(fn) for fn in overloads), f"{overloads[0].name}: redefined"
    return {_stub_params(fn, method) for fn in overloads}


MODULE = _scope(ast.parse(STUB.read_text()).body)
RUNTIME_CLASSES = {n: v for n, v in vars(_core).items() if inspect.isclass(v)}
RUNTIME_FUNCTIONS = {n: v for n, v in vars(_core).items() if _is_pybind_function(v)}


def _check_signatures(qualname: str, runtime: set[tuple[Param, ...]], stub: set[tuple[Param, ...]]) -> None:
    """The stub's overloads are the runtime's; a single runtime signature may be refined by several
    stub overloads that differ only in their types."""

    def shape(params: tuple[Param, ...]) -> tuple[tuple[str | None, bool, bool], ...]:
        return tuple((p.name, p.keyword_only, p.default is not NO_DEFAULT) for p in params)

    assert {shape(s) for s in stub} == {shape(s) for s in runtime}, f"{qualname}: parameters differ"
    runtime_defaults = {(p.name, p.default) for s in runtime for p in s if p.default is not NO_DEFAULT}
    for params in stub:
        for p in params:
            if p.default not in (NO_DEFAULT, UNKNOWN_DEFAULT):
                assert (p.name, p.default) in runtime_defaults, f"{qualname}: default of {p.name} differs"


# -- the tests ---------------------------------------------------------------------------------------


def test_the_stub_declares_exactly_what_the_extension_exports() -> None:
    declared = set(MODULE.functions) | set(MODULE.names) | set(MODULE.classes)
    exported = {name for name in vars(_core) if not name.startswith("__")} | {"__version__"}
    exported.discard("_pybind11_conduit_v1_")
    assert declared == exported


def test_module_attributes_have_their_declared_types() -> None:
    for name, node in MODULE.names.items():
        assert type(getattr(_core, name)).__name__ == ast.unparse(node.annotation), name


@pytest.mark.parametrize("name", sorted(RUNTIME_FUNCTIONS))
def test_function_parameters_match(name: str) -> None:
    func = RUNTIME_FUNCTIONS[name]
    _check_signatures(
        name, _pybind_signatures(func, name, method=False), _stub_signatures(MODULE.functions[name], method=False)
    )


@pytest.mark.parametrize("name", sorted(RUNTIME_CLASSES))
def test_class_members_and_bases_match(name: str) -> None:
    cls = RUNTIME_CLASSES[name]
    node = MODULE.classes[name]
    stub_bases = [ast.unparse(b) for b in node.bases]
    runtime_bases = [b.__name__ for b in cls.__bases__ if b.__module__ == _core.__name__]
    assert stub_bases == runtime_bases, f"{name}: bases differ"
    assert _stub_members(_scope(node.body)) == _runtime_members(cls), f"{name}: members differ"


@pytest.mark.parametrize(
    ("cls", "member"),
    [
        (c, m)
        for c in sorted(RUNTIME_CLASSES)
        for m, kind in sorted(_runtime_members(RUNTIME_CLASSES[c]).items())
        if kind in ("method", "staticmethod")
    ],
)
def test_method_parameters_match(cls: str, member: str) -> None:
    scope = _scope(MODULE.classes[cls].body)
    if member not in scope.functions:
        pytest.fail(f"{cls}.{member} is not in the stub")
    method = _runtime_members(RUNTIME_CLASSES[cls])[member] == "method"
    _check_signatures(
        f"{cls}.{member}",
        _pybind_signatures(getattr(RUNTIME_CLASSES[cls], member), member, method),
        _stub_signatures(scope.functions[member], method),
    )
