"""Scenarios: everything a planning run needs, read from TOML and validated.

A scenario file states only what differs from the paper's experiment: it is laid over the bundled
``data/scenarios/paper.toml``, which holds the default of every key (one place for each default).
Paths in a file are relative to that file. Unknown keys and bad values raise :class:`ScenarioError`
(a ValueError) naming the file, the key and the reason.
"""

from __future__ import annotations

import copy
import math
import os
import tomllib
from pathlib import Path
from typing import Annotated, Any, Literal

import numpy as np
from numpy.typing import NDArray
from pydantic import AfterValidator, BaseModel, ConfigDict, Field, ValidationError, field_validator, model_validator

from .kinematics import bundled_robots, data_path
from .transforms import pose_matrix, quaternion_rotation

__all__ = [
    "InfeasibleScenario",
    "Scenario",
    "ScenarioError",
    "describe_validation_error",
    "is_file_path",
    "overlay",
    "read_toml",
]

DEFAULT_SCENARIO = "paper"

#: Keys that :meth:`Scenario.to_dict` leaves out at these (their default) values.
OMITTED_AT_DEFAULT: dict[tuple[str, str], Any] = {
    ("robot", "package_dirs"): [],
    ("robot", "srdf"): "",
    ("robot", "ik"): "auto",
    ("constraints", "self_collision"): True,
    ("constraints", "path_collisions"): True,
    ("constraints", "path_resolution"): 0.005,
    ("camera", "mount"): None,
    ("camera", "body"): None,
    ("object", "contact_faces"): "drop",
    ("network", "unseeable"): "error",
    ("network", "min_coverage"): 1.0,
    ("objectives", "coverage"): False,
}

PositiveFloat = Annotated[float, Field(gt=0, allow_inf_nan=False)]
Probability = Annotated[float, Field(ge=0, le=1, allow_inf_nan=False)]
Finite = Annotated[float, Field(allow_inf_nan=False)]
Vec3 = Annotated[list[Finite], Field(min_length=3, max_length=3)]
Vec2 = Annotated[list[Finite], Field(min_length=2, max_length=2)]


def plain_name(value: str) -> str:
    """A name that is a name, not a path: the default OUTDIR ``sensorplan-out/<name>`` stays inside
    ``sensorplan-out/``."""
    if any(c in value for c in "/\\\0") or value in (".", "..") or not value.isprintable():
        raise ValueError(
            f"must be a plain name (it names the default output directory), not a path: {value!r} has a "
            "separator, a control character, or is '.' or '..'"
        )
    return value


Name = Annotated[str, Field(min_length=1), AfterValidator(plain_name)]


class ScenarioError(ValueError):
    """A scenario that cannot be used: the message names the file, the key and the reason."""


class InfeasibleScenario(ScenarioError):
    """A valid scenario with no feasible plan, raised by :func:`sensorplan.plan`: the pre-flight survey
    of the viewing sphere finds no usable viewpoint or a feature that no viewpoint sees, or the run
    ends with no plan meeting data sufficiency. A ScenarioError, since what must change is the
    scenario (its sphere, obstacles or features), and whoever reports a bad scenario reports this."""


class _Section(BaseModel):
    model_config = ConfigDict(extra="forbid", frozen=True, strict=False)


class Pose(_Section):
    xyz: Vec3
    rpy: Vec3  # rad, URDF convention R = Rz(yaw) Ry(pitch) Rx(roll)


class RobotSection(_Section):
    model: str
    urdf: str
    base_link: str
    tip_link: str
    base_pose: Pose
    home: list[Finite]
    package_dirs: list[str]
    srdf: str
    ik: Literal["auto", "numeric"]

    @field_validator("model")
    @classmethod
    def _known_model(cls, v: str) -> str:
        if v not in bundled_robots():
            raise ValueError(f"unknown bundled robot {v!r}; choose one of {', '.join(bundled_robots())}")
        return v


class CameraMount(_Section):
    """The camera's optical frame (REP-103: z forward, x right, y down) in a link's frame."""

    parent: str = ""  # a link of the chain; empty: the tip link
    xyz: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])
    rpy: Vec3 | None = None  # rad, URDF fixed-axis roll-pitch-yaw
    quat_xyzw: Annotated[list[Finite], Field(min_length=4, max_length=4)] | None = None

    @model_validator(mode="after")
    def _one_rotation(self) -> CameraMount:
        if self.rpy is not None and self.quat_xyzw is not None:
            raise ValueError("give the rotation as rpy or as quat_xyzw, not both")
        if self.quat_xyzw is not None and not math.isclose(math.hypot(*self.quat_xyzw), 1.0, abs_tol=1e-6):
            raise ValueError(f"quat_xyzw must be a unit quaternion (norm {math.hypot(*self.quat_xyzw):.6g})")
        return self

    def matrix(self) -> NDArray[np.float64]:
        """The 4x4 transform parent -> optical frame."""
        if self.quat_xyzw is None:
            return pose_matrix(self.xyz, self.rpy or [0.0, 0.0, 0.0])
        T = np.eye(4)
        T[:3, :3] = quaternion_rotation(self.quat_xyzw)
        T[:3, 3] = self.xyz
        return T


class CameraBody(_Section):
    """The camera's body: a box collision-checked with the arm, the object and the environment."""

    size: Annotated[list[PositiveFloat], Field(min_length=3, max_length=3)]
    offset: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])  # its centre in the optical frame


class CameraSection(_Section):
    fx: PositiveFloat
    fy: PositiveFloat
    cx: Finite
    cy: Finite
    width: Annotated[int, Field(gt=0)]
    height: Annotated[int, Field(gt=0)]
    mount: CameraMount | None = None  # None ({} in TOML): the tip link is the optical frame
    body: CameraBody | None = None

    @field_validator("mount", "body", mode="before")
    @classmethod
    def _empty_is_none(cls, v: Any) -> Any:
        return None if v == {} else v


class ObjectSection(_Section):
    mesh: str
    features: str
    sample_features: Annotated[int, Field(ge=0)]
    feature_spacing: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    contact_faces: Literal["drop", "keep"]
    pose: Pose


class Table(_Section):
    enabled: bool
    height: Finite
    center: Vec2
    size: Annotated[list[PositiveFloat], Field(min_length=2, max_length=2)]
    thickness: PositiveFloat


class Obstacle(_Section):
    center: Vec3
    size: Annotated[list[PositiveFloat], Field(min_length=3, max_length=3)]
    rpy: Vec3 = Field(default_factory=lambda: [0.0, 0.0, 0.0])


class EnvironmentSection(_Section):
    table: Table
    obstacles: list[Obstacle]


class SphereSection(_Section):
    center: Annotated[list[Finite], Field(max_length=3)]
    #: m: the paper's fixed sphere, or [r_min, r_max]: each camera's distance is a gene in that range
    radius: float | list[float]
    azimuth: Vec2
    elevation: Vec2

    @field_validator("radius", mode="before")
    @classmethod
    def _radius(cls, v: Any) -> Any:
        def distance(x: Any) -> bool:
            return isinstance(x, int | float) and not isinstance(x, bool) and math.isfinite(x) and x > 0

        if isinstance(v, list | tuple):
            if len(v) != 2 or not all(distance(x) for x in v):
                raise ValueError("a radius range must be [r_min, r_max], two finite distances greater than 0 (m)")
            if not v[0] < v[1]:
                raise ValueError("a radius range [r_min, r_max] needs r_min < r_max")
            return [float(x) for x in v]
        if not distance(v):
            raise ValueError("radius must be a finite distance greater than 0 (m), or a range [r_min, r_max]")
        return float(v)

    @property
    def radius_range(self) -> tuple[float, float] | None:
        """(r_min, r_max) when the camera distance is free, None for the paper's fixed sphere."""
        return (self.radius[0], self.radius[1]) if isinstance(self.radius, list) else None

    @property
    def largest_radius(self) -> float:
        """The fixed radius, or r_max."""
        return self.radius[1] if isinstance(self.radius, list) else self.radius

    @field_validator("center")
    @classmethod
    def _center(cls, v: list[float]) -> list[float]:
        if len(v) not in (0, 3):
            raise ValueError("center must be [x, y, z], or [] for the object's bounding-box centre")
        return v

    @field_validator("azimuth")
    @classmethod
    def _azimuth(cls, v: list[float]) -> list[float]:
        if not (v[0] < v[1] and v[1] - v[0] <= 360.0):
            raise ValueError("azimuth must be [low, high] in degrees with low < high, spanning at most 360")
        return v

    @field_validator("elevation")
    @classmethod
    def _elevation(cls, v: list[float]) -> list[float]:
        if not (-90.0 <= v[0] < v[1] <= 90.0):
            raise ValueError("elevation must be [low, high] in degrees with -90 <= low < high <= 90")
        return v


class NetworkSection(_Section):
    cameras: Annotated[int, Field(ge=2)]
    min_views: Annotated[int, Field(ge=1)]
    max_incidence: Annotated[float, Field(gt=0, lt=90)]
    image_margin: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    unseeable: Literal["error", "drop"]
    min_coverage: Probability

    @model_validator(mode="after")
    def _views(self) -> NetworkSection:
        if self.min_views > self.cameras:
            raise ValueError(f"min_views ({self.min_views}) cannot exceed cameras ({self.cameras})")
        return self


class ObjectivesSection(_Section):
    accuracy: Literal["max_diagonal", "trace", "max_eigenvalue"]
    motion: Literal["joint", "weighted", "time", "cartesian"]
    order: Literal["genome", "shortest"]
    joint_weights: list[PositiveFloat]
    coverage: bool


class ConstraintsSection(_Section):
    handling: Literal["dominance", "penalty"]
    penalty: PositiveFloat
    repair_tries: Annotated[int, Field(ge=0)]
    repair: Literal["paper", "survey"]
    repair_refinements: Annotated[int, Field(ge=0, le=30)]
    write_back: bool | Probability
    self_collision: bool
    path_collisions: bool
    path_resolution: PositiveFloat

    @field_validator("write_back", mode="before")
    @classmethod
    def _write_back_value(cls, v: Any) -> Any:
        share = isinstance(v, (int, float)) and not isinstance(v, bool) and 0 <= v <= 1
        if not (isinstance(v, bool) or share):
            raise ValueError("must be true, false or the share of repaired plans written back, in [0, 1]")
        return v


class Nsga2Section(_Section):
    population: Annotated[int, Field(ge=4)]
    generations: Annotated[int, Field(ge=1)]
    crossover_prob: Probability
    crossover_eta: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    mutation_prob: Probability
    mutation_eta: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    seed: Annotated[int, Field(ge=0, lt=2**63)]
    time_limit: Annotated[float, Field(ge=0, allow_inf_nan=False)]
    survey_seeds: Annotated[int, Field(ge=0)] | Literal["auto"]
    survey_ladder: bool
    eliminate_duplicates: bool

    @field_validator("survey_seeds", mode="before")
    @classmethod
    def _seeds_value(cls, v: Any) -> Any:
        ok = v == "auto" or (isinstance(v, int) and not isinstance(v, bool) and v >= 0)
        if not ok:
            raise ValueError('must be an integer >= 0 or "auto"')
        return v

    @model_validator(mode="after")
    def _seeds(self) -> Nsga2Section:
        if self.survey_seeds != "auto" and self.survey_seeds > self.population:
            raise ValueError(f"survey_seeds ({self.survey_seeds}) cannot exceed population ({self.population})")
        return self

    @property
    def survey_seed_count(self) -> int:
        """The plans of the initial population made from the survey: ``survey_seeds``, or a fifth of
        the population for ``"auto"``."""
        return self.population // 5 if self.survey_seeds == "auto" else self.survey_seeds


class Scenario(_Section):
    """A validated scenario. Build it with :meth:`default`, :meth:`load` or :meth:`from_dict`."""

    name: Name
    robot: RobotSection
    camera: CameraSection
    object: ObjectSection
    environment: EnvironmentSection
    sphere: SphereSection
    network: NetworkSection
    objectives: ObjectivesSection
    constraints: ConstraintsSection
    nsga2: Nsga2Section
    source: str = Field(default="", exclude=True)  # the file it came from, for messages

    @model_validator(mode="after")
    def _consistent(self) -> Scenario:
        if self.objectives.motion == "weighted" and not self.objectives.joint_weights:
            raise ValueError("objectives.joint_weights must be given for motion = 'weighted'")
        if self.objectives.coverage and self.network.min_coverage >= 1.0:
            raise ValueError(
                "objectives.coverage: a coverage objective needs network.min_coverage < 1 (with 1, the "
                "default, every feasible plan covers every feature); set e.g. min_coverage = 0.5"
            )
        need, have = self.memory_estimate(), _physical_memory()
        if have and need > have / 2:
            raise ValueError(
                f"nsga2: a run of population {self.nsga2.population} x {self.nsga2.generations} generations with "
                f"{self.network.cameras} cameras needs about {need / 2**30:.1f} GiB, more than half of this "
                f"machine's {have / 2**30:.1f} GiB; lower population, generations or cameras"
            )
        return self

    def memory_estimate(self) -> int:
        """Bytes a run needs, roughly: every generation's population kept for the convergence history
        (genes, objectives, violation as float64), two populations in the engine, the planner's two
        bounded caches (65,536 entries each, a visibility row of every feature per entry) and the
        final detailed evaluation of the population (a covariance per feature per plan)."""
        n, pop, gens = self.network.cameras, self.nsga2.population, self.nsga2.generations
        features = self.object.sample_features or _count_rows(self.object.features) or 64
        genes = (3 if self.sphere.radius_range else 2) * n
        per_individual = 8 * (genes + (3 if self.objectives.coverage else 2) + 1)
        history = per_individual * pop * (gens + 1)
        engine = 4 * per_individual * pop
        # per entry: a visibility flag and an incidence angle per feature, a pose, joints, overhead
        caches = 2 * 65_536 * (9 * features + 300)
        final = pop * (features * (9 * 8 + 16) + n * 300)
        return history + engine + caches + final

    # -- construction ------------------------------------------------------------------------------
    @classmethod
    def default(cls) -> Scenario:
        """The paper's experiment (bundled ``paper.toml``)."""
        return cls.from_dict({}, source="<default>")

    @classmethod
    def load(cls, path: str | Path) -> Scenario:
        """Read a TOML scenario file, laid over the defaults."""
        path = Path(path)
        data = read_toml(path, "scenario")
        return cls.from_dict(data, source=str(path), base_dir=path.resolve().parent)

    @classmethod
    def from_dict(cls, data: dict[str, Any], source: str = "<dict>", base_dir: Path | None = None) -> Scenario:
        """A scenario from nested dicts (as TOML gives), laid over the defaults."""
        defaults = tomllib.loads(data_path("scenarios", f"{DEFAULT_SCENARIO}.toml").read_text())
        user = copy.deepcopy(data)
        _resolve_paths(user, base_dir)
        merged = overlay(defaults, user, source)
        try:
            scenario = cls.model_validate({**merged, "source": source})
        except ValidationError as e:
            raise ScenarioError(describe_validation_error(e, source)) from None
        scenario._check_files()
        return scenario

    def with_overrides(self, **sections: dict[str, Any]) -> Scenario:
        """A copy with some keys changed, e.g. ``scn.with_overrides(nsga2={"generations": 10})``."""
        data = self.model_dump()
        return Scenario.from_dict(overlay(data, sections, self.source), source=self.source)

    def _check_files(self) -> None:
        files = (
            ("robot.urdf", self.robot.urdf),
            ("robot.srdf", self.robot.srdf),
            ("object.features", self.object.features),
        )
        for key, value in files:
            if value and not Path(value).is_file():
                raise ScenarioError(f"{self.source}: {key}: file not found: {value}")
        for d in self.robot.package_dirs:
            if not Path(d).is_dir():
                raise ScenarioError(f"{self.source}: robot.package_dirs: not a directory: {d}")
        mesh = self.object.mesh
        if is_file_path(mesh) and not Path(mesh).is_file():
            raise ScenarioError(f"{self.source}: object.mesh: file not found: {mesh}")

    def to_dict(self) -> dict[str, Any]:
        """The resolved scenario as plain data (every key, paths absolute). Keys added after the
        first release are left out while they hold their default, so that a run that does not use
        them records exactly what it recorded before they existed."""
        data = self.model_dump(mode="json")
        for (section, key), default in OMITTED_AT_DEFAULT.items():
            if data.get(section, {}).get(key, None) == default:
                del data[section][key]
        return data


def read_toml(path: Path, what: str, error: type[ScenarioError] = ScenarioError) -> dict[str, Any]:
    """A TOML file's contents (``what``: the kind of file, for the messages); every error names the file."""
    if not path.is_file():
        raise FileNotFoundError(f"{path}: {what} file not found")
    try:
        return tomllib.loads(path.read_text())
    except tomllib.TOMLDecodeError as e:
        raise error(f"{path}: TOML syntax error: {e}") from None
    except UnicodeDecodeError:
        raise error(f"{path}: not a text file (UTF-8 expected)") from None


def _count_rows(path: str) -> int:
    """Data rows of a features CSV (0 when there is no file to count)."""
    if not path or not Path(path).is_file():
        return 0
    with open(path, errors="replace") as f:
        return sum(1 for line in f if line.strip() and not line.lstrip().startswith("#"))


def _physical_memory() -> int:
    """This machine's memory in bytes (0 if unknown)."""
    try:
        return os.sysconf("SC_PAGE_SIZE") * os.sysconf("SC_PHYS_PAGES")
    except (ValueError, OSError, AttributeError):
        return 0


def is_file_path(value: str) -> bool:
    """A bundled name is a bare word; anything with a separator or a suffix is a file."""
    return "/" in value or "\\" in value or Path(value).suffix != ""


def _resolve_paths(data: dict[str, Any], base_dir: Path | None) -> None:
    if base_dir is None:
        return
    for section, key in (("robot", "urdf"), ("robot", "srdf"), ("object", "mesh"), ("object", "features")):
        value = data.get(section, {}).get(key) if isinstance(data.get(section), dict) else None
        if isinstance(value, str) and value and (key != "mesh" or is_file_path(value)):
            data[section][key] = _absolute(value, base_dir)
    robot = data.get("robot")
    if isinstance(robot, dict) and isinstance(robot.get("package_dirs"), list):
        robot["package_dirs"] = [_absolute(d, base_dir) if isinstance(d, str) else d for d in robot["package_dirs"]]


def _absolute(value: str, base_dir: Path) -> str:
    p = Path(value).expanduser()
    return str(p if p.is_absolute() else (base_dir / p).resolve())


def overlay(base: dict[str, Any], over: dict[str, Any], source: str, prefix: str = "") -> dict[str, Any]:
    """``over`` laid on ``base`` section by section; a key unknown to ``base`` is an error."""
    out = dict(base)
    for key, value in over.items():
        where = f"{prefix}{key}"
        if key not in base:
            known = ", ".join(sorted(k for k in base if k != "source"))
            raise ScenarioError(f"{source}: {where}: unknown key (known here: {known})")
        if isinstance(base[key], dict) and key not in ("base_pose", "pose", "table", "mount", "body"):
            if not isinstance(value, dict):
                raise ScenarioError(f"{source}: {where}: must be a table (section), got {type(value).__name__}")
            out[key] = overlay(base[key], value, source, where + ".")
        elif isinstance(base[key], dict) and isinstance(value, dict):
            out[key] = {**base[key], **value}  # small inline tables: keys merge, pydantic rejects unknown ones
        else:
            out[key] = value
    return out


def describe_validation_error(error: ValidationError, source: str) -> str:
    """pydantic's first complaint as one line naming the file, the key and the reason (and how many
    more there are), as every scenario or sweep file error reads."""
    first = error.errors()[0]
    where = ".".join(str(p) for p in first["loc"] if p != "__root__")
    msg = first["msg"].removeprefix("Value error, ")
    if first["type"] == "extra_forbidden":
        msg = "unknown key"
    got = first.get("input")
    shown = "" if first["type"] in ("extra_forbidden", "missing") or isinstance(got, dict) else f" (got {got!r})"
    more = f" [and {error.error_count() - 1} more problem(s)]" if error.error_count() > 1 else ""
    return f"{source}: {where or 'scenario'}: {msg}{shown}{more}"
