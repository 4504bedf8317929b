"""Statistical validation of ``method="fast"`` against the exact method, with wall ratios.

Run: ``.venv/bin/python benchmarks/validate_fast.py [--T 300] [--realizations 32]
[--first-seed 0] [--conditions 30:5,100:30] [--workers 2] [--out validate_fast.json]``.
For each condition, the same seeds run with both methods; the script prints the plateau
speed (70% rule, paper definition) of each with its standard error and their difference
in combined standard errors, ``tau_rot`` of each with its error, the trapped counts and
mean trapping distances with their z, and the wall-time and integrated-step ratios
exact/fast (summed over the realizations, measured side by side in one run).
"""

from __future__ import annotations

import argparse
import json
import math
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

import numpy as np
from scipy.stats import ks_2samp

import rodfall
from rodfall.analysis import run_record, summarize_condition
from rodfall.analysis.agreement import paired_test, paired_trapping
from rodfall.methods import ALGORITHM_VERSIONS

LENGTHS = (30.0, 100.0, 300.0)
DENSITIES = (0.1, 1.0, 5.0, 30.0)  # plus the densest allowed, rho d l = 1


def conditions(selected: str | None = None) -> list[tuple[float, float]]:
    """The validation grid, or the ``l:rho_l2`` pairs of ``selected`` (comma-separated)."""
    if selected:
        return [tuple(float(v) for v in pair.split(":")) for pair in selected.split(",")]
    return [(l, r) for l in LENGTHS for r in sorted({*DENSITIES, l})]


def _one(job: tuple[float, float, str, int, float, float]) -> tuple[tuple, dict, float, dict]:
    l, rho_l2, method, seed, T, mu = job
    traj = rodfall.simulate(rodfall.Params(l=l, rho_l2=rho_l2, mu=mu), seed=seed, T=T,
                            sample_dt=0.01, method=method)
    record = run_record(traj, max_lag=T / 2)
    stats = {**traj.stats, "final_vbar": traj.fall_distance / traj.t_end}
    return (l, rho_l2, method), record, traj.stats["wall_seconds"], stats


def _earlier_exact(args: argparse.Namespace) -> dict[tuple[float, float], dict]:
    """The exact summaries of an earlier output, checked to be of the same runs."""
    doc = json.loads(args.exact_from.read_text())
    for key in ("T", "mu", "realizations", "first_seed"):
        if doc.get(key, 0.0) != getattr(args, key):  # outputs before friction lack "mu"
            raise SystemExit(f"{args.exact_from}: {key} = {doc.get(key, 0.0)}, "
                             f"not {getattr(args, key)}")
    nan = float("nan")
    out = {}
    for row in doc["rows"]:
        exact = {k: (nan if v is None else v) for k, v in row["exact"].items()}
        out[(float(row["l"]), float(row["rho_l2"]))] = {
            "exact": exact, "wall_ratio": row["wall_ratio"],
            "trapped_exact_by_seed": row.get("trapped_exact_by_seed")}  # older: none
    missing = [c for c in conditions(args.conditions) if c not in out]
    if missing:
        raise SystemExit(f"{args.exact_from} lacks the conditions {missing}")
    return out


def _z(a: float, sa: float, b: float, sb: float) -> float:
    se = math.hypot(sa, sb)
    return abs(a - b) / se if se > 0 else math.nan


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--T", type=float, default=300.0)
    ap.add_argument("--realizations", type=int, default=32)
    ap.add_argument("--first-seed", type=int, default=0)
    ap.add_argument("--conditions", default=None, help="l:rho_l2 pairs, comma-separated")
    ap.add_argument("--mu", type=float, default=0.0, help="friction coefficient (End Matter)")
    ap.add_argument("--workers", type=int, default=2)
    ap.add_argument("--out", default="validate_fast.json")
    ap.add_argument("--exact-from", type=Path, default=None,
                    help="reuse the exact side of an earlier output of this script (same "
                         "conditions, T, mu and seeds; the exact method's algorithm version "
                         "must not have changed): only the fast runs are made")
    args = ap.parse_args()
    grid = conditions(args.conditions)
    seeds = range(args.first_seed, args.first_seed + args.realizations)
    earlier = _earlier_exact(args) if args.exact_from else None
    methods = ("fast",) if earlier else ("exact", "fast")
    jobs = [(l, r, m, s, args.T, args.mu) for l, r in grid for m in methods for s in seeds]
    records: dict[tuple, list] = {}
    wall: dict[tuple, float] = {}
    steps: dict[tuple, int] = {}
    final: dict[tuple, list] = {}
    with ProcessPoolExecutor(args.workers) as pool:
        for key, record, seconds, stats in pool.map(_one, jobs, chunksize=4):
            records.setdefault(key, []).append(record)
            wall[key] = wall.get(key, 0.0) + seconds
            steps[key] = steps.get(key, 0) + stats["steps_integrated"]
            final.setdefault(key, []).append(stats["final_vbar"])
    rows = []
    print(f"T = {args.T:g}, mu = {args.mu:g}, {args.realizations} realizations per condition "
          f"and method")
    print(f"{'l':>5} {'rho_l2':>6} | {'v exact':>14} {'v fast':>14} {'z':>5} | "
          f"{'tau exact':>12} {'tau fast':>12} {'rel':>6} | {'traps e/f':>9} {'z':>5} | "
          f"{'y_trap exact':>14} {'y_trap fast':>14} {'z':>5} | {'wall e/f':>8} "
          f"{'steps e/f':>9}")
    for l, r in grid:
        if earlier:
            e = earlier[(l, r)]["exact"]
            wall[(l, r, "exact")] = earlier[(l, r)]["wall_ratio"] * wall[(l, r, "fast")]
            steps[(l, r, "exact")] = 0
        else:
            e = summarize_condition(records[(l, r, "exact")], t_max=args.T,
                                    max_lag=args.T / 2)
        f = summarize_condition(records[(l, r, "fast")], t_max=args.T, max_lag=args.T / 2)
        n = args.realizations
        pooled = (e["n_trapped"] + f["n_trapped"]) / (2 * n)
        trap_se = math.sqrt(2 * pooled * (1 - pooled) / n)
        row = {
            "l": l, "rho_l2": r, "exact": e, "fast": f,
            "z_plateau": _z(e["plateau_speed"], e["plateau_speed_se"],
                            f["plateau_speed"], f["plateau_speed_se"]),
            "tau_rel": abs(f["tau_rot"] - e["tau_rot"]) / e["tau_rot"],
            "z_trapped": (abs(e["n_trapped"] - f["n_trapped"]) / n / trap_se
                          if trap_se > 0 else 0.0),
            "z_y_trap": _z(e["y_trap_mean"], e["y_trap_se"], f["y_trap_mean"], f["y_trap_se"]),
            "wall_ratio": wall[(l, r, "exact")] / max(wall[(l, r, "fast")], 1e-9),
            "steps_ratio": steps[(l, r, "exact")] / max(steps[(l, r, "fast")], 1),
            # two-sample KS on the mean descent speed over each run (heavy-tailed ensembles)
            "ks_p_final_vbar": (math.nan if earlier else float(ks_2samp(
                final[(l, r, "exact")], final[(l, r, "fast")]).pvalue)),
        }
        if earlier:  # the exact wall is not measured here: time the earlier ratio says
            row["wall_ratio"] = math.nan
        # trapping paired by seed (both methods run each seed in the same field)
        row["trapped_fast_by_seed"] = [bool(x["trapped"]) for x in records[(l, r, "fast")]]
        row["trapped_exact_by_seed"] = (earlier[(l, r)].get("trapped_exact_by_seed")
                                        if earlier else
                                        [bool(x["trapped"]) for x in records[(l, r, "exact")]])
        if row["trapped_exact_by_seed"] is not None:
            row.update(paired_trapping(seeds, row["trapped_exact_by_seed"], seeds,
                                       row["trapped_fast_by_seed"]))
            row["z_paired"], row["p_paired"] = paired_test(row["trapped_a_only"],
                                                           row["trapped_b_only"])
        rows.append(row)
        print(f"{l:5g} {r:6g} | {e['plateau_speed']:7.3f}±{e['plateau_speed_se']:<6.3f}"
              f"{f['plateau_speed']:7.3f}±{f['plateau_speed_se']:<6.3f} "
              f"{row['z_plateau']:5.2f} | {e['tau_rot']:6.3g}±{e['tau_rot_err']:<5.2g}"
              f"{f['tau_rot']:6.3g}±{f['tau_rot_err']:<5.2g} {row['tau_rel']:6.1%} | "
              f"{e['n_trapped']:4d}/{f['n_trapped']:<4d} {row['z_trapped']:5.2f} | "
              f"{e['y_trap_mean']:7.3g}±{e['y_trap_se']:<6.2g}"
              f"{f['y_trap_mean']:7.3g}±{f['y_trap_se']:<6.2g} {row['z_y_trap']:5.2f} | "
              f"{row['wall_ratio']:8.1f} {row['steps_ratio']:9.1f} "
              f"KS p {row['ks_p_final_vbar']:.2f}"
              + (f" | trapped exact/fast only {row['trapped_a_only']}/"
                 f"{row['trapped_b_only']} (McNemar p {row['p_paired']:.2g})"
                 if "p_paired" in row else ""))
    total_e = sum(wall[k] for k in wall if k[2] == "exact")
    total_f = sum(wall[k] for k in wall if k[2] == "fast")
    if earlier:
        print(f"all conditions: fast {total_f:.1f} s (exact side from {args.exact_from})")
    else:
        print(f"all conditions: exact {total_e:.1f} s, fast {total_f:.1f} s, "
              f"ratio {total_e / total_f:.1f}")

    def clean(value):
        if isinstance(value, dict):
            return {k: clean(v) for k, v in value.items()}
        if isinstance(value, float | np.floating):
            return None if not math.isfinite(value) else float(value)
        if isinstance(value, np.integer):
            return int(value)
        return value

    with open(args.out, "w") as fh:
        json.dump({"T": args.T, "mu": args.mu, "realizations": args.realizations,
                   "first_seed": args.first_seed, "fast_version": ALGORITHM_VERSIONS["fast"],
                   "exact_from": str(args.exact_from) if earlier else None,
                   "rows": [clean(r) for r in rows]}, fh, indent=1)


if __name__ == "__main__":
    main()
