"""Log-log slopes and the paper's scaled variables.

The collapses of the paper (units ``m = d = g = 1`` by default, but ``d`` and ``g`` are
kept explicit so the functions are dimensionally honest):

====================================  ==========================  =========
ordinate                              abscissa                    figure
====================================  ==========================  =========
``v / sqrt(g l)``                     ``rho l^2``                 3(b)
``v d^(1/3) / (sqrt(g) l^(5/6))``     ``rho d^(1/3) l^(5/3)``     3(c)
``tau_rot sqrt(g / l)``               ``rho l^2``                 4
``tau_rot sqrt(g / d)``               ``rho d^2``                 4 (inset)
``P(-y_trap > -y)``                   ``-y rho^3 l^2 d^3``        5(a)
``-<y_trap> l^2 / d^3``               ``rho d^2``                 5(b)
====================================  ==========================  =========

Here ``v = -<vbar_y>`` is the plateau descent speed. :data:`PAPER_SLOPES` lists the guide
slopes the paper draws on those axes.
"""

from __future__ import annotations

import math
from typing import NamedTuple, cast

import numpy as np
from numpy.typing import ArrayLike, NDArray

__all__ = [
    "PAPER_SLOPES",
    "LocalSlopes",
    "SlopeFit",
    "local_slopes",
    "power_law_slope",
    "rho_d2",
    "rho_d13_l53",
    "rho_l2",
    "scaled_fall_distance",
    "scaled_speed_dense",
    "scaled_speed_dilute",
    "scaled_tau_rot",
    "scaled_tau_rot_d",
    "scaled_trap_distance",
]

#: Guide slopes of the paper: Fig. 3(b) -1/2 (dilute), 1 (intermediate); Fig. 3(c) 1
#: (intermediate), -1/2 (dense); Fig. 4: 1/2 (rho l^2 < 1), 1 (rho l^2 > 1); Fig. 5(b): -3.
PAPER_SLOPES = {
    "speed_dilute": -0.5,
    "speed_intermediate": 1.0,
    "speed_dense": -0.5,
    "tau_rot_dilute": 0.5,
    "tau_rot_intermediate": 1.0,
    "trap_distance": -3.0,
}

Array = NDArray[np.float64]


class SlopeFit(NamedTuple):
    """Slope of ``log y`` against ``log x`` and its standard error."""

    slope: float
    se: float


def power_law_slope(
    x: ArrayLike,
    y: ArrayLike,
    y_se: ArrayLike | None = None,
    x_range: tuple[float, float] | None = None,
) -> SlopeFit:
    """Least-squares slope ``b`` of ``ln y = a + b ln x``, optionally over a range of ``x``.

    Without ``y_se`` the fit is unweighted and the standard error comes from the residual
    scatter (``n - 2`` degrees of freedom; NaN for two points). With ``y_se`` the points
    are weighted by ``(y / y_se)^2`` (the first-order error of ``ln y``) and the standard
    error is ``sqrt(sum w / (sum w sum w ln^2 x - (sum w ln x)^2))``, taking the errors as
    absolute (not rescaled by the reduced chi-square).

    Parameters
    ----------
    x, y : array_like, shape (n,)
        Positive data; points with NaN or infinite ``x``, ``y`` (or ``y_se``) are dropped.
    y_se : array_like, shape (n,), optional
        Standard errors of ``y``, positive.
    x_range : (float, float), optional
        Inclusive ``[x_min, x_max]`` of the points fitted.

    Returns
    -------
    SlopeFit
        ``(slope, se)``.
    """
    x = np.asarray(x, dtype=float).reshape(-1)
    y = np.asarray(y, dtype=float).reshape(-1)
    se = np.ones_like(y) if y_se is None else np.asarray(y_se, dtype=float).reshape(-1)
    if not x.shape == y.shape == se.shape:
        raise ValueError(f"x, y and y_se must have one shape, got {x.shape}, {y.shape}, {se.shape}")
    keep = np.isfinite(x) & np.isfinite(y) & np.isfinite(se)
    if x_range is not None:
        keep &= (x >= x_range[0]) & (x <= x_range[1])
    x_fit, y_fit, se_fit = x[keep], y[keep], se[keep]
    if x_fit.size < 2:
        raise ValueError(f"need at least two finite points in range, got {x_fit.size}")
    if np.any(x_fit <= 0) or np.any(y_fit <= 0):
        raise ValueError("power-law fits need x > 0 and y > 0 (pass -y for negative data)")
    if y_se is not None and np.any(se_fit <= 0):
        raise ValueError("y_se must be > 0")
    lx, ly = np.log(x_fit), np.log(y_fit)
    w = np.ones_like(lx) if y_se is None else (y_fit / se_fit) ** 2
    sw, swx, swy = w.sum(), (w * lx).sum(), (w * ly).sum()
    det = sw * (w * lx * lx).sum() - swx**2
    if not det > 0:
        raise ValueError("x must take at least two distinct values")
    slope = (sw * (w * lx * ly).sum() - swx * swy) / det
    if y_se is not None:
        return SlopeFit(float(slope), math.sqrt(sw / det))
    if x_fit.size < 3:
        return SlopeFit(float(slope), math.nan)
    intercept = (swy - slope * swx) / sw
    rss = float(np.sum((ly - intercept - slope * lx) ** 2))
    return SlopeFit(float(slope), math.sqrt(rss / (x_fit.size - 2) * sw / det))


class LocalSlopes(NamedTuple):
    """Slopes of ``ln|y|`` against ``ln x`` between neighbouring points; each field has
    shape ``(n - 1,)``."""

    x_mid: Array
    slope: Array
    slope_se: Array


def local_slopes(x: ArrayLike, y: ArrayLike, y_se: ArrayLike | None = None) -> LocalSlopes:
    """Local log-log slopes between neighbours, at the geometric midpoints.

    Between points ``i`` and ``j = i + 1``::

        x_mid = sqrt(x_i x_j)
        slope = (ln|y_j| - ln|y_i|) / (ln x_j - ln x_i)
        slope_se = sqrt((se_i / y_i)^2 + (se_j / y_j)^2) / |ln x_j - ln x_i|

    the first-order error of the slope for independent errors ``se`` of ``y``. For a power
    law ``y = A x^b`` every slope is ``b``; for a smooth curve the slope is its
    log-derivative ``d ln|y| / d ln x`` at ``x_mid`` up to second order in the log-step
    (the secant of a curve in ``ln x`` equals its tangent at the midpoint to that order).

    Parameters
    ----------
    x : array_like, shape (n,)
        Abscissae, finite, positive and strictly monotonic (the order given is the order
        of the neighbours), ``n >= 2``.
    y : array_like, shape (n,)
        Ordinates, non-zero (the sign is ignored); NaN marks a missing point, which makes
        the two slopes that touch it NaN (no slope is taken across a gap).
    y_se : array_like, shape (n,), optional
        Standard errors of ``y``, ``>= 0`` or NaN (missing). Without them ``slope_se`` is NaN.

    Returns
    -------
    LocalSlopes
        ``(x_mid, slope, slope_se)``, each of shape ``(n - 1,)``; ``x_mid`` in the units
        of ``x``, the slopes dimensionless.

    Raises
    ------
    ValueError
        Naming the argument: shapes that differ, fewer than two points, an ``x`` that is
        not finite, positive and strictly monotonic, a zero or infinite ``y``, a negative
        or infinite ``y_se``.
    """
    x_arr = np.asarray(x, dtype=float)
    y_arr = np.asarray(y, dtype=float)
    if x_arr.ndim != 1 or y_arr.shape != x_arr.shape:
        raise ValueError(f"x and y must be 1-d of one shape, got x {x_arr.shape}, y {y_arr.shape}")
    if x_arr.size < 2:
        raise ValueError(f"x: need at least two points for a slope, got {x_arr.size}")
    if not np.all(np.isfinite(x_arr)) or np.any(x_arr <= 0):
        raise ValueError("x must be finite and > 0 (its logarithm is taken)")
    step = np.diff(np.log(x_arr))
    if not (np.all(step > 0) or np.all(step < 0)):
        raise ValueError("x must be strictly monotonic (neighbours are taken in the order given)")
    if np.any(y_arr == 0) or np.any(np.isinf(y_arr)):
        raise ValueError("y must be non-zero and finite (NaN marks a missing point)")
    ly = np.log(np.abs(y_arr))
    x_mid = np.sqrt(x_arr[:-1] * x_arr[1:])
    slope = np.diff(ly) / step
    if y_se is None:
        return LocalSlopes(x_mid, slope, np.full(slope.shape, np.nan))
    se = np.asarray(y_se, dtype=float)
    if se.shape != x_arr.shape:
        raise ValueError(f"y_se must have the shape of y {y_arr.shape}, got {se.shape}")
    if np.any(se < 0) or np.any(np.isinf(se)):
        raise ValueError("y_se must be >= 0 and finite (NaN marks a missing error)")
    rel = se / np.abs(y_arr)
    slope_se = np.hypot(rel[:-1], rel[1:]) / np.abs(step)
    return LocalSlopes(x_mid, slope, slope_se)


def rho_l2(rho: ArrayLike, l: ArrayLike) -> Array:
    """Obstacles swept in a large rotation, ``rho l^2`` (Figs. 3(b), 4)."""
    return cast(Array, np.asarray(rho, dtype=float) * np.asarray(l, dtype=float) ** 2)


def rho_d2(rho: ArrayLike, d: ArrayLike = 1.0) -> Array:
    """Density in units of the rod diameter, ``rho d^2`` (Figs. 3(a), 4 inset, 5(b))."""
    return cast(Array, np.asarray(rho, dtype=float) * np.asarray(d, dtype=float) ** 2)


def rho_d13_l53(rho: ArrayLike, l: ArrayLike, d: ArrayLike = 1.0) -> Array:
    """Abscissa of the intermediate/dense collapse, ``rho d^(1/3) l^(5/3)`` (Fig. 3(c))."""
    d = np.asarray(d, dtype=float)
    out = np.asarray(rho, dtype=float) * np.cbrt(d) * np.asarray(l, dtype=float) ** (5 / 3)
    return cast(Array, out)


def scaled_speed_dilute(v: ArrayLike, l: ArrayLike, g: ArrayLike = 1.0) -> Array:
    """Descent speed over the free-fall speed on a rod length, ``v / sqrt(g l)`` (Fig. 3(b))."""
    out = np.asarray(v, dtype=float) / np.sqrt(np.asarray(g, dtype=float) * np.asarray(l))
    return cast(Array, out)


def scaled_speed_dense(v: ArrayLike, l: ArrayLike, d: ArrayLike = 1.0, g: ArrayLike = 1.0) -> Array:
    """Intermediate/dense collapse of the speed, ``v d^(1/3) / (sqrt(g) l^(5/6))`` (Fig. 3(c))."""
    l = np.asarray(l, dtype=float)
    return np.asarray(v, dtype=float) * np.cbrt(d) / (np.sqrt(g) * l ** (5 / 6))


def scaled_tau_rot(tau: ArrayLike, l: ArrayLike, g: ArrayLike = 1.0) -> Array:
    """Rotational relaxation time in units of ``sqrt(l/g)``: ``tau_rot sqrt(g/l)`` (Fig. 4)."""
    out = np.asarray(tau, dtype=float) * np.sqrt(np.asarray(g, dtype=float) / np.asarray(l))
    return cast(Array, out)


def scaled_tau_rot_d(tau: ArrayLike, d: ArrayLike = 1.0, g: ArrayLike = 1.0) -> Array:
    """``tau_rot sqrt(g/d)`` (Fig. 4, inset)."""
    out = np.asarray(tau, dtype=float) * np.sqrt(np.asarray(g, dtype=float) / np.asarray(d))
    return cast(Array, out)


def scaled_fall_distance(
    fall: ArrayLike, rho: ArrayLike, l: ArrayLike, d: ArrayLike = 1.0
) -> Array:
    """Fall distance ``-y`` scaled by the trapping rate per length, ``-y rho^3 l^2 d^3``
    (abscissa of the survival collapse, Fig. 5(a))."""
    rho, l, d = (np.asarray(a, dtype=float) for a in (rho, l, d))
    return cast(Array, np.asarray(fall, dtype=float) * rho**3 * l**2 * d**3)


def scaled_trap_distance(mean: ArrayLike, l: ArrayLike, d: ArrayLike = 1.0) -> Array:
    """Mean trapping distance ``-<y_trap>`` scaled as ``-<y_trap> l^2 / d^3`` (Fig. 5(b))."""
    l, d = np.asarray(l, dtype=float), np.asarray(d, dtype=float)
    return cast(Array, np.asarray(mean, dtype=float) * l**2 / d**3)
