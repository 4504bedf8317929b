#!/usr/bin/env bash
# The documentation: runs the tutorials, then builds the site with warnings as errors.
# Usage: bash scripts/docs.sh [--no-run]   (HTML in docs/_build/html)
#   --no-run  reuse the tutorial outputs in docs/_build/tutorial-output (scripts/test.sh
#             writes them while the tutorial tests run) instead of running the tutorials.
set -euo pipefail
cd "$(dirname "$0")/.."
bash scripts/setup.sh test
out=docs/_build/tutorial-output
if [ "${1:-}" != "--no-run" ]; then
    for script in docs/tutorials/t*.py; do
        name=$(basename "$script" .py)
        rm -rf "${out:?}/$name"
        echo "tutorial $name"
        .venv/bin/python docs/_ext/percent_tutorials.py run "$script" "$out/$name" > /dev/null
    done
fi
rm -rf docs/api/generated
# the tables of measured results in the pages must match the committed data
# (python docs/_ext/generated.py rewrites them; the Sphinx build checks them too)
.venv/bin/python docs/_ext/generated.py --check
exec .venv/bin/python -m sphinx -W --keep-going -q -b html docs docs/_build/html
