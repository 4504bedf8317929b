"""Measured run costs of a campaign against ``rodfall sweep show``'s estimate, per condition.

Run: ``.venv/bin/python benchmarks/calibrate_estimate.py CAMPAIGN_DIR [--spec SPEC]
[--json OUT.json]``. Reads every finished run file's kernel seconds (``stats
["wall_seconds"]``), integrated steps and obstacle count, and prints per length the
measured and estimated CPU seconds (the estimate adds the per-run set-up the kernel time
does not include: field, grid, file), the ratio, and the log10 scatter of the per-condition
ratios; with ``--json`` also the per-condition table (the calibration data of
:mod:`rodfall.sweep.estimate`).
"""

from __future__ import annotations

import argparse
import collections
import importlib
import json
import math
from pathlib import Path

import h5py
import numpy as np

from rodfall.sweep import load_campaign
from rodfall.sweep.spec import load_spec

est = importlib.import_module("rodfall.sweep.estimate")  # the package exports a function


def read_runs(folder: Path) -> dict[tuple[float, float], list[dict]]:
    """``{(l, rho_l2): [stats, ...]}`` of the finished run files under ``folder/runs``."""
    out: dict[tuple[float, float], list[dict]] = collections.defaultdict(list)
    for path in sorted((folder / "runs").glob("*.h5")):
        try:
            with h5py.File(path, "r") as h:
                params = json.loads(h.attrs["params"])
                stats = json.loads(h.attrs["stats"])
                stats["t_end"] = float(h.attrs["t_end"])
        except (OSError, KeyError):
            continue
        out[(float(params["l"]), round(float(params["rho_l2"]), 6))].append(stats)
    return out


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("campaign", type=Path)
    ap.add_argument("--spec", help="campaign file or preset (default: the manifest's)")
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    spec = load_spec(args.spec) if args.spec else load_campaign(args.campaign).spec
    runs = read_runs(args.campaign)
    rows = []
    for c in spec.conditions():
        key = (float(c.l), round(float(c.rho_l2), 6))
        if key not in runs:
            continue
        st = runs[key]
        kernel = float(np.mean([s["wall_seconds"] for s in st]))
        setup = est.SETUP_SECONDS + spec.params(c).n_obstacles * est.PER_OBSTACLE_SECONDS
        rows.append({"l": key[0], "rho_l2": key[1], "n": len(st), "kernel_seconds": kernel,
                     "setup_seconds": setup, "estimated_seconds": est.run_seconds(spec, c),
                     "steps_integrated": float(np.mean([s["steps_integrated"] for s in st])),
                     "t_end": float(np.mean([s["t_end"] for s in st]))})
    by_l = collections.defaultdict(list)
    for r in rows:
        by_l[r["l"]].append(r)
    total_m = total_e = 0.0
    print("per realization: measured kernel + estimated field set-up (the records and files")
    print("are not measured per run: compare the campaign's wall time for those)")
    print(f"{'l':>6s} {'conds':>5s} {'measured s':>10s} {'estimated':>10s} {'ratio':>6s}")
    for l, rs in sorted(by_l.items()):
        m = sum(r["kernel_seconds"] + r["setup_seconds"] for r in rs)
        e = sum(r["estimated_seconds"] for r in rs)
        total_m += m
        total_e += e
        print(f"{l:6g} {len(rs):5d} {m:10.1f} {e:10.1f} {e / m:6.2f}")
    ratios = [math.log10(r["estimated_seconds"] / (r["kernel_seconds"] + r["setup_seconds"]))
              for r in rows]
    print(f"all: measured {total_m:.1f} s per realization, estimated {total_e:.1f} s "
          f"({total_e / total_m:.2f}x); per-condition log10 scatter {np.std(ratios):.2f}")
    if args.json:
        args.json.write_text(json.dumps({"campaign": str(args.campaign),
                                         "spec": spec.name, "conditions": rows},
                                        indent=1) + "\n")


if __name__ == "__main__":
    main()
