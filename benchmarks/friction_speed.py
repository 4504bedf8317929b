"""Wall time of the exact and fast methods with friction, same seeds, side by side.

Run: ``.venv/bin/python benchmarks/friction_speed.py [--mu 0.3] [--T 500] [--seeds 4]
[--json OUT]``. For each condition (issue 14's two: ``l/d = 100, 300`` at ``rho l^2 =
30``) every seed runs exact then fast in this one process (compiled first), so a load
that drifts affects both alike; prints the wall and integrated-step ratios exact/fast.
"""

from __future__ import annotations

import argparse
import json

import rodfall

CONDITIONS = [(100.0, 30.0), (300.0, 30.0)]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--mu", type=float, default=0.3)
    ap.add_argument("--T", type=float, default=500.0)
    ap.add_argument("--seeds", type=int, default=4, help="seeds 1..N")
    ap.add_argument("--json", help="write the results here")
    args = ap.parse_args()
    for method in ("exact", "fast"):  # compile
        rodfall.simulate(rodfall.Params(l=30.0, rho_l2=5.0, mu=args.mu), seed=0, T=0.1,
                         method=method)
    results = {}
    for l, rho_l2 in CONDITIONS:
        wall = {"exact": 0.0, "fast": 0.0}
        steps = {"exact": 0, "fast": 0}
        for seed in range(1, args.seeds + 1):
            for method in ("exact", "fast"):
                traj = rodfall.simulate(rodfall.Params(l=l, rho_l2=rho_l2, mu=args.mu),
                                        seed=seed, T=args.T, method=method)
                wall[method] += traj.stats["wall_seconds"]
                steps[method] += traj.stats["steps_integrated"]
        row = {"exact_s": round(wall["exact"], 3), "fast_s": round(wall["fast"], 3),
               "wall exact/fast": round(wall["exact"] / wall["fast"], 1),
               "steps exact/fast": round(steps["exact"] / steps["fast"], 1)}
        results[f"({l:g}, {rho_l2:g})"] = row
        print(f"l = {l:g}, rho l^2 = {rho_l2:g}: {row}", flush=True)
    if args.json:
        with open(args.json, "w") as f:
            json.dump({"what": f"mu = {args.mu}, T = {args.T:g}, seeds 1-{args.seeds}, exact "
                       "and fast alternately in one process",
                       "algorithm_versions": {m: rodfall.ALGORITHM_VERSIONS[m]
                                              for m in ("exact", "fast")},
                       "results": results}, f, indent=1)


if __name__ == "__main__":
    main()
