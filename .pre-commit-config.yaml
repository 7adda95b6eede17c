# The same checks as scripts/test.sh, with the same pinned tools: each hook runs scripts/lint.sh on
# the venv that scripts/setup.sh --dev makes, so a contributor's commit meets exactly what CI meets.
#   .venv/bin/pre-commit install        (pre-commit is in the `lint` extra)
repos:
  - repo: local
    hooks:
      - id: ruff
        name: ruff check
        entry: bash scripts/lint.sh ruff
        language: system
        types_or: [python, pyi]
        pass_filenames: false
      - id: ruff-format
        name: ruff format --check
        entry: bash scripts/lint.sh format
        language: system
        types_or: [python, pyi]
        pass_filenames: false
      - id: mypy
        name: mypy --strict (python/sensorplan)
        entry: bash scripts/lint.sh mypy
        language: system
        types_or: [python, pyi]
        pass_filenames: false
      - id: clang-format
        name: clang-format
        entry: bash scripts/lint.sh clang-format
        language: system
        types_or: [c++]
        pass_filenames: false
