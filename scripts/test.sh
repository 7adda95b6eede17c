#!/usr/bin/env bash
# Runs every test, after installing what is missing (scripts/setup.sh --dev):
#   1. the house's habits: ruff, ruff format, mypy --strict and clang-format (scripts/lint.sh),
#   2. the C++ GoogleTest suites (ctest) of the optimised build,
#   3. the same suites built with AddressSanitizer and UndefinedBehaviorSanitizer (build/asan;
#      set SENSORPLAN_SANITIZERS=0 to skip them in a quick local run),
#   4. the Python suite (pytest), slow tests included. Extra arguments go to pytest,
#   5. the documentation site (mkdocs --strict: a broken link or anchor, or any warning, fails).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh --dev
bash scripts/lint.sh
ctest --test-dir build/dev --output-on-failure -j2
if [ "${SENSORPLAN_SANITIZERS:-1}" != "0" ]; then
  cmake -S . -B build/asan -DCMAKE_BUILD_TYPE=RelWithDebInfo -DSENSORPLAN_SANITIZE=ON \
        -DSENSORPLAN_BUILD_PYTHON=OFF -DSENSORPLAN_BUILD_BENCH=OFF > build/asan-configure.log
  cmake --build build/asan -j2
  ASAN_OPTIONS=detect_leaks=1:abort_on_error=1 UBSAN_OPTIONS=print_stacktrace=1:halt_on_error=1 \
    ctest --test-dir build/asan --output-on-failure -j2
fi
.venv/bin/python -m pytest "$@"
.venv/bin/mkdocs build --strict --quiet
