"""Diffusion of the rod without gravity: displacements, their moments and the coefficients.

Observables of the needle-gas limit (``g = 0``, elastic contacts), after Höfling, Frey &
Franosch, Phys. Rev. Lett. 101, 120605 (2008), computed per realization over every time
origin of a uniformly sampled series (exact on the sample grid):

- centre-of-mass mean-square displacement ``MSD(t) = <|r(t0 + t) - r(t0)|^2>_{t0}`` by FFT
  (:func:`mean_square_displacement`), and its parts along and across the rod's axis at
  the time origin (:func:`frame_square_displacement`);
- rotational mean-square displacement ``<[theta(t0 + t) - theta(t0)]^2>`` of the unwrapped
  angle (:func:`rotational_square_displacement`);
- velocity autocorrelation ``Z(t) = <v(t0) v(t0 + t)>`` (:func:`velocity_autocorrelation`);
- non-Gaussian parameter ``alpha_2(t) = <dr^4> / (2 <dr^2>^2) - 1`` in 2D
  (:func:`non_gaussian_parameter`), zero for Gaussian displacements;
- diffusion coefficients from the long-time slope, ``MSD = 2 n D t`` in ``n`` dimensions
  (``4 D_cm t`` for the centre of mass, ``2 D_rot t`` for the angle), with a standard error
  across realizations (:func:`diffusion_coefficient`), and for a whole condition in the
  needle-gas units ``l v_T`` and ``v_T / l`` (:func:`ensemble_diffusion`,
  :func:`thermal_speed`).

Lags are the canonical log grid of :func:`~.rotation.lag_indices` (``per_decade = None``
gives every lag), so runs with one ``sample_dt`` share them and
:func:`~.rotation.ensemble_orientation_correlation` averages any of these curves over
realizations. Lengths are in ``d``, times in ``sqrt(d/g)`` (or whatever unit the
samples carry: nothing here depends on gravity).
"""

from __future__ import annotations

import math
from collections.abc import Sequence
from typing import NamedTuple, cast

import numpy as np
import scipy.fft
from numpy.typing import ArrayLike, NDArray

from ._stats import mean_se
from .rotation import lag_indices

__all__ = [
    "EnsembleDiffusion",
    "diffusion_coefficient",
    "ensemble_diffusion",
    "frame_square_displacement",
    "mean_square_displacement",
    "non_gaussian_parameter",
    "rotational_square_displacement",
    "thermal_speed",
    "velocity_autocorrelation",
]


def _series(a: ArrayLike, name: str, columns: int | None) -> NDArray[np.float64]:
    arr = np.asarray(a, dtype=float)
    if columns is None:
        if arr.ndim != 1:
            raise ValueError(f"{name} must have shape (n,), got {arr.shape}")
    elif arr.ndim != 2 or arr.shape[1] != columns:
        raise ValueError(f"{name} must have shape (n, {columns}), got {arr.shape}")
    if not np.all(np.isfinite(arr)):
        raise ValueError(f"{name} must be finite (found NaN or inf)")
    return arr


def _lag_times(idx: NDArray[np.int64], sample_dt: float) -> NDArray[np.float64]:
    """Lag times ``j * sample_dt`` of lag indices ``j`` (float64; numpy's stubs type the
    product as ``floating[Any]``)."""
    return cast("NDArray[np.float64]", idx * float(sample_dt))


def _lags(n: int, sample_dt: float, max_lag: float | None,
          per_decade: int | None) -> NDArray[np.int64]:
    if not (isinstance(sample_dt, int | float) and math.isfinite(sample_dt) and sample_dt > 0):
        raise ValueError(f"sample_dt must be > 0 and finite, got {sample_dt!r}")
    if max_lag is not None and not max_lag > 0:
        raise ValueError(f"max_lag must be > 0, got {max_lag!r}")
    max_index = None if max_lag is None else math.floor(max_lag / sample_dt + 1e-9)
    if per_decade is not None:
        return lag_indices(n, max_index, per_decade)
    top = n - 1 if max_index is None else min(n - 1, max_index)
    return np.arange(1, top + 1, dtype=np.int64)


def _correlate(a: NDArray[np.float64], b: NDArray[np.float64],
               idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """``sum_{i=0}^{n-1-j} a_i b_{i+j}`` at the lags ``idx``, by a zero-padded FFT."""
    size = scipy.fft.next_fast_len(a.size + int(idx[-1]))
    spec = scipy.fft.rfft(a, size).conj() * scipy.fft.rfft(b, size)
    return cast(NDArray[np.float64], scipy.fft.irfft(spec, size)[idx])


def _head_sums(a: NDArray[np.float64], idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """``sum_{i=0}^{n-1-j} a_i`` (first terms) at the lags ``idx``."""
    csum = np.concatenate([[0.0], np.cumsum(a)])
    return csum[a.size - idx]


def _tail_sums(a: NDArray[np.float64], idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """``sum_{i=j}^{n-1} a_i`` (last terms) at the lags ``idx``."""
    csum = np.concatenate([[0.0], np.cumsum(a)])
    return cast(NDArray[np.float64], csum[-1] - csum[idx])


def _msd_columns(r: NDArray[np.float64], idx: NDArray[np.int64]) -> NDArray[np.float64]:
    """``sum_i |r_{i+j} - r_i|^2 / (n - j)`` for ``r`` of shape (n, k)."""
    r = r - r.mean(axis=0)  # precision: displacements are small against positions
    n = r.shape[0]
    sq = np.sum(r * r, axis=1)
    total = _head_sums(sq, idx) + _tail_sums(sq, idx)
    for c in range(r.shape[1]):
        total -= 2.0 * _correlate(r[:, c], r[:, c], idx)
    return cast(NDArray[np.float64], np.maximum(total, 0.0) / (n - idx))


def mean_square_displacement(
    xy: ArrayLike, sample_dt: float, max_lag: float | None = None, *,
    per_decade: int | None = 10,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Centre-of-mass ``MSD(t) = <|r(t0 + t) - r(t0)|^2>_{t0}`` over every time origin.

    ``MSD_j = sum_{i=0}^{n-1-j} |r_{i+j} - r_i|^2 / (n - j)``, expanded into sums of
    ``|r_i|^2`` (cumulative sums) and the autocorrelation ``sum_i r_i . r_{i+j}`` (a
    zero-padded FFT): ``O(n log n)`` for all lags.

    Parameters
    ----------
    xy : array_like, shape (n, 2)
        Unwrapped centre positions (in ``d``) sampled every ``sample_dt``.
    sample_dt : float
        Sample interval (time units of the samples, ``sqrt(d/g)`` for rodfall runs).
    max_lag : float, optional
        Largest lag (time); default the series length.
    per_decade : int or None
        Lags per decade of the log grid (:func:`~.rotation.lag_indices`); ``None``
        returns every lag ``1 ... max_lag / sample_dt``.

    Returns
    -------
    lags : ndarray, shape (k,)
        Lag times ``j * sample_dt``.
    msd : ndarray, shape (k,)
        Mean-square displacement at those lags, in ``d^2``.
    """
    r = _series(xy, "xy", 2)
    idx = _lags(r.shape[0], sample_dt, max_lag, per_decade)
    if idx.size == 0:
        return np.zeros(0), np.zeros(0)
    return _lag_times(idx, sample_dt), _msd_columns(r, idx)


def rotational_square_displacement(
    theta: ArrayLike, sample_dt: float, max_lag: float | None = None, *,
    per_decade: int | None = 10,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Rotational ``MSD_theta(t) = <[theta(t0 + t) - theta(t0)]^2>_{t0}`` (rad^2).

    ``theta`` is the unwrapped orientation of shape ``(n,)`` (continuous, not reduced to
    ``[0, pi)``); otherwise as :func:`mean_square_displacement`. A freely rotating rod
    gives ``omega^2 t^2``; rotational diffusion ``2 D_rot t``.
    """
    th = _series(theta, "theta", None)
    idx = _lags(th.size, sample_dt, max_lag, per_decade)
    if idx.size == 0:
        return np.zeros(0), np.zeros(0)
    return _lag_times(idx, sample_dt), _msd_columns(th[:, None], idx)


def frame_square_displacement(
    xy: ArrayLike, theta: ArrayLike, sample_dt: float, max_lag: float | None = None, *,
    per_decade: int | None = 10,
) -> tuple[NDArray[np.float64], NDArray[np.float64], NDArray[np.float64]]:
    """Mean-square displacement along and across the rod's axis at the time origin.

    ``MSD_par(t) = <[u(t0) . (r(t0 + t) - r(t0))]^2>_{t0}`` and ``MSD_perp`` with the
    normal ``n(t0)`` in place of ``u(t0) = (cos theta, sin theta)``; they add up to the
    :func:`mean_square_displacement`. Head-tail symmetric (``u -> -u`` leaves them
    unchanged). Expanding ``(u_i . (r_{i+j} - r_i))^2`` in the components gives
    cross-correlations of ``cos^2 theta``, ``sin theta cos theta``, ``x``, ``y`` and their
    products, each one zero-padded FFT.

    Parameters
    ----------
    xy : array_like, shape (n, 2)
        Unwrapped centre positions (in ``d``).
    theta : array_like, shape (n,)
        Orientation (rad) at the same samples.
    sample_dt, max_lag, per_decade
        As in :func:`mean_square_displacement`.

    Returns
    -------
    lags, msd_par, msd_perp : ndarray, shape (k,)
        Lag times and the two parts, in ``d^2``.
    """
    r = _series(xy, "xy", 2)
    th = _series(theta, "theta", None)
    if th.size != r.shape[0]:
        raise ValueError(f"theta must have one value per position, got {th.size} and "
                         f"{r.shape[0]}")
    idx = _lags(r.shape[0], sample_dt, max_lag, per_decade)
    if idx.size == 0:
        return np.zeros(0), np.zeros(0), np.zeros(0)
    r = r - r.mean(axis=0)
    x, y = r[:, 0], r[:, 1]
    cc, ss, cs = np.cos(th) ** 2, np.sin(th) ** 2, np.sin(th) * np.cos(th)

    def weighted(w: NDArray[np.float64], a: NDArray[np.float64],
                 b: NDArray[np.float64]) -> NDArray[np.float64]:
        """``sum_i w_i (a_{i+j} - a_i)(b_{i+j} - b_i)`` over the origins ``i``."""
        return (_correlate(w, a * b, idx) - _correlate(w * a, b, idx)
                - _correlate(w * b, a, idx) + _head_sums(w * a * b, idx))

    par = weighted(cc, x, x) + 2.0 * weighted(cs, x, y) + weighted(ss, y, y)
    total = _msd_columns(r, idx) * (r.shape[0] - idx)
    par = np.clip(par, 0.0, total)
    n_origins = r.shape[0] - idx
    return _lag_times(idx, sample_dt), par / n_origins, (total - par) / n_origins


def velocity_autocorrelation(
    v: ArrayLike, sample_dt: float, max_lag: float | None = None, *,
    per_decade: int | None = 10,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Velocity autocorrelation ``Z(t) = <v(t0) v(t0 + t)>_{t0}`` (dot product), lag 0 included.

    Parameters
    ----------
    v : array_like, shape (n,) or (n, k)
        Velocities (``(vx, vy)`` for the centre of mass, ``omega`` for the angle).
    sample_dt, max_lag, per_decade
        As in :func:`mean_square_displacement`.

    Returns
    -------
    lags : ndarray, shape (k + 1,)
        ``0`` followed by the lags of :func:`mean_square_displacement`.
    Z : ndarray, shape (k + 1,)
        The autocorrelation (``Z[0] = <|v|^2>``), in (``d / time``)^2. Green-Kubo:
        ``D = (1 / n_dim) int_0^inf Z(t) dt``.
    """
    arr = np.asarray(v, dtype=float)
    if arr.ndim == 1:
        arr = arr[:, None]
    arr = _series(arr, "v", arr.shape[1] if arr.ndim == 2 else 0)
    idx = np.concatenate([[0], _lags(arr.shape[0], sample_dt, max_lag, per_decade)])
    idx = idx.astype(np.int64)
    z = sum(_correlate(arr[:, c], arr[:, c], idx) for c in range(arr.shape[1]))
    return _lag_times(idx, sample_dt), z / (arr.shape[0] - idx)


def non_gaussian_parameter(
    xy: ArrayLike, sample_dt: float, max_lag: float | None = None, *, per_decade: int = 10,
) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Non-Gaussian parameter ``alpha_2(t) = <|dr|^4> / (2 <|dr|^2>^2) - 1`` in 2D.

    Zero when the displacements ``dr = r(t0 + t) - r(t0)`` are Gaussian (Brownian
    motion), ``-1/2`` for a fixed speed ``|dr| = v t`` (ballistic flight at one speed);
    positive for heterogeneous, intermittent motion. Moments over every time origin,
    computed directly at the log-spaced lags (``O(n k)``).

    Parameters
    ----------
    xy : array_like, shape (n, 2)
        Unwrapped centre positions.
    sample_dt, max_lag, per_decade
        As in :func:`mean_square_displacement` (a log grid is required here).

    Returns
    -------
    lags, alpha2 : ndarray, shape (k,)
        NaN where every displacement is zero.
    """
    r = _series(xy, "xy", 2)
    idx = _lags(r.shape[0], sample_dt, max_lag, per_decade)
    alpha = np.full(idx.size, np.nan)
    for k, j in enumerate(idx):
        d2 = np.sum((r[j:] - r[:-j]) ** 2, axis=1)
        m2 = d2.mean()
        if m2 > 0:
            alpha[k] = np.mean(d2 * d2) / (2.0 * m2 * m2) - 1.0
    return _lag_times(idx, sample_dt), alpha


def diffusion_coefficient(
    lags: ArrayLike, msd: ArrayLike, fit_from: float, *, dim: int = 2,
    fit_to: float | None = None,
) -> tuple[float, float]:
    """Diffusion coefficient from the long-time slope, ``MSD = 2 dim D t + c``.

    A least-squares line through the points with ``fit_from <= t (<= fit_to)``; its slope
    over ``2 dim`` is ``D`` (``4 D t`` for the centre of mass in 2D, ``dim = 1`` for the
    rotational ``2 D_rot t``). The intercept ``c`` absorbs the short-time (ballistic,
    persistent) offset.

    Parameters
    ----------
    lags : array_like, shape (k,)
        Lag times.
    msd : array_like, shape (k,) or (r, k)
        One curve, or one row per realization (NaN entries are skipped per row).
    fit_from : float
        First lag of the fit (well into the diffusive regime).
    dim : int
        Dimensions the MSD sums over (2 for ``|dr|^2``, 1 for an angle or one axis).
    fit_to : float, optional
        Last lag of the fit; default the last lag.

    Returns
    -------
    (D, se) : float, float
        For ``r`` realizations: the mean of the per-realization ``D`` and its standard
        error ``std(ddof=1) / sqrt(r)`` (NaN for one row). For one curve: its ``D`` and
        the least-squares standard error of the slope over ``2 dim`` (an underestimate:
        the MSD at neighbouring lags is correlated; pass realizations for a real error).
        NaN when fewer than two lags fall in the window.
    """
    t = np.asarray(lags, dtype=float)
    m = np.asarray(msd, dtype=float)
    if t.ndim != 1 or m.shape[-1] != t.size or m.ndim not in (1, 2):
        raise ValueError(f"lags must have shape (k,) and msd (k,) or (r, k), got {t.shape} "
                         f"and {m.shape}")
    if not (isinstance(dim, int) and dim >= 1):
        raise ValueError(f"dim must be a positive integer, got {dim!r}")
    window = t >= fit_from * (1 - 1e-12)
    if fit_to is not None:
        window &= t <= fit_to * (1 + 1e-12)
    rows = m[None, :] if m.ndim == 1 else m
    slopes, errors = [], []
    for row in rows:
        keep = window & np.isfinite(row)
        slope, err = _line_slope(t[keep], row[keep])
        slopes.append(slope / (2 * dim))
        errors.append(err / (2 * dim))
    if m.ndim == 1:
        return float(slopes[0]), float(errors[0])
    return _finite_mean_se(slopes)


def _line_slope(t: NDArray[np.float64], y: NDArray[np.float64]) -> tuple[float, float]:
    """Least-squares slope of ``y = a t + c`` and its standard error (NaN if undefined)."""
    if t.size < 2:
        return math.nan, math.nan
    tc = t - t.mean()
    sxx = float(np.sum(tc * tc))
    if sxx <= 0:
        return math.nan, math.nan
    slope = float(np.sum(tc * (y - y.mean())) / sxx)
    if t.size < 3:
        return slope, math.nan
    resid = y - y.mean() - slope * tc
    return slope, math.sqrt(float(np.sum(resid * resid)) / (t.size - 2) / sxx)


class EnsembleDiffusion(NamedTuple):
    """Diffusion coefficients of one condition, in reduced units, across realizations.

    ``D_cm`` in units of ``length * speed``, ``D_rot`` of ``speed / length`` (see
    :func:`ensemble_diffusion`); ``*_se`` are standard errors across the ``n``
    realizations (NaN for one). ``D_cm_early`` is ``D_cm`` fitted over the first half of
    the window only: far from ``D_cm``, the MSD is not yet linear there."""

    D_cm: float
    D_cm_se: float
    D_rot: float
    D_rot_se: float
    D_cm_early: float
    n: int


def thermal_speed(vx: ArrayLike, vy: ArrayLike, omega: ArrayLike, m: float,
                  inertia: float) -> float:
    """Equipartition speed ``v_T = sqrt(2 <E> / (3 m))`` of one run, ``kT = 2 <E> / 3``.

    ``E = m (vx^2 + vy^2) / 2 + I omega^2 / 2`` averaged over the samples (an elastic
    run conserves it up to the integration error); three degrees of freedom share it.
    Hard elastic collisions make the path independent of the energy (only its speed
    scales), so ``D_cm / (l v_T)`` and ``D_rot l / v_T`` compare runs of any energy.
    """
    e = 0.5 * m * (np.asarray(vx, float) ** 2 + np.asarray(vy, float) ** 2) \
        + 0.5 * inertia * np.asarray(omega, float) ** 2
    return math.sqrt(2.0 * float(np.mean(e)) / (3.0 * m))


def ensemble_diffusion(
    positions: Sequence[ArrayLike], angles: Sequence[ArrayLike], sample_dt: float,
    fit_from: float, fit_to: float, *, speeds: Sequence[float] | None = None,
    length: float = 1.0, per_decade: int = 10,
) -> EnsembleDiffusion:
    """``D_cm`` and ``D_rot`` of one condition from its realizations.

    Per realization ``i``: the MSD and the rotational MSD up to ``fit_to``
    (:func:`mean_square_displacement`, :func:`rotational_square_displacement`), their
    slopes over ``[fit_from, fit_to]`` (:func:`diffusion_coefficient`, ``MSD = 4 D_cm t``,
    ``MSD_theta = 2 D_rot t``), scaled to ``D_cm,i / (length v_i)`` and
    ``D_rot,i length / v_i`` with ``v_i = speeds[i]`` (1 when not given); then the mean
    and standard error over the realizations.

    Parameters
    ----------
    positions : sequence of array_like, shape (n_i, 2)
        Unwrapped centre positions of each realization, sampled every ``sample_dt``.
    angles : sequence of array_like, shape (n_i,)
        Unwrapped orientations (rad) at the same samples.
    sample_dt : float
        Sample interval.
    fit_from, fit_to : float
        Fit window (lag times), in the diffusive regime.
    speeds : sequence of float, optional
        Speed unit of each realization (e.g. :func:`thermal_speed`).
    length : float
        Length unit (the rod length ``l`` in the needle-gas scaling).
    per_decade : int
        Lag grid density.
    """
    if len(positions) != len(angles) or not positions:
        raise ValueError("need one angle series per position series, and at least one")
    v = np.ones(len(positions)) if speeds is None else np.asarray(speeds, dtype=float)
    if v.shape != (len(positions),) or not np.all(v > 0):
        raise ValueError("speeds must be one positive value per realization")
    cm, early, rot = [], [], []
    mid = math.sqrt(fit_from * fit_to)
    for xy, theta, speed in zip(positions, angles, v, strict=True):
        lags, msd = mean_square_displacement(xy, sample_dt, fit_to, per_decade=per_decade)
        lags_r, msd_r = rotational_square_displacement(theta, sample_dt, fit_to,
                                                       per_decade=per_decade)
        cm.append(diffusion_coefficient(lags, msd, fit_from)[0] / (length * speed))
        early.append(diffusion_coefficient(lags, msd, fit_from, fit_to=mid)[0]
                     / (length * speed))
        rot.append(diffusion_coefficient(lags_r, msd_r, fit_from, dim=1)[0] * length / speed)

    (d_cm, se_cm), (d_rot, se_rot) = _finite_mean_se(cm), _finite_mean_se(rot)
    return EnsembleDiffusion(d_cm, se_cm, d_rot, se_rot, _finite_mean_se(early)[0], len(positions))


def _finite_mean_se(values: Sequence[float]) -> tuple[float, float]:
    """Mean and standard error of the finite ``values`` (NaN when none, SE NaN for one)."""
    mean, se, _ = mean_se(np.asarray(values, dtype=float))
    return float(mean), float(se)
