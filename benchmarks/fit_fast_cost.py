"""Fit the fast method's kernel-cost model of ``rodfall sweep show`` to a measured campaign.

Run: ``.venv/bin/python benchmarks/fit_fast_cost.py COSTS.json``, ``COSTS.json`` written by
``benchmarks/calibrate_estimate.py --json`` for a fast campaign of the paper grid. The model
(:mod:`rodfall.sweep.estimate`): kernel seconds per unit of simulated time
``10**(c0 + c1 x + c2 x^2 + c3 y + c4 x y + c5 y^2)``, ``x = log10(rho l^2)``, ``y =
log10(l/d)``, per unit of the run's ``T`` (trapping is in the rate), least squares in
log10 over the conditions, each weighted by the square root
of its realizations (:data:`~rodfall.sweep.estimate.FAST_KERNEL_COEFFS`). Prints the
coefficients, the scatter about the fit and, per length, the measured against the fitted
kernel seconds of one realization of every condition.
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import numpy as np


def terms(x: np.ndarray, y: np.ndarray) -> np.ndarray:
    """The model's terms ``1, x, x^2, y, x y, y^2``, shape (k, 6)."""
    return np.column_stack([np.ones_like(x), x, x * x, y, x * y, y * y])


def main() -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("costs", type=Path)
    args = ap.parse_args()
    rows = [c for c in json.loads(args.costs.read_text())["conditions"] if c["kernel_seconds"] > 0]
    x = np.log10([c["rho_l2"] for c in rows])
    y = np.log10([c["l"] for c in rows])
    # per unit of the run's T, as the estimate applies it (trapping, which ends runs early,
    # is in the rate)
    rate = np.log10([c["kernel_seconds"] / c["T"] for c in rows])
    w = np.sqrt([c["n"] for c in rows])
    a = terms(x, y)
    coeffs, *_ = np.linalg.lstsq(a * w[:, None], rate * w, rcond=None)
    residual = rate - a @ coeffs
    print("FAST_KERNEL_COEFFS =", tuple(round(float(c), 4) for c in coeffs))
    print(f"{len(rows)} conditions; scatter {residual.std():.3f} in log10 "
          f"(factor {10 ** residual.std():.2f}), largest {np.abs(residual).max():.2f}")
    fitted = 10 ** (a @ coeffs) * np.array([c["T"] for c in rows])
    measured = np.array([c["kernel_seconds"] for c in rows])
    for length in sorted({c["l"] for c in rows}):
        m = np.array([c["l"] == length for c in rows])
        print(f"l = {length:6g}: measured {measured[m].sum():7.2f} s, fitted "
              f"{fitted[m].sum():7.2f} s ({fitted[m].sum() / measured[m].sum():.2f})")
    print(f"all: measured {measured.sum():.1f} s, fitted {fitted.sum():.1f} s per realization"
          f" ({fitted.sum() / measured.sum():.2f}); mean run length "
          f"{math.fsum(c['t_end'] for c in rows) / len(rows):.0f} of T")


if __name__ == "__main__":
    main()
