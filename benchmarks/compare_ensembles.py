"""One condition, many seeds, exact vs fast: distributions rather than 32-seed summaries.

Run: ``.venv/bin/python benchmarks/compare_ensembles.py --l 30 --rho-l2 30
[--seeds 128] [--T 500] [--workers 2]``. Prints, per method, the final cumulative
descent speed ``vbar_y(T)`` of the untrapped runs (mean, standard error, median, means
of blocks of 32 seeds), the two-sample KS test and the paired difference, the trapped
count and median trapping time, the ensemble ``C(t)`` at fixed lags with standard
errors, and ``tau_rot``. The README's fast-method section quotes its output for
``(30, 5)`` and ``(30, 30)`` with 128 seeds and ``(100, 30)`` with 96.
"""

from __future__ import annotations

import argparse
from concurrent.futures import ProcessPoolExecutor

import numpy as np
from scipy import stats

import rodfall
from rodfall.analysis import run_record
from rodfall.analysis.rotation import ensemble_orientation_correlation, tau_rot

LAGS = (1, 3, 10, 30, 60, 100, 150)
METHODS = ("exact", "fast")


def _one(job: tuple[float, float, float, str, int]) -> tuple[str, float, float, dict]:
    l, rho_l2, T, method, seed = job
    traj = rodfall.simulate(rodfall.Params(l=l, rho_l2=rho_l2), seed=seed, T=T, method=method)
    vbar = np.nan if traj.trapped else -(traj.y[-1] - traj.y[0]) / T
    t_trap = traj.t_trap if traj.trapped else np.inf
    return method, vbar, t_trap, run_record(traj, max_lag=T / 2)


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--l", type=float, required=True)
    ap.add_argument("--rho-l2", type=float, required=True)
    ap.add_argument("--seeds", type=int, default=128)
    ap.add_argument("--T", type=float, default=500.0)
    ap.add_argument("--workers", type=int, default=2)
    args = ap.parse_args()
    jobs = [(args.l, args.rho_l2, args.T, m, s) for s in range(args.seeds) for m in METHODS]
    with ProcessPoolExecutor(args.workers) as pool:
        results = list(pool.map(_one, jobs, chunksize=4))
    vbar = {m: np.array([r[1] for r in results if r[0] == m]) for m in METHODS}
    print(f"l = {args.l:g}, rho l^2 = {args.rho_l2:g}, T = {args.T:g}, {args.seeds} seeds")
    for m in METHODS:
        v = vbar[m]
        ok = v[np.isfinite(v)]
        t_trap = np.array([r[2] for r in results if r[0] == m])
        blocks = [round(float(np.nanmean(v[i:i + 32])), 3) for i in range(0, len(v), 32)]
        print(f"{m:5s} vbar_y(T) {ok.mean():.3f} +- {ok.std(ddof=1) / np.sqrt(ok.size):.3f} "
              f"(median {np.median(ok):.3f}; blocks of 32: {blocks}); trapped "
              f"{np.isfinite(t_trap).sum()}, median t_trap {np.median(t_trap):.4g}")
    e, f = vbar["exact"], vbar["fast"]
    ks = stats.ks_2samp(e[np.isfinite(e)], f[np.isfinite(f)])
    d = (e - f)[np.isfinite(e - f)]
    print(f"KS p = {ks.pvalue:.3g}; paired difference {d.mean():.3f} +- "
          f"{d.std(ddof=1) / np.sqrt(d.size):.3f}" if d.size > 1 else f"KS p = {ks.pvalue:.3g}")
    for m in METHODS:
        ens = ensemble_orientation_correlation(
            [(r[3]["lags"], r[3]["C"]) for r in results if r[0] == m])
        cells = []
        for lag in (lag for lag in LAGS if lag <= args.T / 2):
            i = int(np.argmin(abs(ens.lags - lag)))
            cells.append(f"C({ens.lags[i]:.3g}) = {ens.C[i]:.3f} +- {ens.se[i]:.3f}")
        tau = tau_rot(ens.lags, ens.C, ens.se, max_lag=args.T / 2)
        print(f"{m:5s} tau_rot {tau.tau:.4g} +- {tau.err:.2g} | " + "  ".join(cells))


if __name__ == "__main__":
    main()
