#!/usr/bin/env bash
# The test suite: installs what it needs, lints, type-checks src/rodfall (mypy; config in
# pyproject.toml, about 20 s cold, under 1 s cached), runs pytest (extra arguments go to
# pytest; the tutorial tests leave their outputs in docs/_build/tutorial-output), then builds
# the docs with warnings as errors (scripts/docs.sh --no-run; RODFALL_DOCS=0 skips it).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
.venv/bin/ruff check src tests benchmarks docs
.venv/bin/mypy
RODFALL_TUTORIAL_OUTPUT="$PWD/docs/_build/tutorial-output" .venv/bin/python -m pytest "$@"
if [ "${RODFALL_DOCS:-1}" != 0 ]; then
    bash scripts/docs.sh --no-run
fi
