#!/usr/bin/env bash
# Creates .venv (if missing) and installs rodfall with the pinned dependencies.
# Usage: bash scripts/setup.sh [test]   (test: also the test tools and the docs tools)
set -euo pipefail
cd "$(dirname "$0")/.."
PY=${PYTHON:-python3}
if [ ! -x .venv/bin/python ]; then
    "$PY" -m venv .venv
fi
stamp=.venv/.rodfall-installed
want=$(cat requirements*.lock pyproject.toml | sha1sum | cut -c1-16)-${1:-main}
if [ "$(cat "$stamp" 2>/dev/null)" != "$want" ]; then
    .venv/bin/python -m pip install -q --disable-pip-version-check -r requirements.lock
    if [ "${1:-}" = "test" ]; then
        .venv/bin/python -m pip install -q --disable-pip-version-check \
            -r requirements-test.lock -r requirements-docs.lock
    fi
    .venv/bin/python -m pip install -q --disable-pip-version-check --no-deps -e .
    echo "$want" > "$stamp"
fi
