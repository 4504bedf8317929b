"""Cumulative descent speed and the pre-trapping plateau speed.

Implements the paper's drift observables (Nonmonotonic drift, Figs. 2(c,d) and 3):

- ``vbar_y(t) = t^-1 int_0^t v_y dt' = (y(t) - y(0)) / t`` per realization;
- ``<vbar_y>_untrap(t)``, averaged over the realizations still untrapped at ``t``, and
  ``<vbar_y>_all(t)``, averaged over all realizations with ``v_y = 0`` after trapping;
- the plateau speed ``-<vbar_y>_untrap`` at the latest ``t <= 5000`` at which at least
  70% (23 of 32) of the realizations remain untrapped.

Ensemble convention
-------------------
Ensemble functions take a common time grid ``t`` of shape ``(n,)`` with ``t[0] = 0`` and
positions ``y`` of shape ``(R, n)``. A realization that ended early (a trapped run stops at
its last sample ``<= t_trap``) is padded with NaN. Realization ``r`` counts as untrapped
at ``t`` when ``t < t_trap[r]`` (``t_trap[r]`` NaN: never trapped). In the "all" average a
trapped realization holds ``y(t) - y(0) = y_trap[r]`` for ``t > t_trap[r]``, so that it
contributes ``y_trap[r] / t``. NaN samples of an untrapped realization (a shorter run)
are left out of both averages. Times are in ``sqrt(d/g)``, lengths in ``d``.
"""

from __future__ import annotations

import math
from typing import NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from ._stats import mean_se

__all__ = [
    "EnsembleDescentSpeed",
    "PlateauSpeed",
    "cumulative_descent_speed",
    "ensemble_descent_speed",
    "plateau_speed",
    "required_untrapped",
]


class EnsembleDescentSpeed(NamedTuple):
    """Ensemble averages of ``vbar_y`` on the grid ``t``; every field has shape ``(n,)``.

    Means are NaN where no realization contributes, standard errors (``std(ddof=1)/sqrt(n)``)
    where fewer than two do.
    """

    t: NDArray[np.float64]
    mean_untrap: NDArray[np.float64]
    se_untrap: NDArray[np.float64]
    n_untrap: NDArray[np.int64]
    mean_all: NDArray[np.float64]
    se_all: NDArray[np.float64]
    n_all: NDArray[np.int64]


class PlateauSpeed(NamedTuple):
    """Plateau speed ``-<vbar_y>_untrap`` (positive when falling), its standard error
    across the untrapped realizations, the time ``t`` it was taken at and the number ``n``
    of realizations averaged. All NaN (and ``n = 0``) when no time qualifies."""

    speed: float
    se: float
    t: float
    n: int


def cumulative_descent_speed(t: ArrayLike, y: ArrayLike) -> NDArray[np.float64]:
    """Cumulative vertical velocity ``vbar_y(t) = (y(t) - y(0)) / t``.

    Parameters
    ----------
    t : array_like, shape (n,)
        Sample times with ``t[0] = 0``, in ``sqrt(d/g)``.
    y : array_like, shape (n,) or (R, n)
        Unwrapped vertical positions (units of ``d``); ``y[..., 0]`` is ``y(0)``.

    Returns
    -------
    ndarray, shape like ``y``
        ``vbar_y`` in ``sqrt(g d)``; negative when falling. NaN at ``t = 0`` (the limit is
        the initial velocity, which positions alone do not give) and where ``y`` is NaN.
    """
    t = np.asarray(t, dtype=float)
    y = np.asarray(y, dtype=float)
    _check_grid(t, y)
    dy = y - y[..., :1]
    out = np.full(dy.shape, np.nan)
    np.divide(dy, t, out=out, where=np.broadcast_to(t > 0, dy.shape))
    return out


def ensemble_descent_speed(
    t: ArrayLike, y: ArrayLike, t_trap: ArrayLike, y_trap: ArrayLike | None = None
) -> EnsembleDescentSpeed:
    """``<vbar_y>_untrap(t)`` and ``<vbar_y>_all(t)`` with standard errors and counts.

    Parameters
    ----------
    t : array_like, shape (n,)
        Common time grid, ``t[0] = 0``.
    y : array_like, shape (R, n)
        Positions of ``R`` realizations, NaN-padded after a run's last sample.
    t_trap : array_like, shape (R,)
        Trapping times; NaN for realizations never trapped.
    y_trap : array_like, shape (R,), optional
        Trapping displacements ``y(t_trap) - y(0)``. By default the last finite sample at
        ``t <= t_trap`` of each trapped realization (the rod is at rest there to 1e-5).

    Returns
    -------
    EnsembleDescentSpeed
        See the module docstring for who enters which average.
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    t_trap = np.asarray(t_trap, dtype=float).reshape(-1)
    vbar = cumulative_descent_speed(t, y)
    untrap, held = _masks(t, t_trap, y.shape[0])
    dy_trap = _trap_displacement(t, y, t_trap, y_trap)
    with np.errstate(invalid="ignore", divide="ignore"):
        held_vbar = dy_trap[:, None] / t[None, :]
    vbar_all = np.where(held, held_vbar, vbar)
    mean_u, se_u, n_u = mean_se(np.where(untrap, vbar, np.nan))
    mean_a, se_a, n_a = mean_se(vbar_all)
    return EnsembleDescentSpeed(t, mean_u, se_u, n_u, mean_a, se_a, n_a)


def required_untrapped(n_realizations: int, fraction: float = 0.7) -> int:
    """Least number of untrapped realizations that is at least ``fraction`` of them.

    ``ceil(fraction * R)`` with a guard against rounding (``0.7 * 10`` gives 7, not 8);
    23 for the paper's ``R = 32``.
    """
    if not 0.0 < fraction <= 1.0:
        raise ValueError(f"fraction must be in (0, 1], got {fraction!r}")
    return max(1, math.ceil(fraction * n_realizations - 1e-9))


def plateau_speed(
    t: ArrayLike,
    y: ArrayLike,
    t_trap: ArrayLike,
    fraction: float = 0.7,
    t_max: float = 5000.0,
) -> PlateauSpeed:
    """Plateau speed ``-<vbar_y>_untrap`` by the paper's 70% rule (Fig. 3).

    The time is the latest grid time ``0 < t <= t_max`` at which at least
    ``required_untrapped(R, fraction)`` realizations are untrapped (``t < t_trap``); the
    speed is minus the mean of ``vbar_y(t)`` over the untrapped realizations with data
    there, the standard error ``std(ddof=1) / sqrt(n)`` across them.

    Parameters
    ----------
    t : array_like, shape (n,)
        Common time grid, ``t[0] = 0``, in ``sqrt(d/g)``.
    y : array_like, shape (R, n)
        Positions, NaN-padded after a run's last sample.
    t_trap : array_like, shape (R,)
        Trapping times, NaN for untrapped realizations.
    fraction : float
        Least untrapped fraction, 0.7 in the paper.
    t_max : float
        Latest admissible time, 5000 in the paper.

    Returns
    -------
    PlateauSpeed
        ``(speed, se, t, n)``; speed in ``sqrt(g d)``.
    """
    t = np.asarray(t, dtype=float)
    y = np.atleast_2d(np.asarray(y, dtype=float))
    vbar = cumulative_descent_speed(t, y)
    return plateau_from_vbar(t, vbar, t_trap, fraction=fraction, t_max=t_max)


def plateau_from_vbar(
    t: ArrayLike,
    vbar: ArrayLike,
    t_trap: ArrayLike,
    fraction: float = 0.7,
    t_max: float = 5000.0,
) -> PlateauSpeed:
    """:func:`plateau_speed` from ``vbar_y`` already on the grid (``t`` need not start at 0).

    Parameters are those of :func:`plateau_speed` with ``vbar`` of shape ``(R, n)`` in
    place of ``y``; non-positive times are never chosen.
    """
    t = np.asarray(t, dtype=float)
    vbar = np.atleast_2d(np.asarray(vbar, dtype=float))
    t_trap = np.asarray(t_trap, dtype=float).reshape(-1)
    _check_grid(t, vbar)
    n_real = vbar.shape[0]
    if t_trap.shape != (n_real,):
        raise ValueError(f"t_trap must have shape ({n_real},), got {t_trap.shape}")
    need = required_untrapped(n_real, fraction)
    untrap, _ = _masks(t, t_trap, n_real)
    ok = (untrap.sum(axis=0) >= need) & (t > 0) & (t <= t_max)
    nan = PlateauSpeed(math.nan, math.nan, math.nan, 0)
    if not ok.any():
        return nan
    i = int(np.flatnonzero(ok)[-1])
    values = vbar[untrap[:, i], i]
    values = values[np.isfinite(values)]
    if values.size == 0:
        return nan
    se = float(np.std(values, ddof=1) / math.sqrt(values.size)) if values.size > 1 else math.nan
    return PlateauSpeed(-float(np.mean(values)), se, float(t[i]), int(values.size))


# -- helpers ---------------------------------------------------------------------------
def _check_grid(t: NDArray[np.float64], y: NDArray[np.float64]) -> None:
    if t.ndim != 1 or y.shape[-1] != t.size:
        raise ValueError(f"t must have shape (n,) matching y's last axis; got {t.shape}, {y.shape}")


def _masks(
    t: NDArray[np.float64], t_trap: NDArray[np.float64], n_real: int
) -> tuple[NDArray[np.bool_], NDArray[np.bool_]]:
    """``untrap[r, i]``: ``t[i] < t_trap[r]``; ``held[r, i]``: ``t[i] > t_trap[r]``."""
    if t_trap.shape != (n_real,):
        raise ValueError(f"t_trap must have shape ({n_real},), got {t_trap.shape}")
    never = np.isnan(t_trap)[:, None]
    untrap = never | (t[None, :] < t_trap[:, None])
    held = ~never & (t[None, :] > t_trap[:, None])
    return untrap, held


def _trap_displacement(
    t: NDArray[np.float64],
    y: NDArray[np.float64],
    t_trap: NDArray[np.float64],
    y_trap: ArrayLike | None,
) -> NDArray[np.float64]:
    if y_trap is not None:
        out = np.asarray(y_trap, dtype=float).reshape(-1)
        if out.shape != t_trap.shape:
            raise ValueError(f"y_trap must have shape {t_trap.shape}, got {out.shape}")
        return out
    out = np.full(t_trap.shape, np.nan)
    for r in np.flatnonzero(np.isfinite(t_trap)):
        good = np.flatnonzero(np.isfinite(y[r]) & (t <= t_trap[r]))
        if good.size:
            out[r] = y[r, good[-1]] - y[r, 0]
    return out
