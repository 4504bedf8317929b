"""Size of `rodfall sweep export` for the paper grid, on a synthetic campaign directory.

Builds the `paper` preset's 4768 planned runs without simulating them: every run file
holds a record computed by :func:`rodfall.analysis.run_record` from a synthetic,
untrapped random-walk trajectory of the full length (T = 5000, or 10000 at l = 10000;
sample_dt = 0.01), each realization with its own random numbers, so the records have
their real shapes and incompressible mantissas (an upper side: real dense runs trap
and have shorter records). The stored trajectory is the real length too
(store_dt = 1). Then exports it (default: thinned vbar_y outside Fig. 2's conditions;
and ``--full-records``) and prints the sizes.

    .venv/bin/python benchmarks/export_size.py --out /tmp/paper-synthetic [--conditions N]
"""

from __future__ import annotations

import argparse
import time
from dataclasses import replace
from pathlib import Path

import numpy as np

from rodfall import Params, Trajectory
from rodfall.analysis import run_record
from rodfall.methods import algorithm_version
from rodfall.sweep import load_spec, plan_tasks
from rodfall.sweep.execute import _manifest
from rodfall.sweep.export import export_campaign
from rodfall.sweep.storage import write_manifest, write_run


def synthetic(params: Params, T: float, rng: np.random.Generator, dt: float) -> Trajectory:
    n = round(T / dt) + 1
    t = np.arange(n) * dt
    y = -np.cumsum(rng.normal(0.1, 1.0, n)) * dt * 5
    theta = np.cumsum(rng.normal(0.0, 0.05, n))
    z = np.zeros(n)
    return Trajectory(t=t, x=z, y=y, theta=theta, vx=z, vy=z, omega=z,
                      n_contacts=np.zeros(n, dtype=np.int64), trapped=False,
                      t_trap=np.nan, y_trap=np.nan, params=params, seed=0, sample_dt=dt,
                      t_end=float(t[-1]), final_state=np.array([0, y[-1], theta[-1], 0, 0, 0.]),
                      stats={"method": "exact"}, version="synthetic",
                      algorithm_version=algorithm_version("exact"))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--out", type=Path, default=Path("/tmp/paper-synthetic"))
    ap.add_argument("--conditions", type=int, default=None, help="only the first N")
    args = ap.parse_args()
    spec = load_spec("paper")
    out = args.out
    (out / "runs").mkdir(parents=True, exist_ok=True)
    tasks = plan_tasks(spec, out)
    if args.conditions:
        keep = {tuple(c) for c in spec.conditions()[:args.conditions]}
        tasks = [t for t in tasks if tuple(t.point[:3]) in keep]
    write_manifest(out, _manifest(spec, plan_tasks(spec, out), {}, out))
    rng = np.random.default_rng(0)
    start = time.perf_counter()
    for i, task in enumerate(tasks):
        if Path(task.path).exists():
            continue
        params = Params.from_dict(task.params)
        traj = synthetic(params, task.T, rng, task.sample_dt)
        record = run_record(traj, max_lag=task.max_lag, coarse_dt=task.coarse_dt)
        step = round(task.store_dt / task.sample_dt)
        stored = replace(traj, **{k: getattr(traj, k)[::step] for k in
                                  ("t", "x", "y", "theta", "vx", "vy", "omega", "n_contacts")},
                         sample_dt=task.store_dt)
        write_run(task.path, stored, record, task.run_id, task.state_point)
        if i % 500 == 0:
            print(f"{i}/{len(tasks)} run files ({time.perf_counter() - start:.0f} s)", flush=True)
    runs_bytes = sum(p.stat().st_size for p in (out / "runs").glob("*.h5"))
    print(f"run files: {len(tasks)}, {runs_bytes / 1e6:.1f} MB")
    for full in (False, True):
        t0 = time.perf_counter()
        rep = export_campaign(out, out.with_name(out.name + ("-full" if full else "") + ".h5"),
                              full_records=full)
        print(f"export{' --full-records' if full else ''}: {rep.bytes / 1e6:.2f} MB, "
              f"{rep.records} records, {rep.trajectories} trajectories, {rep.thinned} thinned, "
              f"{time.perf_counter() - t0:.1f} s")


if __name__ == "__main__":
    main()
