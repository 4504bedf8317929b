"""Speed of the analysis on the paper's longest series: C(t) of a T = 5000 run.

Run: ``.venv/bin/python benchmarks/bench_analysis.py``. Times
:func:`rodfall.analysis.orientation_correlation` on 5e5 samples (lags to 2500, the
direct sum at the log-spaced lags, blocked over origins) side by side, in one process,
with the same sum lag by lag over the whole series (the package's form before
``0ea14b1``) and with the zero-padded FFT of every lag (before 2026-12-17), and prints
the largest differences.
"""

from __future__ import annotations

import time
from collections.abc import Callable

import numba
import numpy as np
import scipy.fft

from rodfall.analysis import orientation_correlation
from rodfall.analysis.rotation import _cos_sin_doubled, _lagged_dot, lag_indices


@numba.njit(cache=True)
def _lag_by_lag(c: np.ndarray, s: np.ndarray, idx: np.ndarray) -> np.ndarray:
    n = c.size
    out = np.empty(idx.size)
    for k in range(idx.size):
        j = idx[k]
        out[k] = _lagged_dot(c[j:], c[:n - j], s[j:], s[:n - j]) / (n - j)
    return out


def lag_by_lag_correlation(theta: np.ndarray, sample_dt: float, max_lag: float) -> np.ndarray:
    """The unblocked direct sum at the same lags (the package's method before 0ea14b1)."""
    idx = lag_indices(theta.size, int(max_lag / sample_dt + 1e-9))
    c, s = _cos_sin_doubled(theta)
    return _lag_by_lag(c, s, idx)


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
    unblocked = lag_by_lag_correlation(theta, 0.01, 2500.0)
    reference = fft_correlation(theta, 0.01, 2500.0)
    t_direct = best_of(lambda: orientation_correlation(theta, 0.01, 2500.0))
    t_lag = best_of(lambda: lag_by_lag_correlation(theta, 0.01, 2500.0))
    t_fft = best_of(lambda: fft_correlation(theta, 0.01, 2500.0))
    print(f"orientation_correlation, 5e5 samples, {direct.size} lags to 2500 (best of 5, "
          f"cos and sin included): blocked {t_direct * 1e3:.1f} ms, "
          f"lag by lag {t_lag * 1e3:.1f} ms (ratio {t_lag / t_direct:.2f}), "
          f"FFT {t_fft * 1e3:.1f} ms (ratio {t_fft / t_direct:.2f}); largest differences "
          f"{np.abs(direct - unblocked).max():.1e} and {np.abs(direct - reference).max():.1e}")


if __name__ == "__main__":
    main()
