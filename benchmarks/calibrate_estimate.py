"""Measured run costs of a campaign against ``rodfall sweep show``'s estimate, per condition.

Run: ``.venv/bin/python benchmarks/calibrate_estimate.py CAMPAIGN [--spec SPEC]
[--json OUT.json]`` (a campaign directory or an export). Reads every finished run's kernel
seconds (its CPU time where recorded, else its wall time), integrated steps and end
time (per ``l, rho_l2, mu``), and prints per length the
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


def _kernel(stats: dict) -> dict:
    """A run's kernel seconds, its CPU time where recorded (a paused or oversubscribed
    worker inflates the wall time only), else its wall time; ``cpu``: which it is."""
    cpu = float(stats.get("cpu_seconds", math.nan))
    if math.isfinite(cpu):
        return {"kernel_seconds": cpu, "cpu": True}
    return {"kernel_seconds": float(stats["wall_seconds"]), "cpu": False}


def read_runs(source: Path) -> dict[tuple[float, float, float], list[dict]]:
    """``{(l, rho_l2, mu): [stats, ...]}`` of the finished runs of a campaign directory
    (its run files) or of an export (its ``/runs`` cost columns and records); each stats
    dict has ``kernel_seconds``, ``steps_integrated``, ``t_end`` and ``cpu`` (whether the
    kernel seconds are CPU seconds)."""
    out: dict[tuple[float, float, float], list[dict]] = collections.defaultdict(list)
    if source.is_file():
        with h5py.File(source, "r") as h:
            runs, rec = h["runs"], h["records"]
            if "cpu_seconds" not in runs:
                raise SystemExit(f"{source}: an export from before runs' costs were kept")
            cols = {k: runs[k][()] for k in ("l", "rho_l2", "mu", "cpu_seconds",
                                             "wall_seconds", "steps_integrated")}
            for row, t_end in zip(rec["run"][()], rec["t_end"][()], strict=True):
                stats = {k: float(v[row]) for k, v in cols.items()}
                if stats["steps_integrated"] < 0:
                    continue  # a run whose file did not say
                key = (stats["l"], round(stats["rho_l2"], 6), stats["mu"])
                out[key].append({**_kernel(stats), "t_end": float(t_end),
                                 "steps_integrated": stats["steps_integrated"]})
        return out
    for path in sorted((source / "runs").glob("*.h5")):
        try:
            with h5py.File(path, "r") as h:
                params = json.loads(h.attrs["params"])
                stats = json.loads(h.attrs["stats"])
                t_end = float(h.attrs["t_end"])
        except (OSError, KeyError):
            continue
        key = (float(params["l"]), round(float(params["rho_l2"]), 6), float(params["mu"]))
        out[key].append({**_kernel(stats), "t_end": t_end,
                         "steps_integrated": float(stats["steps_integrated"])})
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
        key = (float(c.l), round(float(c.rho_l2), 6), float(c.mu))
        if key not in runs:
            continue
        st = runs[key]
        kernel = float(np.mean([s["kernel_seconds"] for s in st]))
        setup = est.SETUP_SECONDS + spec.params(c).n_obstacles * est.PER_OBSTACLE_SECONDS
        rows.append({"l": key[0], "rho_l2": key[1], "mu": key[2], "n": len(st),
                     "kernel_seconds": kernel,
                     "setup_seconds": setup, "estimated_seconds": est.run_seconds(spec, c),
                     "steps_integrated": float(np.mean([s["steps_integrated"] for s in st])),
                     "t_end": float(np.mean([s["t_end"] for s in st])),
                     "T": spec.params(c).run_time, "dt": spec.params(c).dt,
                     "cpu": all(s["cpu"] for s in st)})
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
