#!/usr/bin/env bash
# The test suite: installs what it needs, lints, then runs pytest (extra arguments go to pytest).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
.venv/bin/ruff check src tests benchmarks
exec .venv/bin/python -m pytest "$@"
