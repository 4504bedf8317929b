"""Weighted power-law fits on a summary table, and the upturn of the descent speed.

Pure functions on arrays and ``DataFrame`` rows (no files, no plotting), used by
:mod:`.claims` to measure the paper's exponents with standard errors:

- :func:`loglog_fit`: weighted least squares of ``ln y = a_g + b ln x`` with one
  amplitude ``a_g`` per group (per ``l/d``) and a common slope ``b``; weights are
  ``(y / se)^2`` (the first-order error of ``ln y``), and the slope's standard error is
  scaled by the Birge ratio ``sqrt(chi^2 / dof)`` when the scatter exceeds the errors;
- :func:`usable`: which summary rows a fit may use, and why the others are left out;
- :func:`upturn`: the largest rise of the speed along ``rho l^2`` for one rod length
  (the dip, the peak and how significant the rise is).
"""

from __future__ import annotations

import math
from collections import Counter
from collections.abc import Sequence
from typing import NamedTuple

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike

__all__ = ["MIN_RUNS", "UPTURN_Z", "LogLogFit", "Upturn", "loglog_fit", "power_law_exponents",
           "upturn", "usable", "weighted_lstsq"]

#: Fewest untrapped runs at the plateau time for a speed to enter a fit (an SE needs 2;
#: 3 keeps conditions whose SE is itself very uncertain out).
MIN_RUNS = 3
#: A rise of the speed counts as an upturn when it exceeds this many combined SEs.
UPTURN_Z = 3.0


class LogLogFit(NamedTuple):
    """Result of :func:`loglog_fit`.

    ``se`` is the slope's standard error, ``se_stat * max(1, sqrt(chi2_dof))``;
    ``se_stat`` the one from the per-point errors alone; ``n`` the points fitted,
    ``groups`` the distinct groups among them, ``x_min, x_max`` their range.
    """

    slope: float
    se: float
    se_stat: float
    chi2_dof: float
    n: int
    groups: int
    x_min: float
    x_max: float


def loglog_fit(x: ArrayLike, y: ArrayLike, y_se: ArrayLike,
               groups: ArrayLike | None = None) -> LogLogFit:
    """Common slope ``b`` of ``ln y = a_g + b ln x`` by weighted least squares.

    Parameters
    ----------
    x, y, y_se : array_like, shape (n,)
        Positive abscissae, ordinates and standard errors of ``y``, all finite.
    groups : array_like, shape (n,), optional
        Group label of each point (e.g. ``l``); each group has its own amplitude
        ``a_g``, so that the slope measures the dependence within a group and an
        imperfect collapse between groups does not tilt it. Default: one group.

    Returns
    -------
    LogLogFit
        NaN slope and errors when the points do not determine it (fewer than
        ``groups + 1`` points, or no group with two distinct abscissae).
    """
    x, y, se = (np.asarray(a, dtype=float).reshape(-1) for a in (x, y, y_se))
    g = np.zeros(x.size) if groups is None else np.asarray(groups).reshape(-1)
    if not x.shape == y.shape == se.shape == g.shape:
        raise ValueError("x, y, y_se and groups must have one shape")
    if not (np.all(np.isfinite(x) & np.isfinite(y) & np.isfinite(se))
            and np.all(x > 0) and np.all(y > 0) and np.all(se > 0)):
        raise ValueError("loglog_fit needs finite x, y, y_se > 0 (select with usable())")
    labels, index = np.unique(g, return_inverse=True)
    k = labels.size
    design = np.zeros((x.size, k + 1))
    design[:, 0] = np.log(x)
    design[np.arange(x.size), 1 + index] = 1.0
    coef, se_stat, chi2_dof, birge = weighted_lstsq(design, np.log(y), se / y)
    xr = (float(x.min()), float(x.max())) if x.size else (math.nan, math.nan)
    return LogLogFit(float(coef[0]), float(se_stat[0] * birge), float(se_stat[0]), chi2_dof,
                     int(x.size), int(k), *xr)


def weighted_lstsq(design: np.ndarray, target: np.ndarray, sigma: np.ndarray,
                   ) -> tuple[np.ndarray, np.ndarray, float, float]:
    """Weighted least squares ``target ~ design @ coef`` with errors ``sigma``.

    Returns ``(coef, se, chi2_dof, birge)``: the standard errors ``se`` from the errors
    alone, ``chi2_dof = chi^2 / (n - p)`` and ``birge = max(1, sqrt(chi2_dof))`` (1 when
    ``n = p``); multiply ``se`` by ``birge`` for errors that also cover excess scatter.
    All NaN when the design is rank-deficient (fewer distinct abscissae than parameters).
    """
    n, p = design.shape
    a = design / sigma[:, None]
    b = target / sigma
    if n < p or np.linalg.matrix_rank(a) < p:
        return np.full(p, math.nan), np.full(p, math.nan), math.nan, math.nan
    coef, *_ = np.linalg.lstsq(a, b, rcond=None)
    se = np.sqrt(np.diag(np.linalg.inv(a.T @ a)))
    dof = n - p
    chi2_dof = float(np.sum((b - a @ coef) ** 2) / dof) if dof > 0 else math.nan
    birge = math.sqrt(chi2_dof) if dof > 0 and chi2_dof > 1 else 1.0
    return coef, se, chi2_dof, birge


def power_law_exponents(factors: Sequence[ArrayLike], y: ArrayLike, y_se: ArrayLike,
                        ) -> tuple[np.ndarray, np.ndarray, float]:
    """Exponents ``c_i`` of ``y = A prod_i f_i^c_i`` by weighted least squares in logs.

    ``factors`` are positive arrays of the shape of ``y`` (e.g. ``rho`` and ``l``).
    Returns ``(exponents, standard errors scaled by the Birge ratio, chi2_dof)``.
    """
    y, se = np.asarray(y, dtype=float).reshape(-1), np.asarray(y_se, dtype=float).reshape(-1)
    cols = [np.log(np.asarray(f, dtype=float).reshape(-1)) for f in factors]
    design = np.column_stack([*cols, np.ones(y.size)])
    coef, err, chi2_dof, birge = weighted_lstsq(design, np.log(y), se / y)
    return coef[:-1], err[:-1] * birge, chi2_dof


def usable(table: pd.DataFrame, value: str, se: str, min_runs: int = MIN_RUNS,
           count: str | None = None) -> tuple[np.ndarray, list[str]]:
    """Rows of ``table`` a fit of ``value`` may use, and the reasons the others may not.

    A row is left out when ``value`` is NaN or not positive, ``se`` is NaN or not
    positive (e.g. fewer than two runs), or ``count`` (e.g. ``n_plateau``) is below
    ``min_runs``. Returns the boolean mask and notes such as
    ``"3 condition(s) without a value"``.
    """
    v = table[value].to_numpy(dtype=float)
    e = table[se].to_numpy(dtype=float)
    reasons = np.full(len(table), "", dtype=object)
    if count is not None:
        n = table[count].to_numpy(dtype=float)
        reasons[~(n >= min_runs)] = f"fewer than {min_runs} runs"
    reasons[~(np.isfinite(e) & (e > 0))] = "without a standard error"
    reasons[~(np.isfinite(v) & (v > 0))] = "without a value"
    counts = Counter(r for r in reasons if r)
    notes = [f"{n} condition(s) {why}" for why, n in sorted(counts.items())]
    return reasons == "", notes


class Upturn(NamedTuple):
    """The largest rise of a speed along its (sorted) abscissa, for one rod length.

    ``i_dip < i_peak`` index the lowest point before and the highest after it that
    maximise ``ln v[i_peak] - ln v[i_dip]``; ``ratio = v[i_peak] / v[i_dip]`` with its
    standard error ``ratio_se``; ``z`` the rise in combined standard errors;
    ``significant`` is ``z > UPTURN_Z``; ``peak_interior``: a lower point follows the
    peak (a downturn, so the peak is a crossover and not the end of the data).
    ``i_dip = i_peak = -1`` when the speed never rises.
    """

    i_dip: int
    i_peak: int
    ratio: float
    ratio_se: float
    z: float
    significant: bool
    peak_interior: bool


def upturn(v: Sequence[float] | np.ndarray, se: Sequence[float] | np.ndarray,
           z_min: float = UPTURN_Z) -> Upturn:
    """:class:`Upturn` of speeds ``v`` (ordered by density) with standard errors ``se``."""
    v, se = np.asarray(v, dtype=float), np.asarray(se, dtype=float)
    best, dip, peak, low = 0.0, -1, -1, 0
    for j in range(1, v.size):
        if v[j - 1] < v[low]:
            low = j - 1
        rise = math.log(v[j] / v[low])
        if rise > best:
            best, dip, peak = rise, low, j
    if peak < 0:
        return Upturn(-1, -1, 1.0, math.nan, 0.0, False, False)
    ratio = float(v[peak] / v[dip])
    ratio_se = ratio * math.hypot(se[dip] / v[dip], se[peak] / v[peak])
    z = float((v[peak] - v[dip]) / math.hypot(se[dip], se[peak]))
    return Upturn(dip, peak, ratio, ratio_se, z, z > z_min, peak < v.size - 1)
