"""Robot kinematics: a serial arm from a URDF or a Denavit-Hartenberg table, FK and free-roll IK.

Units: metres and radians (as URDF). Poses are 4x4 homogeneous transforms of the tip (camera optical
frame: z along the optical axis, x right, y down) in the robot's base frame.
"""

from __future__ import annotations

from collections.abc import Sequence
from importlib import resources
from pathlib import Path

import numpy as np
from numpy.typing import ArrayLike, NDArray

from . import _core

__all__ = ["Robot", "bundled_robots", "data_path"]

#: Links of the bundled robots: the base and the camera optical frame on the flange.
BUNDLED_BASE_LINK = "base_link"
BUNDLED_TIP_LINK = "camera_optical_frame"


def data_path(*parts: str) -> Path:
    """Path of a file in the package's bundled data (robots, objects, scenarios)."""
    return Path(str(resources.files("sensorplan").joinpath("data", *parts)))


def bundled_robots() -> list[str]:
    """Names of the bundled robots, for :meth:`Robot.bundled`."""
    return sorted(p.stem for p in data_path("robots").glob("*.urdf"))


def _vector(values: ArrayLike, n: int, name: str) -> NDArray[np.float64]:
    q = np.asarray(values, dtype=np.float64)
    if q.shape != (n,):
        raise ValueError(f"{name} must have shape ({n},), got {q.shape}")
    if not np.all(np.isfinite(q)):
        raise ValueError(f"{name} must be finite (got NaN or inf)")
    return q


def _pose(pose: ArrayLike, name: str = "pose") -> NDArray[np.float64]:
    m = np.asarray(pose, dtype=np.float64)
    if m.shape != (4, 4):
        raise ValueError(f"{name} must be a 4x4 homogeneous transform, got shape {m.shape}")
    return m


def _primitive_triangles(kind: str, size: NDArray[np.float64]) -> tuple[NDArray[np.float64], NDArray[np.int64]]:
    """Triangles of a URDF primitive centred at its origin: a box (side lengths), a cylinder along z
    (radius, length) or a sphere (radius)."""
    from .robot_shapes import box_mesh, cylinder_mesh, sphere_mesh

    if kind == "box":
        return box_mesh(size)
    if kind == "cylinder":
        return cylinder_mesh(float(size[0]), float(size[1]))
    return sphere_mesh(float(size[0]))


class Robot:
    """A serial robot arm with a camera at its tip (eye-on-hand).

    Build one with :meth:`bundled`, :meth:`from_urdf` or :meth:`from_dh`. Joint limits come from the
    URDF (continuous joints get [-pi, pi]); velocity limits too (inf where the URDF gives none).
    """

    def __init__(self, core: _core._Robot) -> None:
        self._core = core

    @property
    def native(self) -> _core._Robot:
        """The compiled robot this wraps, for the core's functions that take one (motion cost, planning)."""
        return self._core

    # -- construction ------------------------------------------------------------------------------
    @classmethod
    def bundled(cls, name: str) -> Robot:
        """A bundled robot ("puma560" or "ur5") with its camera optical frame as the tip."""
        names = bundled_robots()
        if name not in names:
            raise ValueError(f"unknown bundled robot {name!r}; choose one of {', '.join(names)}")
        return cls.from_urdf(data_path("robots", f"{name}.urdf"), BUNDLED_BASE_LINK, BUNDLED_TIP_LINK)

    @classmethod
    def from_urdf(
        cls,
        path: str | Path,
        base_link: str = "",
        tip_link: str = "",
        package_dirs: Sequence[str | Path] = (),
    ) -> Robot:
        """The chain from ``base_link`` to ``tip_link`` of a URDF file.

        Empty link names mean the root link and the single leaf below it. Mesh references
        ``package://NAME/rest`` are looked for in ``package_dirs`` (directories that hold the package
        folder ``NAME/``, as pinocchio's ``package_dirs``), then in ``ROS_PACKAGE_PATH`` and
        ``AMENT_PREFIX_PATH`` (``<prefix>/share/NAME``), then in the URDF's folder and its parents;
        ``file://`` and relative paths are taken from the URDF's folder. Raises FileNotFoundError for
        a missing file (or a collision mesh: the message names every place tried) and ValueError,
        naming the file and element, for a malformed URDF or an unsupported joint (floating, planar,
        mimic, zero axis, missing limits).
        """
        path = Path(path)
        if not path.is_file():
            raise FileNotFoundError(f"{path}: URDF file not found")
        dirs = [str(Path(d).expanduser()) for d in package_dirs]
        return cls(_core._Robot.from_urdf_file(str(path), base_link, tip_link, dirs))

    @classmethod
    def from_urdf_string(cls, xml: str, base_link: str = "", tip_link: str = "") -> Robot:
        """As :meth:`from_urdf`, from the URDF text."""
        return cls(_core._Robot.from_urdf_string(xml, base_link, tip_link))

    @classmethod
    def from_dh(
        cls,
        a: Sequence[float],
        alpha: Sequence[float],
        d: Sequence[float],
        theta_offset: Sequence[float] | None = None,
        lower: Sequence[float] | None = None,
        upper: Sequence[float] | None = None,
        max_velocity: Sequence[float] | None = None,
        tool: ArrayLike | None = None,
    ) -> Robot:
        """A revolute arm from a standard DH table, T_i = Rz(q_i + theta_offset_i) Tz(d_i) Tx(a_i) Rx(alpha_i).

        ``tool`` (4x4) is the fixed transform from the last DH frame to the camera optical frame.
        Limits default to [-pi, pi], velocity limits to 1 rad/s.
        """
        n = len(a)
        cols = {"a": a, "alpha": alpha, "d": d}
        defaults = {
            "theta_offset": (theta_offset, 0.0),
            "lower": (lower, -np.pi),
            "upper": (upper, np.pi),
            "max_velocity": (max_velocity, 1.0),
        }
        for key, (value, default) in defaults.items():
            cols[key] = [default] * n if value is None else value
        arrays = {k: _vector(v, n, f"DH column {k!r}") for k, v in cols.items()}
        rows = [
            _core.DhRow(
                *(float(arrays[k][i]) for k in ("a", "alpha", "d", "theta_offset", "lower", "upper", "max_velocity"))
            )
            for i in range(n)
        ]
        return cls(_core._Robot.from_dh(rows, np.eye(4) if tool is None else _pose(tool, "tool")))

    def with_camera_mount(
        self,
        mount: ArrayLike,
        parent: str = "",
        body_size: ArrayLike | None = None,
        body_offset: ArrayLike | None = None,
    ) -> Robot:
        """This robot with its camera mounted on ``parent`` (a link of the chain; default the tip link).

        ``mount`` (4x4) is the camera's optical frame (REP-103: z forward, x right, y down) in the
        parent link's frame, as hand-eye calibration reports it. The chain gains a fixed last segment
        (link ``"mounted_camera"``), so :meth:`fk` and :meth:`ik` are the camera's. ``body_size``
        (3 side lengths, m) adds the camera's body, a box centred at ``body_offset`` in the optical
        frame, to the robot's collision geometry.
        """
        size = np.zeros(3) if body_size is None else _vector(body_size, 3, "camera body size")
        offset = np.zeros(3) if body_offset is None else _vector(body_offset, 3, "camera body offset")
        return Robot(self._core.with_camera_mount(parent, _pose(mount, "camera mount"), size, offset))

    def with_ik_solver(self, choice: str) -> Robot:
        """This robot with its IK chosen: ``"auto"`` (the closed form when the chain's geometry fits
        one, see :attr:`ik_solver`) or ``"numeric"`` (the Levenberg-Marquardt solver, for comparison)."""
        return Robot(self._core.with_ik_solver(choice))

    # -- description -------------------------------------------------------------------------------
    @property
    def ik_solver(self) -> str:
        """The IK this robot uses: ``"opw"`` (ortho-parallel arm with a spherical wrist, closed form),
        ``"ur"`` (Universal Robots geometry, closed form) or ``"numeric"``; detected from the chain's
        geometry when it is loaded."""
        return str(self._core.ik_solver)

    @property
    def dof(self) -> int:
        """Number of movable joints."""
        return int(self._core.dof)

    @property
    def joint_names(self) -> list[str]:
        return list(self._core.joint_names)

    @property
    def link_names(self) -> list[str]:
        """The base link, then the child link of each joint along the chain."""
        return list(self._core.link_names)

    @property
    def lower(self) -> NDArray[np.float64]:
        """Lower joint limits (rad or m)."""
        return np.array(self._core.lower)

    @property
    def upper(self) -> NDArray[np.float64]:
        """Upper joint limits (rad or m)."""
        return np.array(self._core.upper)

    @property
    def max_velocity(self) -> NDArray[np.float64]:
        """Joint velocity limits (rad/s or m/s); inf where unknown."""
        return np.array(self._core.max_velocity)

    @property
    def base_link(self) -> str:
        return str(self._core.base_link)

    @property
    def tip_link(self) -> str:
        return str(self._core.tip_link)

    @property
    def urdf_path(self) -> Path | None:
        """The URDF file the robot was read from (None for DH and string robots)."""
        return Path(self._core.urdf_path) if self._core.urdf_path else None

    def __repr__(self) -> str:
        src = self.urdf_path.name if self.urdf_path else "DH/string"
        return f"Robot({src}, dof={self.dof}, {self.base_link} -> {self.tip_link})"

    def collision_meshes(self) -> list[tuple[int, NDArray[np.float64], NDArray[np.int64]]]:
        """The collision geometry as triangles, one ``(link, vertices (V, 3), faces (F, 3))`` per
        shape, vertices in the frame of ``link_names[link]``: boxes, cylinders and spheres
        triangulated, meshes as their files hold them (scaled)."""
        out = []
        for shape in self._core.collision_shapes:
            size = np.asarray(shape["size"], dtype=float)
            if shape["kind"] == "mesh":
                mesh = _core.Mesh.load(shape["mesh_path"], size)
                V, F = np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces, dtype=np.int64)
            else:
                V, F = _primitive_triangles(str(shape["kind"]), size)
            T = np.asarray(shape["origin"], dtype=float)
            out.append((int(shape["link"]), V @ T[:3, :3].T + T[:3, 3], F))
        return out

    # -- kinematics --------------------------------------------------------------------------------
    def within_limits(self, q: ArrayLike) -> bool:
        return bool(self._core.within_limits(_vector(q, self.dof, "q")))

    def fk(self, q: ArrayLike) -> NDArray[np.float64]:
        """(4, 4) pose of the tip (camera optical frame) in the base frame at configuration q."""
        return np.asarray(self._core.fk(_vector(q, self.dof, "q")))

    def link_frames(self, q: ArrayLike) -> NDArray[np.float64]:
        """(len(link_names), 4, 4) poses of every link of the chain in the base frame."""
        return np.asarray(self._core.link_frames(_vector(q, self.dof, "q")))

    def ik(self, pose: ArrayLike, seed: ArrayLike | None = None, free_roll: bool = True) -> NDArray[np.float64] | None:
        """A joint configuration within the limits that reaches ``pose``, or None if unreachable.

        With ``free_roll`` (the default) only the position and the direction of the tip's z axis
        (the optical axis) are matched: the roll about it is left free, as a camera viewpoint needs.
        The solve starts from ``seed`` (default: all zeros) and falls back to deterministic restarts;
        the same arguments always give the same answer.
        """
        seed_q = np.zeros(self.dof) if seed is None else _vector(seed, self.dof, "seed")
        q = self._core.ik(_pose(pose), seed_q, bool(free_roll))
        return None if q is None else np.asarray(q)
