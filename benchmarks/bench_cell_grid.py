"""Time and peak memory of the cell grid's build (``ObstacleField``) for the paper's fields.

Each source tree given is timed in its own fresh process (so the peak resident size it
reports is that build's), the trees alternating repeat by repeat; the grids of the
first tree are checked identical to every other's. Fields: uniform points in the box of
``l/d = 10000`` (``L = 100 l``) at the paper's ``rho l^2 = 500`` (five million
obstacles) and 158, and ``l/d = 1000`` at 158 (1.6 million).

    .venv/bin/python benchmarks/bench_cell_grid.py SRC [SRC ...] [--repeats 5]

``SRC``: a tree's ``src`` directory (``git worktree add /tmp/old REV``; ``src`` for this
one).
"""

from __future__ import annotations

import argparse
import json
import subprocess
import sys

FIELDS = [(10000.0, 500.0), (10000.0, 158.113883008), (1000.0, 158.113883008)]

_CHILD = """
import hashlib, json, math, resource, sys, time
sys.path.insert(0, sys.argv[1])
import numpy as np
from rodfall._kernels.neighbors import build_cell_grid
l, rho_l2 = float(sys.argv[2]), float(sys.argv[3])
box = 100.0 * l
n = round(rho_l2 * 1e4)
xy = np.random.default_rng(1).uniform(0.0, box, (n, 2))
n_cells = max(4, min(int(math.sqrt(n)), 1 << 15))
build_cell_grid(np.zeros((4, 2)), 4.0, 4)  # compiled (or loaded from the cache)
before = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
start = time.perf_counter()
grid = build_cell_grid(xy, box, n_cells)
seconds = time.perf_counter() - start
rise = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss - before
digest = hashlib.sha256(b"".join(a.tobytes() for a in grid)).hexdigest()[:12]
print(json.dumps({"seconds": seconds, "rise_mib": rise / 1024, "digest": digest,
                  "outputs_mib": sum(a.nbytes for a in grid) / 2**20}))
"""


def _build(src: str, l: float, rho_l2: float) -> dict[str, float | str]:
    out = subprocess.run([sys.executable, "-c", _CHILD, src, str(l), str(rho_l2)],
                         check=True, capture_output=True, text=True).stdout
    return json.loads(out.strip().splitlines()[-1])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("src", nargs="+", help="src directories of the trees to compare")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    for l, rho_l2 in FIELDS:
        n = round(rho_l2 * 1e4)
        results: dict[str, list[dict[str, float | str]]] = {s: [] for s in args.src}
        for _ in range(args.repeats):
            for src in args.src:
                results[src].append(_build(src, l, rho_l2))
        first = results[args.src[0]][0]["digest"]
        for src, runs in results.items():
            best = min(float(r["seconds"]) for r in runs)
            rise = max(float(r["rise_mib"]) for r in runs)
            same = all(r["digest"] == first for r in runs)
            print(f"l/d = {l:g}, rho l^2 = {rho_l2:.4g} ({n / 1e6:.2f} M obstacles), {src}: "
                  f"{best * 1e3:6.1f} ms ({best / n * 1e9:.0f} ns each), peak rise "
                  f"{rise:.0f} MiB (outputs {float(runs[0]['outputs_mib']):.0f} MiB)"
                  f"{'' if same else ', GRID DIFFERS'}", flush=True)


if __name__ == "__main__":
    main()
