"""Speed of the analysis on the paper's longest series: C(t) of a T = 5000 run.

Run: ``.venv/bin/python benchmarks/bench_analysis.py``. Times
:func:`rodfall.analysis.orientation_correlation` on 5e5 samples (lags to 2500, the
direct sum at the log-spaced lags) side by side with the zero-padded FFT of every lag
that it replaced, in one process, and prints their largest difference.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numpy as np
import scipy.fft

from rodfall.analysis import orientation_correlation
from rodfall.analysis.rotation import lag_indices


def fft_correlation(theta: np.ndarray, sample_dt: float, max_lag: float) -> np.ndarray:
    """The FFT form of ``C`` at the same lags (the package's method before 2026-12-17)."""
    n = theta.size
    idx = lag_indices(n, int(max_lag / sample_dt + 1e-9))
    size = scipy.fft.next_fast_len(n + int(idx[-1]), real=True)
    power = np.zeros(size // 2 + 1)
    for part in (np.cos(2.0 * theta), np.sin(2.0 * theta)):
        spec = scipy.fft.rfft(part, size)
        power += spec.real**2 + spec.imag**2
    return scipy.fft.irfft(power, size)[idx] / (n - idx)


def best_of(fn: Callable[[], object], repeats: int = 5) -> float:
    best = float("inf")
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        best = min(best, time.perf_counter() - start)
    return best


def main() -> None:
    theta = np.cumsum(np.random.default_rng(0).normal(0, 0.01, 500_000))
    _, direct = orientation_correlation(theta, 0.01, 2500.0)  # compiles
    reference = fft_correlation(theta, 0.01, 2500.0)
    t_direct = best_of(lambda: orientation_correlation(theta, 0.01, 2500.0))
    t_fft = best_of(lambda: fft_correlation(theta, 0.01, 2500.0))
    worst = np.abs(direct - reference).max()
    print(f"orientation_correlation, 5e5 samples, {direct.size} lags to 2500 (best of 5): "
          f"direct {t_direct * 1e3:.1f} ms, FFT {t_fft * 1e3:.1f} ms, "
          f"ratio {t_fft / t_direct:.2f}; largest difference {worst:.1e}")


if __name__ == "__main__":
    main()
