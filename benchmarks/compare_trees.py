"""Wall time of two source trees of rodfall side by side in one process.

Run: ``.venv/bin/python benchmarks/compare_trees.py OLD_SRC [--repeats 5]`` where
``OLD_SRC`` is the ``src`` directory of another checkout (``git worktree add /tmp/old
REV``). The old package is imported under the name ``rodfall_old`` (its imports are
relative), both are compiled once, then every case runs alternately old, new, old, new
... and the best of the repeats is compared, so a load that drifts during the run affects
both alike. Prints new/old per case and in total; the samples of each case are compared
too (identical checksums unless the change was meant to move trajectories).
"""

from __future__ import annotations

import argparse
import hashlib
import shutil
import sys
import tempfile
from pathlib import Path

import numpy as np

import rodfall

CASES = [
    ("fast", {"l": 100.0, "rho_l2": 100.0}, 2, 100.0),
    ("fast", {"l": 30.0, "rho_l2": 30.0}, 5, 200.0),
    ("fast", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 50.0),
    ("exact", {"l": 30.0, "rho_l2": 30.0, "mu": 0.3}, 5, 20.0),
    ("exact", {"l": 30.0, "rho_l2": 30.0}, 1, 300.0),
    ("fast", {"l": 1000.0, "rho_l2": 50.0}, 1, 200.0),
    ("exact", {"l": 100.0, "rho_l2": 30.0}, 1, 100.0),
    ("exact", {"l": 300.0, "rho_l2": 30.0}, 2, 100.0),
    ("verlet", {"l": 30.0, "rho_l2": 5.0}, 3, 5.0),
    ("verlet", {"l": 100.0, "rho_l2": 30.0}, 1, 5.0),
]


def _digest(traj) -> str:  # type: ignore[no-untyped-def]
    h = hashlib.sha256()
    for a in (traj.x, traj.y, traj.theta, traj.vx, traj.vy, traj.omega):
        h.update(np.ascontiguousarray(a).tobytes())
    return h.hexdigest()[:12]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("old_src", type=Path, help="the src/ directory of the other tree")
    ap.add_argument("--repeats", type=int, default=5)
    args = ap.parse_args()
    tmp = Path(tempfile.mkdtemp())
    shutil.copytree(args.old_src / "rodfall", tmp / "rodfall_old")
    sys.path.insert(0, str(tmp))
    import rodfall_old  # type: ignore[import-not-found]

    trees = (("old", rodfall_old), ("new", rodfall))
    for _, mod in trees:  # compile (or load the cache) before timing
        for method in ("exact", "fast", "verlet"):
            for mu in (0.0, 0.3):
                mod.simulate(mod.Params(l=30.0, rho_l2=5.0, mu=mu), seed=1, T=1.0,
                             method=method)
    total = {"old": 0.0, "new": 0.0}
    for method, fields, seed, T in CASES:
        walls: dict[str, list[float]] = {"old": [], "new": []}
        digests = {}
        for _ in range(args.repeats):
            for name, mod in trees:
                traj = mod.simulate(mod.Params(**fields), seed=seed, T=T, method=method)
                walls[name].append(traj.stats["wall_seconds"])
                digests[name] = _digest(traj)
        old, new = min(walls["old"]), min(walls["new"])
        total["old"] += old
        total["new"] += new
        same = "same samples" if digests["old"] == digests["new"] else "samples differ"
        print(f"{method:6s} {fields!s:42s} old {old:8.4f} s  new {new:8.4f} s  "
              f"new/old {new / old:5.2f}  ({same})", flush=True)
    print(f"total: old {total['old']:.3f} s, new {total['new']:.3f} s, "
          f"new/old {total['new'] / total['old']:.3f}")


if __name__ == "__main__":
    main()
