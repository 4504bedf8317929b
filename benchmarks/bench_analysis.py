"""Speed of the analysis on the paper's longest series: C(t) of a T = 5000 run.

Run: ``.venv/bin/python benchmarks/bench_analysis.py``. Prints the wall time of
:func:`rodfall.analysis.orientation_correlation` on 5e5 samples (FFT, lags to 2500),
the size of one run at sample_dt = 0.01 (the README says it takes ~0.1 s).
"""

from __future__ import annotations

import time

import numpy as np

from rodfall.analysis import orientation_correlation


def main() -> None:
    theta = np.cumsum(np.random.default_rng(0).normal(0, 0.01, 500_000))
    best = float("inf")
    for _ in range(5):
        start = time.perf_counter()
        orientation_correlation(theta, 0.01, 2500.0)
        best = min(best, time.perf_counter() - start)
    print(f"orientation_correlation, 5e5 samples, lags to 2500: {best * 1e3:.1f} ms (best of 5)")


if __name__ == "__main__":
    main()
