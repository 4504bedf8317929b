"""Rods at rest on obstacles with friction: the chatter that kept exact 1 from trapping them.

At ``l/d = 10000``, ``mu = 1`` some rods come to rest on two obstacles and stay there. In
exact 1 (and verlet 1) the paper's trapping rule (speed ``[|v|^2 + ((l + d) omega /
2)^2]^(1/2) < 1e-5`` for 0.5 in contact) never held for them: the axis lagged ``theta`` at
rest and snapped to it every 4096 steps, and each snap kicked the rod to 1.2-3x the
threshold for a few hundred dt, ~1% of the time (CHANGELOG, exact 2). The fast method's
long steps resynchronise the axis every step and trapped these rods within 0.5. This
script reruns some of the chase's seeds with the exact method at three time steps (the
bursts did not depend on ``dt``) and with the fast method.

Run: ``.venv/bin/python benchmarks/rest_chatter.py [--out FILE]`` (~4 CPU-min). Results:
``benchmarks/results/rest_chatter_l10000_mu1_exact1.txt`` (exact 1, fast 8) and
``rest_chatter_l10000_mu1.txt`` (the installed versions). For each run: its trapping
time, the windows of 5 time units in which the rod is in contact with a median speed
below the threshold ("at rest") and not yet trapped, their peak speed and the fraction
of samples above the threshold (medians over the windows); ``sample_dt = 1e-4``, so
the peaks are lower bounds.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import rodfall
from rodfall.sweep import load_campaign

CHASE = Path(__file__).parent / "results" / "chase-friction-l10000-rho34-mu1.0-exact.h5"
L, RHO_L2, MU = 10000.0, 34.0646034529, 1.0
TRAP_SPEED = 1e-5
WINDOW = 5.0


def rest_windows(traj: rodfall.Trajectory) -> tuple[int, float, float]:
    """Windows at rest, the median of their peak speeds, and of their fraction above
    the trapping threshold."""
    arm = 0.5 * (traj.params.l + traj.params.d)
    speed = np.sqrt(traj.vx ** 2 + traj.vy ** 2 + (arm * traj.omega) ** 2)
    peaks, above = [], []
    for start in np.arange(0.0, traj.t[-1], WINDOW):
        m = (traj.t >= start) & (traj.t < start + WINDOW)
        if m.any() and traj.n_contacts[m].min() > 0 and np.median(speed[m]) < TRAP_SPEED:
            peaks.append(speed[m].max())
            above.append(float(np.mean(speed[m] > TRAP_SPEED)))
    if not peaks:
        return 0, float("nan"), float("nan")
    return len(peaks), float(np.median(peaks)), float(np.median(above))


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--realizations", type=int, nargs="+", default=[1, 16, 20, 29])
    ap.add_argument("--T", type=float, default=250.0)
    ap.add_argument("--out", type=Path)
    args = ap.parse_args()
    records = load_campaign(CHASE).records(L, RHO_L2, mu=MU)
    seeds = {r["realization"]: int(r["seed"]) for r in records}
    campaign = {r["realization"]: r["t_trap"] for r in records}
    lines = [f"# exact {rodfall.ALGORITHM_VERSIONS['exact']}, fast "
             f"{rodfall.ALGORITHM_VERSIONS['fast']}: rest chatter at (l/d, rho l^2, mu) = "
             f"({L:g}, {RHO_L2:.3g}, {MU:g}), T = {args.T:g}; t_trap of the chase campaign "
             "(exact 1, sample_dt 0.01) beside each",
             "realization method dt t_trap rest_windows peak_speed frac_above wall_s"]
    print(lines[0])
    for real in args.realizations:
        for method, dt in (("exact", 2e-6), ("exact", 1e-6), ("exact", 5e-7), ("fast", 1e-6)):
            params = rodfall.Params(l=L, rho_l2=RHO_L2, mu=MU, dt=dt)
            start = time.perf_counter()
            traj = rodfall.simulate(params, seeds[real], T=args.T, method=method,
                                    sample_dt=2e-4 if dt > 1e-6 else 1e-4)
            n, peak, above = rest_windows(traj)
            line = (f"{real:3d} {method:5s} {dt:.1e} {traj.t_trap:8.1f} {n:3d} {peak:.2e} "
                    f"{above:.4f} {time.perf_counter() - start:5.1f}"
                    + (f"   (campaign t_trap {campaign[real]:.1f})" if method == "fast" else ""))
            print(line, flush=True)
            lines.append(line)
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")
        print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
