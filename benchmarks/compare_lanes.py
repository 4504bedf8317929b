"""Two runs of one campaign, one by one and in lanes: identical files, and what lanes saved.

Run the campaign twice on an otherwise idle machine, then compare::

    S=campaigns/paper-sample-exact.toml
    rodfall sweep run $S --out /tmp/s-alone -j 2 --no-progress
    rodfall sweep run $S --out /tmp/s-lanes -j 2 --no-progress --lanes
    .venv/bin/python benchmarks/compare_lanes.py /tmp/s-alone /tmp/s-lanes

Checks that every run file holds the same arrays and records (to the byte), then prints,
per rod length, the kernels' CPU seconds of each session (a lanes run's is its share of
its batch's), ns per integrated step, and the share of the steps the lanes took; and the
sessions' wall times from their manifests.

With ``--common`` the two directories may hold different campaigns (a grid run in lanes
against parts of it run before): only the run files both hold are compared, and the
costs are those of the shared runs.
"""

from __future__ import annotations

import argparse
import collections
import json
import sys
from pathlib import Path

import h5py

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "tests" / "sweep"))
from sweep_helpers import assert_same_runs


def costs(out: Path, names: list[str] | None = None) -> dict[float, collections.Counter]:
    """Per rod length: CPU seconds, integrated steps, lane steps, runs (of ``names``
    only, if given)."""
    by_l: dict[float, collections.Counter] = collections.defaultdict(collections.Counter)
    paths = ((out / "runs").glob("*.h5") if names is None
             else (out / "runs" / n for n in names))
    for path in paths:
        with h5py.File(path, "r") as f:
            stats = json.loads(f.attrs["stats"])
            l = json.loads(f.attrs["params"])["l"]
        c = by_l[l]
        c["cpu"] += stats["cpu_seconds"]
        c["steps"] += stats["steps_integrated"]
        c["lane"] += stats.get("lane_steps", 0)
        c["runs"] += 1
    return by_l


def wall(out: Path) -> float:
    """Wall seconds of the last session."""
    return json.loads((out / "manifest.json").read_text())["sessions"][-1]["wall_seconds"]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("alone", type=Path)
    ap.add_argument("lanes", type=Path)
    ap.add_argument("--common", action="store_true",
                    help="compare only the run files both directories hold")
    args = ap.parse_args()
    if args.common:
        names = sorted({p.name for p in (args.alone / "runs").glob("*.h5")}
                       & {p.name for p in (args.lanes / "runs").glob("*.h5")})
        n = assert_same_runs(args.alone, args.lanes, names)
        a, b = costs(args.alone, names), costs(args.lanes, names)
        print(f"{n} shared run files identical (arrays, records, outcomes)")
    else:
        n = assert_same_runs(args.alone, args.lanes)
        a, b = costs(args.alone), costs(args.lanes)
        print(f"{n} run files identical (arrays, records, outcomes)")
    print(f"{'l':>6} {'runs':>5} {'CPU s alone':>12} {'CPU s lanes':>12} {'ratio':>6} "
          f"{'ns/step alone':>14} {'ns/step lanes':>14} {'in lanes':>9}")
    total = collections.Counter()
    for l in sorted(a):
        x, y = a[l], b[l]
        total.update({"cpu_a": x["cpu"], "cpu_b": y["cpu"], "steps": x["steps"],
                      "lane": y["lane"]})
        print(f"{l:6g} {x['runs']:5d} {x['cpu']:12.1f} {y['cpu']:12.1f} "
              f"{y['cpu'] / x['cpu']:6.2f} {1e9 * x['cpu'] / x['steps']:14.1f} "
              f"{1e9 * y['cpu'] / y['steps']:14.1f} {y['lane'] / y['steps']:9.2f}")
    print(f"{'all':>6} {n:5d} {total['cpu_a']:12.1f} {total['cpu_b']:12.1f} "
          f"{total['cpu_b'] / total['cpu_a']:6.2f} "
          f"{1e9 * total['cpu_a'] / total['steps']:14.1f} "
          f"{1e9 * total['cpu_b'] / total['steps']:14.1f} "
          f"{total['lane'] / total['steps']:9.2f}")
    if not args.common:  # sessions of other campaigns: their walls do not compare
        wa, wb = wall(args.alone), wall(args.lanes)
        print(f"wall: {wa:.1f} s one by one, {wb:.1f} s in lanes ({wb / wa:.2f}x)")


if __name__ == "__main__":
    main()
