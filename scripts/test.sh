#!/usr/bin/env bash
# Runs every test: the C++ GoogleTest suites (ctest) and the Python suite (pytest), after installing
# what is missing (scripts/setup.sh --dev). Extra arguments go to pytest.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --dev
ctest --test-dir build/dev --output-on-failure -j2
.venv/bin/python -m pytest "$@"
