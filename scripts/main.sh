#!/usr/bin/env bash
# The main job: installs what it needs, then runs the demo (extra arguments go to `rodfall demo`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
if .venv/bin/rodfall demo --help >/dev/null 2>&1; then
    exec .venv/bin/rodfall demo "$@"
fi
# Until the figures land: one demo run that prints its summary.
exec .venv/bin/rodfall run --l 300 --rho-l2 5 --seed 1 --T 200 "$@"
