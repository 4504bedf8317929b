"""Measure the per-run costs outside the integration, the fixed terms of ``sweep show``.

Run: ``.venv/bin/python benchmarks/measure_fixed_costs.py [SPEC ...] [--json OUT.json]``
(default ``validation/costs/campaigns/paper-sample-fast.toml``: realization 0 of every
paper condition, method fast; add a spec of short runs, e.g. ``demo``, to separate the
per-run constant from the per-sample term, which the paper's two ``T`` cannot). Runs
every task of each SPEC as a campaign worker does
(:func:`rodfall.sweep.worker.execute_task`'s steps: simulate, record, decimate, write),
timing each step in CPU seconds of this process, and splits a run's CPU time into the
integration (the kernel's own ``cpu_seconds``), the rest of ``simulate`` (the obstacle
field, its cell grid, the initial state, the buffers), the record and the file. It fits
the non-kernel time as ``SETUP + N_obstacles * PER_OBSTACLE + (T / sample_dt) *
PER_SAMPLE`` (non-negative least squares, every run weighted alike) and prints the
coefficients next to :mod:`rodfall.sweep.estimate`'s. CPU time of this process, so a
load elsewhere on the machine changes it less than a wall time (shared caches still do).
"""

from __future__ import annotations

import argparse
import importlib
import json
import tempfile
import time
from pathlib import Path

import numpy as np
from scipy.optimize import nnls

from rodfall import Params, simulate
from rodfall.analysis import run_record
from rodfall.sweep.plan import plan_tasks
from rodfall.sweep.spec import load_spec
from rodfall.sweep.storage import write_run
from rodfall.sweep.worker import decimate

est = importlib.import_module("rodfall.sweep.estimate")  # the package exports a function
ROOT = Path(__file__).resolve().parents[1]


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("specs", nargs="*",
                    default=[str(ROOT / "validation/costs/campaigns/paper-sample-fast.toml")])
    ap.add_argument("--json", type=Path)
    args = ap.parse_args()
    specs = [load_spec(s) for s in args.specs]
    for method in sorted({s.setting(c, "method") for s in specs for c in s.conditions()}):
        simulate(Params(l=30.0, rho_l2=5.0), seed=0, T=0.1, method=method)  # compile
    rows = []
    with tempfile.TemporaryDirectory() as out:
        (Path(out) / "runs").mkdir()
        for task in (t for spec in specs for t in plan_tasks(spec, out)):
            params = Params.from_dict(task.params)
            t0 = time.process_time()
            traj = simulate(params, seed=task.seed, T=task.T, sample_dt=task.sample_dt,
                            method=task.method, vx_std=task.vx_std,  # type: ignore[arg-type]
                            omega_std=task.omega_std, progress=False)
            t1 = time.process_time()
            record = run_record(traj, max_lag=task.max_lag, coarse_dt=task.coarse_dt)
            t2 = time.process_time()
            write_run(task.path, decimate(traj, task.store_dt), record, task.run_id,
                      task.state_point)
            t3 = time.process_time()
            kernel = traj.stats["cpu_seconds"]
            rows.append({"method": task.method, "l": params.l, "rho_l2": params.rho_l2,
                         "mu": params.mu, "n_obstacles": params.n_obstacles, "T": task.T,
                         "samples": task.T / task.sample_dt, "t_end": traj.t_end,
                         "kernel": kernel, "simulate_rest": t1 - t0 - kernel,
                         "record": t2 - t1, "file": t3 - t2})
    fixed = np.array([r["simulate_rest"] + r["record"] + r["file"] for r in rows])
    a = np.c_[np.ones(len(rows)), [r["n_obstacles"] for r in rows],
              [r["samples"] for r in rows]]
    coef, _ = nnls(a, fixed)  # non-negative: a per-run constant of ~10 ms may fit below 0
    model = (est.SETUP_SECONDS, est.PER_OBSTACLE_SECONDS, est.PER_SAMPLE_SECONDS)
    total = {k: float(sum(r[k] for r in rows)) for k in ("kernel", "simulate_rest", "record",
                                                         "file")}
    print(f"{len(rows)} runs of {', '.join(s.name for s in specs)}: CPU seconds "
          + ", ".join(f"{k} {v:.1f}" for k, v in total.items()))
    for name, fitted, now in zip(("SETUP_SECONDS", "PER_OBSTACLE_SECONDS",
                                  "PER_SAMPLE_SECONDS"), coef, model, strict=True):
        print(f"{name:22s} fitted {fitted:9.3g}   estimate.py {now:9.3g}")
    print(f"non-kernel CPU: measured {fixed.sum():.1f} s, fitted {(a @ coef).sum():.1f} s, "
          f"estimate.py's terms {(a @ np.array(model)).sum():.1f} s")
    if args.json:
        args.json.write_text(json.dumps({
            "specs": [s.name for s in specs], "totals_cpu_seconds": total,
            "fit": dict(zip(("SETUP_SECONDS", "PER_OBSTACLE_SECONDS", "PER_SAMPLE_SECONDS"),
                            map(float, coef), strict=True)),
            "runs": rows}, indent=1) + "\n")


if __name__ == "__main__":
    main()
