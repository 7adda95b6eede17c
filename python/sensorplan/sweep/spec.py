"""The sweep file: a base scenario and the axes to vary, validated and expanded into its runs (the
Cartesian product of the axes, each run a validated scenario with a name and a key)."""

from __future__ import annotations

import hashlib
import itertools
import json
import re
from dataclasses import dataclass, field
from pathlib import Path
from typing import Annotated, Any

from pydantic import BaseModel, ConfigDict, Field, ValidationError, field_validator

from ..kinematics import data_path
from ..scenario import Name, Scenario, ScenarioError, describe_validation_error, overlay, read_toml

__all__ = ["Sweep", "SweepError", "SweepRun", "bundled_sweeps", "scenario_key", "value_text"]


class SweepError(ScenarioError):
    """A sweep that cannot be run: the message names the file, the axis and the reason (or the
    scheduler that cannot be reached)."""


_RANGE = re.compile(r"^\s*(-?\d+)\s*\.\.\s*(-?\d+)\s*$")


class _RunSection(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    threads: Annotated[int, Field(ge=0)] = 1  # 0: all cores for each plan
    figures: bool = True  # each run's figures, as `sensorplan run` draws them (about 2.5 s a run)


class _SweepFile(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True)
    name: Name
    base: str = ""
    axes: dict[str, Any]
    run: _RunSection = Field(default_factory=_RunSection)

    @field_validator("axes")
    @classmethod
    def _axes(cls, axes: dict[str, Any]) -> dict[str, list[Any]]:
        if not axes:
            raise ValueError('name at least one axis, e.g. "network.cameras" = [2, 4, 6]')
        return {key: _axis_values(key, values) for key, values in axes.items()}


def _axis_values(key: str, values: Any) -> list[Any]:
    """An axis's values from a list or an inclusive integer range "a..b"."""
    if isinstance(values, str):
        m = _RANGE.match(values)
        if not m:
            raise ValueError(f"axis {key}: {values!r} is neither a list nor an integer range 'low..high'")
        lo, hi = int(m.group(1)), int(m.group(2))
        if lo > hi:
            raise ValueError(f"axis {key}: empty range {values!r} (low > high)")
        return list(range(lo, hi + 1))
    if isinstance(values, dict):  # TOML read an unquoted network.cameras = [...] as a table
        inner = next(iter(values), "key")
        raise ValueError(f'axis {key}: quote a dotted axis key, e.g. "{key}.{inner}" = [...]')
    if not isinstance(values, list):
        raise ValueError(f"axis {key}: give a list of values or a range 'low..high', got {values!r}")
    if not values:
        raise ValueError(f"axis {key}: no values")
    seen = [json.dumps(v, sort_keys=True, default=str) for v in values]
    dup = next((v for v, s in zip(values, seen, strict=True) if seen.count(s) > 1), None)
    if dup is not None:
        raise ValueError(f"axis {key}: value {dup!r} given twice")
    return list(values)


@dataclass(frozen=True)
class SweepRun:
    """One run of a sweep: its directory name, its axis values, its scenario and its key."""

    name: str
    values: dict[str, Any]
    scenario: Scenario = field(repr=False)
    key: str


def bundled_sweeps() -> list[str]:
    """Names of the sweep files shipped in the package (``data/sweeps``)."""
    return sorted(p.stem for p in data_path("sweeps").glob("*.toml"))


def scenario_key(scenario: Scenario) -> str:
    """A run's identity: the SHA-256 of its resolved scenario (canonical JSON, keys sorted)."""
    text = json.dumps(scenario.to_dict(), sort_keys=True, separators=(",", ":"), ensure_ascii=False)
    return hashlib.sha256(text.encode()).hexdigest()


class Sweep:
    """A validated sweep: the base scenario, the axes and every run (all validated at construction)."""

    def __init__(self, spec: _SweepFile, base: Scenario, source: str, base_dir: Path | None) -> None:
        self.name = spec.name
        self.base = base
        self.axes: dict[str, list[Any]] = dict(spec.axes)
        self.threads = spec.run.threads
        self.figures = spec.run.figures
        self.source = source
        self._runs = self._expand(base_dir)

    @classmethod
    def load(cls, path: str | Path) -> Sweep:
        """Read and validate a sweep file (or a bundled sweep by name, e.g. ``cameras``); every run's
        scenario is validated too."""
        path = Path(path)
        if not path.exists() and path.name == str(path) and not path.suffix and path.name in bundled_sweeps():
            path = data_path("sweeps", f"{path.name}.toml")
        data = read_toml(path, "sweep", SweepError)
        return cls.from_dict(data, source=str(path), base_dir=path.resolve().parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>", base_dir: Path | None = None) -> Sweep:
        unknown = sorted(set(data) - set(_SweepFile.model_fields))
        if unknown:  # before pydantic, which would first say what is missing
            raise SweepError(f"{source}: {unknown[0]}: unknown key (known: {', '.join(_SweepFile.model_fields)})")
        try:
            spec = _SweepFile.model_validate(data)
        except ValidationError as e:
            raise SweepError(describe_validation_error(e, source)) from None
        if spec.base:
            p = Path(spec.base).expanduser()
            base_path = p if p.is_absolute() or base_dir is None else base_dir / p
            try:
                base = Scenario.load(base_path)
            except FileNotFoundError:
                raise FileNotFoundError(f"{source}: base: scenario file not found: {base_path}") from None
        else:
            base = Scenario.default()
        return cls(spec, base, source, base_dir)

    def runs(self) -> list[SweepRun]:
        """Every run, in the order of the Cartesian product (the last axis varying fastest)."""
        return list(self._runs)

    def __len__(self) -> int:
        return len(self._runs)

    def __repr__(self) -> str:
        axes = ", ".join(f"{k} ({len(v)})" for k, v in self.axes.items())
        return f"Sweep({self.name!r}, {len(self)} runs over {axes})"

    def _expand(self, base_dir: Path | None) -> list[SweepRun]:
        base = self.base.model_dump(mode="json")
        for key in self.axes:
            _check_axis_key(base, key, self.source)
        combos = list(itertools.product(*self.axes.values()))
        names = _run_names(list(self.axes), combos)
        runs: list[SweepRun] = []
        keys: dict[str, str] = {}
        for name, combo in zip(names, combos, strict=True):
            values = dict(zip(self.axes, combo, strict=True))
            source = f"{self.source} (run {name})"
            try:
                scn = Scenario.from_dict(overlay(base, _nested(values), source), source=source, base_dir=base_dir)
            except ScenarioError as e:
                raise SweepError(str(e)) from None
            key = scenario_key(scn)
            if key in keys:
                raise SweepError(f"{self.source}: runs {keys[key]} and {name} are the same scenario")
            keys[key] = name
            runs.append(SweepRun(name, values, scn, key))
        return runs


def _check_axis_key(base: dict[str, Any], key: str, source: str) -> None:
    node: Any = base
    parts = key.split(".")
    for depth, part in enumerate(parts):
        if not isinstance(node, dict) or part not in node:
            where = ".".join(parts[:depth]) or "the scenario"
            known = ", ".join(sorted(node)) if isinstance(node, dict) else "none: it is a value"
            raise SweepError(f"{source}: axes: {key!r} is not a scenario key (keys of {where}: {known})")
        node = node[part]


def _nested(values: dict[str, Any]) -> dict[str, Any]:
    """{"network.cameras": 4} -> {"network": {"cameras": 4}}."""
    out: dict[str, Any] = {}
    for key, value in values.items():
        *sections, leaf = key.split(".")
        node = out
        for s in sections:
            node = node.setdefault(s, {})
        node[leaf] = value
    return out


def value_text(value: Any) -> str:
    """An axis value as short, filesystem-safe text (in run names and setting labels)."""
    if isinstance(value, bool):
        return str(value).lower()
    if isinstance(value, list):
        return ",".join(value_text(v) for v in value)
    text = repr(value) if isinstance(value, float) else str(value)
    return re.sub(r"[^A-Za-z0-9.,+-]+", "-", text).strip("-") or "-"


def _run_names(axes: list[str], combos: list[tuple[Any, ...]]) -> list[str]:
    """Readable, filesystem-safe, unique directory names: cameras=4_seed=3. An axis is named by its
    last part unless two axes share it; names that still collide get the value's hash."""
    last = [a.split(".")[-1] for a in axes]
    labels = [lbl if last.count(lbl) == 1 else a.replace(".", "-") for a, lbl in zip(axes, last, strict=True)]
    names = ["_".join(f"{lbl}={value_text(v)}" for lbl, v in zip(labels, combo, strict=True))[:200] for combo in combos]
    return [
        name + "_" + hashlib.sha256(json.dumps(combo, default=str).encode()).hexdigest()[:8]
        if names.count(name) > 1
        else name
        for name, combo in zip(names, combos, strict=True)
    ]
