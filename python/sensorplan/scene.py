"""The scene of the local restrictions (paper §4.2): object mesh, features, environment, visibility.

The classes are the C++ core's (``sensorplan._core``); this module adds the bundled objects.
"""

from __future__ import annotations

from pathlib import Path

from ._core import Box, Environment, Features, Mesh, Scene

__all__ = ["Box", "Environment", "Features", "Mesh", "Scene", "bundled_object", "bundled_objects", "OBJECTS_DIR"]

#: Directory of the bundled objects: ``<name>.obj`` and ``<name>_features.csv`` for each.
OBJECTS_DIR = Path(__file__).resolve().parent / "data" / "objects"


def bundled_objects() -> list[str]:
    """Names of the bundled objects."""
    return sorted(p.stem for p in OBJECTS_DIR.glob("*.obj"))


def bundled_object(name: str = "bracket") -> tuple[Mesh, Features]:
    """The mesh and the target features of a bundled object.

    ``"bracket"`` is the reference object: a machined L-bracket (0.24 x 0.16 x 0.20 m, bottom on
    z = 0, footprint centred on the origin) with 41 features, made by
    ``scripts/make_reference_object.py``.
    """
    mesh_path = OBJECTS_DIR / f"{name}.obj"
    if not mesh_path.is_file():
        raise ValueError(f"unknown bundled object {name!r}; available: {', '.join(bundled_objects())}")
    return Mesh.load(mesh_path), Features.load(OBJECTS_DIR / f"{name}_features.csv")
