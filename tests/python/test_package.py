import __future__

import tomllib
import types
from pathlib import Path

import sensorplan as sp

ROOT = Path(__file__).resolve().parents[2]


def test_version_matches_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert sp.__version__ == meta["project"]["version"]


def test_all_lists_exactly_the_public_names() -> None:
    """Every name in __all__ exists, and every public name the package defines (modules apart,
    which __all__ may name to offer them) is in __all__."""
    assert len(set(sp.__all__)) == len(sp.__all__)
    missing = [name for name in sp.__all__ if not hasattr(sp, name)]
    assert missing == []
    public = {
        name
        for name, value in vars(sp).items()
        if not name.startswith("_") and not isinstance(value, types.ModuleType | __future__._Feature)
    }
    listed = {name for name in sp.__all__ if not isinstance(getattr(sp, name), types.ModuleType)}
    assert public == listed - {"__version__"}


def test_importing_sensorplan_leaves_the_sweep_until_it_is_used() -> None:
    """`sensorplan run` needs none of sensorplan.sweep: `import sensorplan` does not import it, and
    `sp.sweep` imports it on first use."""
    import subprocess
    import sys

    code = (
        "import sys, sensorplan as sp\n"
        "before = 'sensorplan.sweep' in sys.modules\n"
        "print(before, sp.sweep.Sweep.__module__, 'sweep' in dir(sp))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True).stdout
    assert out.split() == ["False", "sensorplan.sweep.spec", "True"]
