import tomllib
from pathlib import Path

import sensorplan as sp

ROOT = Path(__file__).resolve().parents[2]


def test_version_matches_pyproject():
    meta = tomllib.loads((ROOT / "pyproject.toml").read_text())
    assert sp.__version__ == meta["project"]["version"]
