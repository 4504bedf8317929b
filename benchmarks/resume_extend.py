"""CPU time saved by extending runs instead of rerunning them (issue 42).

Runs ``--runs`` realizations of one condition (default: 16 runs, fast, l/d = 100,
rho l^2 = 30) to ``--T`` (5000), continues each with :func:`rodfall.resume` to
``--T-long`` (15000), and runs each afresh to ``--T-long``; checks that every continued
run equals the fresh one (samples, final state, counters) and reports the kernel CPU
seconds (``stats["cpu_seconds"]``, the thread's CPU time of the integration) of the
three parts.

    python benchmarks/resume_extend.py [--runs 16] [--out benchmarks/results/resume_extend.txt]

Samples are kept every ``--sample-dt`` (1.0: a run to 15000 holds 15001 of them);
the fast method's trajectory depends on it, the comparison does not.
"""

from __future__ import annotations

import argparse
import time
from pathlib import Path

import numpy as np

import rodfall
from rodfall.sweep.seeding import run_seed


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--runs", type=int, default=16)
    ap.add_argument("--l", type=float, default=100.0)
    ap.add_argument("--rho-l2", type=float, default=30.0)
    ap.add_argument("--method", default="fast")
    ap.add_argument("--T", type=float, default=5000.0)
    ap.add_argument("--T-long", type=float, default=15000.0)
    ap.add_argument("--sample-dt", type=float, default=1.0)
    ap.add_argument("--out", type=Path, default=None)
    args = ap.parse_args()
    p = rodfall.Params(l=args.l, rho_l2=args.rho_l2)
    short = cont = fresh = 0.0
    trapped = 0
    started = time.perf_counter()
    for i in range(args.runs):
        seed = run_seed(2026, args.l, args.rho_l2, 0.0, i)
        run = dict(sample_dt=args.sample_dt, method=args.method)
        a = rodfall.simulate(p, seed, T=args.T, **run)
        b = rodfall.resume(a, args.T_long)
        c = rodfall.simulate(p, seed, T=args.T_long, **run)
        for col in ("y", "theta", "vx", "n_contacts"):
            assert np.array_equal(getattr(b, col), getattr(c, col)), (i, col)
        assert np.array_equal(b.final_state, c.final_state), i
        assert b.stats["steps_integrated"] == c.stats["steps_integrated"], i
        trapped += a.trapped
        first, more = a.stats["cpu_seconds"], b.stats["cpu_seconds"] - a.stats["cpu_seconds"]
        short += first
        cont += more
        fresh += c.stats["cpu_seconds"]
        print(f"run {i}: {a.outcome} at T = {args.T:g}; kernel CPU {first:.2f} + "
              f"{more:.2f} s continued, {c.stats['cpu_seconds']:.2f} s fresh", flush=True)
    lines = [
        f"# benchmarks/resume_extend.py --runs {args.runs} --l {args.l:g} --rho-l2 "
        f"{args.rho_l2:g} --method {args.method} --T {args.T:g} --T-long {args.T_long:g} "
        f"--sample-dt {args.sample_dt:g} (rodfall {rodfall.__version__})",
        f"runs: {args.runs} ({trapped} trapped before T = {args.T:g}); every continued run "
        f"equal to the fresh one (samples, final state, counters)",
        f"kernel CPU to T = {args.T:g}: {short:.1f} s",
        f"kernel CPU continuing to T = {args.T_long:g}: {cont:.1f} s",
        f"kernel CPU fresh to T = {args.T_long:g}: {fresh:.1f} s",
        f"saved by continuing: {fresh - cont:.1f} s ({(fresh - cont) / fresh:.0%} of the "
        f"fresh run's); wall of this script {time.perf_counter() - started:.0f} s",
    ]
    print("\n".join(lines))
    if args.out:
        args.out.write_text("\n".join(lines) + "\n")


if __name__ == "__main__":
    main()
