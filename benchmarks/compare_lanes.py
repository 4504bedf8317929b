"""Two runs of one campaign, one by one and in lanes: identical files, and what lanes saved.

Run the campaign twice on an otherwise idle machine, then compare::

    S=validation/costs/campaigns/paper-sample-exact.toml
    rodfall sweep run $S --out /tmp/s-alone -j 2 --no-progress
    rodfall sweep run $S --out /tmp/s-lanes -j 2 --no-progress --lanes
    .venv/bin/python benchmarks/compare_lanes.py /tmp/s-alone /tmp/s-lanes

Checks that every run file holds the same arrays and records (to the byte), then prints,
per rod length, the kernels' CPU seconds of each way of running (a lanes run's is its
share of its batch's), ns per integrated step, and the share of the steps the lanes took;
and the campaigns' wall times from their manifests (all sessions). ``--names`` labels the
two ways (two batchings of ``--lanes``, say).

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
    """Wall seconds of all the campaign's sessions (a paused one and its resumes)."""
    sessions = json.loads((out / "manifest.json").read_text())["sessions"]
    return sum(s["wall_seconds"] for s in sessions)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("alone", type=Path)
    ap.add_argument("lanes", type=Path)
    ap.add_argument("--common", action="store_true",
                    help="compare only the run files both directories hold")
    ap.add_argument("--names", nargs=2, default=["alone", "lanes"], metavar=("A", "B"),
                    help="what to call the two ways of running (two batchings, say)")
    args = ap.parse_args()
    na, nb = args.names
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
    print(f"{'l':>6} {'runs':>5} {'CPU s ' + na:>12} {'CPU s ' + nb:>12} {'ratio':>6} "
          f"{'ns/step ' + na:>14} {'ns/step ' + nb:>14} {'lanes ' + na:>9} {'lanes ' + nb:>9}")

    def row(label: str, x: collections.Counter, y: collections.Counter) -> None:
        print(f"{label:>6} {x['runs']:5d} {x['cpu']:12.1f} {y['cpu']:12.1f} "
              f"{y['cpu'] / x['cpu']:6.2f} {1e9 * x['cpu'] / x['steps']:14.1f} "
              f"{1e9 * y['cpu'] / y['steps']:14.1f} {x['lane'] / x['steps']:9.2f} "
              f"{y['lane'] / y['steps']:9.2f}")

    for l in sorted(a):
        row(f"{l:g}", a[l], b[l])
    row("all", sum(a.values(), collections.Counter()), sum(b.values(), collections.Counter()))
    if not args.common:  # sessions of other campaigns: their walls do not compare
        wa, wb = wall(args.alone), wall(args.lanes)
        print(f"wall: {wa:.1f} s {na}, {wb:.1f} s {nb} ({wb / wa:.2f}x)")


if __name__ == "__main__":
    main()
