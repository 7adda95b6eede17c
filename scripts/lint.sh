#!/usr/bin/env bash
# The house's habits, checked (scripts/test.sh and the pre-commit hooks run this; one list of tools):
#   ruff (lint and format) on the Python, mypy --strict on the typed package, clang-format on the C++.
#   scripts/lint.sh [--fix] [ruff|format|mypy|clang-format]...   (no tool named: all of them)
# --fix rewrites what the tools can fix themselves (ruff --fix, ruff format, clang-format -i).
# The tools are pinned in pyproject.toml's `lint` extra and installed by scripts/setup.sh --dev.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=.venv/bin
fix=0
[ "${1:-}" = "--fix" ] && { fix=1; shift; }
tools=("$@")
[ ${#tools[@]} -eq 0 ] && tools=(ruff format mypy clang-format)

python_paths=(python tests benchmarks scripts)
mapfile -t cpp_files < <(git ls-files 'cpp/*.cpp' 'cpp/*.hpp' 'tests/cpp/*.cpp' 'tests/cpp/*.hpp')

for tool in "${tools[@]}"; do
  case "$tool" in
    ruff)
      if [ $fix -eq 1 ]; then "$bin/ruff" check --fix "${python_paths[@]}"; else "$bin/ruff" check "${python_paths[@]}"; fi ;;
    format)
      if [ $fix -eq 1 ]; then "$bin/ruff" format "${python_paths[@]}"; else "$bin/ruff" format --check "${python_paths[@]}"; fi ;;
    mypy)
      "$bin/mypy" ;;
    clang-format)
      if [ $fix -eq 1 ]; then "$bin/clang-format" -i "${cpp_files[@]}"
      else "$bin/clang-format" --dry-run -Werror "${cpp_files[@]}" && echo "clang-format: ${#cpp_files[@]} files formatted"; fi ;;
    *)
      echo "lint.sh: unknown tool '$tool' (ruff, format, mypy, clang-format)" >&2; exit 2 ;;
  esac
done
