#!/usr/bin/env bash
# The main job: installs what it needs, then runs the demo (extra arguments go to `rodfall demo`).
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh
exec .venv/bin/rodfall demo "$@"
