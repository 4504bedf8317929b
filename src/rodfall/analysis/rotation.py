"""Head-tail-symmetric orientational correlation and the rotational relaxation time.

Implements the paper's Origin of the nonmonotonic drift (Fig. 4):

- ``C(t) = <cos 2[theta(t0 + t) - theta(t0)]>`` per realization, averaged over every time
  origin ``t0`` of the trajectory before trapping (exact on the sample grid);
- the equal-weight average of ``C`` over the realizations available at each lag;
- ``tau_rot``, the first lag at which the average reaches ``1/e``, omitted when not
  reached within the lag window (2500, or 5000 for ``l = 10000``; see :func:`lag_window`).

Lags are chosen on a canonical logarithmic grid of integer sample lags
``unique(round(10 ** (k / per_decade)))``, cut at the series length and at ``max_lag``
(which, when given and reachable, is added as the last lag). Runs with the same
``sample_dt`` therefore share their lags: a shorter (trapped) run's lags are a prefix
of a longer run's. Times are in ``sqrt(d/g)``.
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, cast

import numba
import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._stats import mean_se

__all__ = [
    "EnsembleCorrelation",
    "TauRot",
    "ensemble_orientation_correlation",
    "lag_indices",
    "lag_window",
    "orientation_correlation",
    "tau_rot",
]

#: Threshold that defines ``tau_rot``: ``C(tau_rot) = 1/e``.
THRESHOLD = math.exp(-1.0)
#: Lags closer than this relative tolerance are the same lag when realizations are merged.
LAG_RTOL = 1e-9


class EnsembleCorrelation(NamedTuple):
    """Equal-weight ensemble of per-realization ``C``; every field has shape ``(k,)``.

    ``se`` is ``std(ddof=1) / sqrt(n)`` across the ``n`` realizations available at a
    lag (NaN where ``n < 2``)."""

    lags: NDArray[np.float64]
    C: NDArray[np.float64]
    se: NDArray[np.float64]
    n: NDArray[np.int64]


class TauRot(NamedTuple):
    """``tau_rot`` and its propagated error (NaN when omitted, with the reason why;
    ``reason`` is ``""`` when ``tau`` is defined)."""

    tau: float
    err: float
    reason: str


def lag_window(l: float, run_time: float | None = None) -> float:
    """The paper's lag window for ``tau_rot``: half the run length.

    2500 for ``l <= 3000`` and 5000 for ``l = 10000`` with the paper's run lengths; pass
    ``run_time`` for runs of another length.
    """
    if run_time is None:
        run_time = 5000.0 if l <= 3000.0 else 10000.0
    return 0.5 * run_time


def lag_indices(n_samples: int, max_index: int | None = None,
                per_decade: int = 10) -> NDArray[np.int64]:
    """Canonical log-spaced integer sample lags ``1 <= lag <= min(n_samples-1, max_index)``.

    Parameters
    ----------
    n_samples : int
        Length of the series.
    max_index : int, optional
        Largest lag in samples; appended as the last lag when the series reaches it.
    per_decade : int
        Grid points per decade before rounding to unique integers.
    """
    top = n_samples - 1 if max_index is None else min(n_samples - 1, max_index)
    if top < 1:
        return np.zeros(0, dtype=np.int64)
    k = np.arange(math.floor(per_decade * math.log10(top) + 1e-9) + 1)
    idx = np.unique(np.rint(10.0 ** (k / per_decade)).astype(np.int64))
    idx = idx[idx <= top]
    if max_index is not None and max_index <= n_samples - 1 and idx[-1] != max_index:
        idx = np.append(idx, max_index)
    return idx


def orientation_correlation(
    theta: ArrayLike, sample_dt: float, max_lag: float | None = None, *, per_decade: int = 10
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Per-realization ``C(t) = <cos 2[theta(t0 + t) - theta(t0)]>_{t0}`` on log-spaced lags.

    Every origin ``t0`` of the series with ``t0 + t`` still in it enters (``n - j`` origins
    at lag ``j`` samples): ``C_j = Re sum_i z_{i+j} conj(z_i) / (n - j)`` with
    ``z = exp(2i theta)``, summed directly at the few log-spaced lags (``O(n k)``; at the
    paper's ``n = 5e5`` and ``k ~ 50`` 4.0-4.8x faster than the FFT of every lag, sincos included,
    ``benchmarks/bench_analysis.py``).

    Parameters
    ----------
    theta : array_like, shape (n,)
        Unwrapped orientation (rad) sampled every ``sample_dt``, up to trapping.
    sample_dt : float
        Sample interval, in ``sqrt(d/g)``.
    max_lag : float, optional
        Largest lag (the lag window); default the series length.
    per_decade : int
        Density of the log grid (see :func:`lag_indices`).

    Returns
    -------
    lags : ndarray, shape (k,)
        Lags ``j * sample_dt``.
    C : ndarray, shape (k,)
        Correlation at those lags.
    """
    theta = np.asarray(theta, dtype=float)
    if theta.ndim != 1:
        raise ValueError(f"theta must have shape (n,), got {theta.shape}")
    if not sample_dt > 0:
        raise ValueError(f"sample_dt must be > 0, got {sample_dt!r}")
    n = theta.size
    max_index = None if max_lag is None else math.floor(max_lag / sample_dt + 1e-9)
    idx = lag_indices(n, max_index, per_decade)
    if idx.size == 0:
        return np.zeros(0), np.zeros(0)
    c, s = _cos_sin_doubled(theta)
    return cast("NDArray[np.float64]", idx * sample_dt), _correlation_at(c, s, idx)


@numba.njit(cache=True, nogil=True)
def _cos_sin_doubled(theta: NDArray[np.float64]) -> tuple[NDArray[np.float64],
                                                          NDArray[np.float64]]:
    """``(cos 2 theta, sin 2 theta)``: one loop, which LLVM turns into one ``sincos`` per
    sample (numpy's two passes took 1.5x as long on 5e5 samples here, with the same values)."""
    c = np.empty(theta.size)
    s = np.empty(theta.size)
    for i in range(theta.size):
        c[i] = math.cos(2.0 * theta[i])
        s[i] = math.sin(2.0 * theta[i])
    return c, s


#: Origins per block of :func:`_correlation_at` (two 128 kB slices, which stay in cache).
ORIGIN_BLOCK = 1 << 14


@numba.njit(cache=True, nogil=True)
def _correlation_at(c: NDArray[np.float64], s: NDArray[np.float64],
                    idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """``sum_i (c_{i+j} c_i + s_{i+j} s_i) / (n - j)`` at each lag ``j`` of ``idx``.

    Summed block of origins by block of origins, every lag of a block before the next:
    the block's ``c_i, s_i`` are then read from cache at every lag, and so are the
    ``c_{i+j}, s_{i+j}`` of the short lags. Lag by lag over the whole series, every
    lag streamed all four arrays from memory: 2x the time on 5e5 samples here
    (``benchmarks/bench_analysis.py``), with sums equal to rounding.
    """
    n = c.size
    out = np.zeros(idx.size)
    for start in range(0, n, ORIGIN_BLOCK):
        for k in range(idx.size):
            j = idx[k]
            stop = min(start + ORIGIN_BLOCK, n - j)
            if stop > start:
                out[k] += _lagged_dot(c[start + j:stop + j], c[start:stop],
                                      s[start + j:stop + j], s[start:stop])
    for k in range(idx.size):
        out[k] /= n - idx[k]
    return out


# reassoc lets the sum run in SIMD lanes (1.8x): the order of the additions, so the last
# bits, then depend on the CPU's vector width (as numpy's own sums do)
@numba.njit(cache=True, nogil=True, fastmath={"reassoc", "contract"})
def _lagged_dot(a: NDArray[np.float64], b: NDArray[np.float64], p: NDArray[np.float64],
                q: NDArray[np.float64]) -> float:
    """``sum_i a_i b_i + p_i q_i`` over equal-length 1-d arrays."""
    acc = 0.0
    for i in range(a.size):
        acc += a[i] * b[i] + p[i] * q[i]
    return acc


def ensemble_orientation_correlation(
    correlations: Sequence[tuple[ArrayLike, ArrayLike]],
) -> EnsembleCorrelation:
    """Equal-weight average of per-realization ``C`` over the realizations at each lag.

    Parameters
    ----------
    correlations : sequence of (lags, C)
        One pair of shape-``(k_r,)`` arrays per realization, as returned by
        :func:`orientation_correlation`. Lags equal to within ``LAG_RTOL`` are merged.

    Returns
    -------
    EnsembleCorrelation
        On the sorted union of the lags; ``n`` counts the realizations at each lag.
    """
    pairs = [(np.asarray(a, dtype=float), np.asarray(c, dtype=float)) for a, c in correlations]
    if not pairs:
        raise ValueError("need at least one realization")
    for lags, c in pairs:
        if lags.shape != c.shape or lags.ndim != 1:
            raise ValueError(f"lags and C must be 1-d of one shape, got {lags.shape}, {c.shape}")
    union = np.unique(np.concatenate([lags for lags, _ in pairs]))
    if union.size:
        keep = np.concatenate([[True], np.diff(union) > LAG_RTOL * union[1:]])
        union = union[keep]
    table = np.full((len(pairs), union.size), np.nan)
    for r, (lags, c) in enumerate(pairs):
        pos = np.clip(np.searchsorted(union, lags * (1 - LAG_RTOL)), 0, max(union.size - 1, 0))
        table[r, pos] = c
    mean, se, n = mean_se(table)
    return EnsembleCorrelation(union, mean, se, n)


def tau_rot(
    lags: ArrayLike, C: ArrayLike, C_se: ArrayLike | None = None, max_lag: float | None = None
) -> TauRot:
    """Rotational relaxation time: the first lag where ``C`` reaches ``1/e``.

    Between the bracketing lags ``t1 < t2`` (``C1 > 1/e >= C2``) ``ln C`` is interpolated
    linearly in ``t`` (exact for an exponential decay); if ``C2 <= 0``, ``C`` itself is.
    A crossing before the first lag is bracketed by ``(0, C = 1)``. The error is the
    standard error of ``C`` at the crossing (interpolated linearly between the brackets)
    divided by the slope ``|C2 - C1| / (t2 - t1)`` of the interpolating chord.

    Parameters
    ----------
    lags : array_like, shape (k,)
        Increasing lags, in ``sqrt(d/g)``.
    C : array_like, shape (k,)
        Ensemble correlation; NaN entries are skipped.
    C_se : array_like, shape (k,), optional
        Its standard errors; without them ``err`` is NaN.
    max_lag : float, optional
        Lag window; lags beyond it are ignored.

    Returns
    -------
    TauRot
        ``(tau, err, reason)``.
    """
    lags = np.asarray(lags, dtype=float)
    c = np.asarray(C, dtype=float)
    se = np.full(c.shape, np.nan) if C_se is None else np.asarray(C_se, dtype=float)
    if not lags.shape == c.shape == se.shape or lags.ndim != 1:
        raise ValueError("lags, C and C_se must be 1-d arrays of one shape")
    keep = np.isfinite(c) & np.isfinite(lags)
    if max_lag is not None:
        keep &= lags <= max_lag * (1 + LAG_RTOL)
    lag_arr, c, se = lags[keep], c[keep], se[keep]
    if lag_arr.size == 0:
        return TauRot(math.nan, math.nan, "no lags with data within the lag window")
    below = np.flatnonzero(c <= THRESHOLD)
    if below.size == 0:
        window = "" if max_lag is None else f", window {max_lag:g}"
        return TauRot(
            math.nan,
            math.nan,
            f"C stays above 1/e up to the last lag t = {lag_arr[-1]:g}{window} "
            f"(C = {c[-1]:.3g} there)",
        )
    i = int(below[0])
    if i == 0:
        t1, c1, s1 = 0.0, 1.0, 0.0
    else:
        t1, c1, s1 = lag_arr[i - 1], c[i - 1], se[i - 1]
    t2, c2, s2 = lag_arr[i], c[i], se[i]
    frac = math.log(c1 / THRESHOLD) / math.log(c1 / c2) if c2 > 0 else (c1 - THRESHOLD) / (c1 - c2)
    tau = t1 + frac * (t2 - t1)
    slope = (c1 - c2) / (t2 - t1)
    err = ((1 - frac) * s1 + frac * s2) / slope
    return TauRot(float(tau), float(err), "")
