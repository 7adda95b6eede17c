import tomllib
from pathlib import Path

import sensorplan as sp

ROOT = Path(__file__).resolve().parents[2]


def test_version_matches_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert sp.__version__ == meta["project"]["version"]


def test_core_stubs_parse_and_name_every_binding():
    """_core.pyi is hand-written: it must be valid Python and declare what the extension exports."""
    import ast

    from sensorplan import _core

    tree = ast.parse((Path(sp.__file__).parent / "_core.pyi").read_text())
    declared = {n.name for n in tree.body if isinstance(n, ast.ClassDef | ast.FunctionDef)}
    declared |= {t.id for n in tree.body if isinstance(n, ast.AnnAssign) for t in [n.target]}
    exported = {name for name in dir(_core) if not name.startswith("__")}
    assert exported - declared == set()
