#!/usr/bin/env bash
# The long fuzz campaign (not in CI: about 15 minutes): >= 100,000 mutated real files through every
# reader of outside data, each worker a separate process so that a crash or a hang is recorded with
# its input and the campaign goes on. Exit status 1 if any case crashed or hung.
#   bash scripts/fuzz.sh                 # 330,000 cases, all cores, at most 15 minutes
#   bash scripts/fuzz.sh --cases 5000    # a short one
#   .venv/bin/python benchmarks/fuzz_campaign.py --replay ply 6    # one case again, with its traceback
set -euo pipefail
cd "$(dirname "$0")/.."
py=.venv/bin/python
[ -x "$py" ] || py=python3
exec "$py" benchmarks/fuzz_campaign.py --out "${FUZZ_OUT:-fuzz-out}" "$@"
