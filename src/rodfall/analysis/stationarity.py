"""Whether a condition's descent speed is stationary: the cumulative speed at two times.

The paper reads the plateau speed ``-<vbar_y>_untrap`` at one time (the 70% rule, Fig. 3)
and takes it as the terminal speed. Whether the speed has stopped changing by then is a
measurement: this module compares, over the runs of a condition that are untrapped
through the end of the window ``t_end``, the cumulative speed

    v(t) = -(y(t) - y(0)) / t

at ``t_half = fraction * t_end`` (default ``t_end / 2``) with ``v(t_end)``, and the speed
over the last part of the window, ``v_late = -(y(t_end) - y(t_half)) / (t_end - t_half)``,
with the part before (``v(t_half)``).

Error of the rise: both speeds come from the same runs and ``v(t_end)`` contains
``v(t_half)`` (``v(t_end) = f v(t_half) + (1 - f) v_late``), so they are positively
correlated and the quadrature sum of their standard errors overstates the error of their
difference. The standard error of the rise is taken from the per-run differences
``v_r(t_end) - v_r(t_half)`` (``std(ddof=1) / sqrt(n)``), which includes that
correlation. A condition is *not stationary* when the rise is beyond
:data:`STATIONARY_Z` = 3 of those standard errors, either way: over the 75 conditions of
the three longest rods of the paper grid a two-sided 3-SE threshold raises a false alarm
at about 0.2 of them (0.27% each for Gaussian means; 0.5% with Student's t of 31
degrees of freedom), where 2 SE would flag 3 or 4 stationary conditions by chance.

Units: times in ``sqrt(d/g)``, speeds in ``sqrt(g d)`` (positive when falling).
"""

from __future__ import annotations

import math
from collections.abc import Iterable, Mapping, Sequence
from typing import Any, NamedTuple

import numpy as np
import pandas as pd
from numpy.typing import ArrayLike, NDArray

from .drift import PlateauSpeed, plateau_from_vbar
from .fits import MIN_RUNS

__all__ = ["STATIONARITY_KEYS", "STATIONARY_Z", "Stationarity", "condition_stationarity",
           "records_plateau", "run_displacement", "speed_stationarity", "stationarity_table"]

#: A condition is not stationary when ``|v(t_end) - v(t_half)|`` exceeds this many
#: standard errors of the paired difference (see the module docstring).
STATIONARY_Z = 3.0

#: Columns of :func:`stationarity_table` after ``l, rho_l2`` (and ``mu``).
STATIONARITY_KEYS = (
    "t_half", "t_end", "n_stationarity", "speed_half", "speed_half_se", "speed_end",
    "speed_end_se", "speed_late", "speed_late_se", "rise", "rise_se", "rise_z", "stationary",
)  # fmt: skip


class Stationarity(NamedTuple):
    """Speeds of one condition at ``t_half`` and ``t_end`` over its ``n`` runs untrapped
    through ``t_end``.

    ``speed_half``, ``speed_end``: mean cumulative speeds; ``speed_late``: mean speed over
    ``(t_half, t_end]``; each with its standard error across runs. ``rise``:
    ``speed_end / speed_half - 1`` (relative), ``rise_se`` its standard error from the
    paired differences; ``rise_z``: ``(speed_end - speed_half)`` in paired standard
    errors. ``stationary``: ``"yes"``, ``"rising"``, ``"falling"`` (beyond
    :data:`STATIONARY_Z`) or ``"not measured"`` (fewer than ``min_runs`` runs).
    """

    t_half: float
    t_end: float
    n: int
    speed_half: float
    speed_half_se: float
    speed_end: float
    speed_end_se: float
    speed_late: float
    speed_late_se: float
    rise: float
    rise_se: float
    rise_z: float
    stationary: str


def _mean_se(values: NDArray[np.float64]) -> tuple[float, float]:
    if values.size < 2:
        return (float(values.mean()) if values.size else math.nan), math.nan
    return float(values.mean()), float(values.std(ddof=1) / math.sqrt(values.size))


def speed_stationarity(
    fall_half: ArrayLike,
    fall_end: ArrayLike,
    t_half: float,
    t_end: float,
    *,
    min_runs: int = MIN_RUNS,
    z_max: float = STATIONARY_Z,
) -> Stationarity:
    """:class:`Stationarity` from the fall distances of the runs at two times.

    Parameters
    ----------
    fall_half, fall_end : array_like, shape (R,)
        ``y(0) - y(t)`` of each run (in ``d``, positive when falling) at ``t_half`` and
        ``t_end``; NaN for a run that does not count (trapped before ``t_end``, or
        ended before it). A run counts only where both are finite.
    t_half, t_end : float
        The two times, ``0 < t_half < t_end``.
    min_runs : int
        Fewest runs for a measurement (the fits' :data:`~.fits.MIN_RUNS`).
    z_max : float
        Threshold of the flag, in standard errors of the paired difference.
    """
    a = np.asarray(fall_half, dtype=float).reshape(-1)
    b = np.asarray(fall_end, dtype=float).reshape(-1)
    if a.shape != b.shape:
        raise ValueError(f"fall_half and fall_end must have one shape, got {a.shape}, {b.shape}")
    if not (0 < t_half < t_end and math.isfinite(t_end)):
        raise ValueError(f"need 0 < t_half < t_end, got t_half={t_half!r}, t_end={t_end!r}")
    keep = np.isfinite(a) & np.isfinite(b)
    v_half, v_end = a[keep] / t_half, b[keep] / t_end
    v_late = (b[keep] - a[keep]) / (t_end - t_half)
    n = int(keep.sum())
    (mh, sh), (me, se_end), (ml, sl) = (_mean_se(v) for v in (v_half, v_end, v_late))
    diff_mean, diff_se = _mean_se(v_end - v_half)
    if n < max(min_runs, 2) or not diff_se >= 0:
        return Stationarity(t_half, t_end, n, mh, sh, me, se_end, ml, sl, math.nan, math.nan,
                            math.nan, "not measured")
    rise = me / mh - 1.0 if mh != 0 else math.nan
    rise_se = diff_se / abs(mh) if mh != 0 else math.nan
    if diff_se > 0:
        z = diff_mean / diff_se
    else:  # every run rose by the same amount: any non-zero rise is beyond every threshold
        z = math.copysign(math.inf, diff_mean) if diff_mean else 0.0
    state = "rising" if z > z_max else "falling" if z < -z_max else "yes"
    return Stationarity(t_half, t_end, n, mh, sh, me, se_end, ml, sl, rise, rise_se,
                        float(z), state)


def run_displacement(t: ArrayLike, vbar: ArrayLike, at: float) -> float:
    """Fall distance ``y(0) - y(at)`` of one run from its cumulative speed on a grid.

    ``-t vbar_y`` interpolated linearly in ``t`` (exact at grid times; between them the
    error is the fluctuation of the fall about a straight line over one grid step). NaN
    when ``at`` lies outside ``[t[0], t[-1]]`` (to a relative 1e-9).

    Parameters
    ----------
    t : array_like, shape (m,)
        Increasing times of the record (a record's ``t_coarse``), ``> 0``.
    vbar : array_like, shape (m,)
        ``vbar_y`` there (a record's ``vbar_y``; negative when falling).
    at : float
        The time wanted.
    """
    t_arr = np.asarray(t, dtype=float).reshape(-1)
    fall = -t_arr * np.asarray(vbar, dtype=float).reshape(-1)
    if t_arr.size == 0 or fall.shape != t_arr.shape:
        raise ValueError("t and vbar must be 1-d of one non-zero length")
    tol = 1e-9 * abs(at)
    if at < t_arr[0] - tol or at > t_arr[-1] + tol:
        return math.nan
    return float(np.interp(at, t_arr, fall))


def condition_stationarity(
    records: Sequence[Mapping[str, Any]],
    t_end: float | None = None,
    fraction: float = 0.5,
    *,
    min_runs: int = MIN_RUNS,
    z_max: float = STATIONARY_Z,
) -> Stationarity:
    """:func:`speed_stationarity` of one condition from its run records.

    Parameters
    ----------
    records : sequence of dict
        Run records (:func:`~.records.run_record`: ``t_coarse``, ``vbar_y``,
        ``trapped``, ``t_end``), as a campaign or its export gives them.
    t_end : float, optional
        End of the window; default the latest ``t_end`` of the records (the run time
        ``T``). Runs trapped, or ended, before it do not count.
    fraction : float
        ``t_half = fraction * t_end``, in ``(0, 1)``.
    """
    if not records:
        raise ValueError("records: need at least one record")
    if not 0 < fraction < 1:
        raise ValueError(f"fraction must be in (0, 1), got {fraction!r}")
    end = max(float(r["t_end"]) for r in records) if t_end is None else float(t_end)
    half = fraction * end
    a, b = [], []
    for r in records:
        if bool(r["trapped"]):
            a.append(math.nan)
            b.append(math.nan)
            continue
        a.append(run_displacement(r["t_coarse"], r["vbar_y"], half))
        b.append(run_displacement(r["t_coarse"], r["vbar_y"], end))
    return speed_stationarity(a, b, half, end, min_runs=min_runs, z_max=z_max)


def records_plateau(records: Sequence[Mapping[str, Any]], fraction: float = 0.7,
                    t_max: float = math.inf) -> PlateauSpeed:
    """The paper's 70% rule (:func:`~.drift.plateau_from_vbar`) on records whose grids
    differ (an export's thinned records: each run's own log grid up to its end).

    Every run's fall is interpolated (:func:`run_displacement`) onto the grid of the
    longest record, up to its own end; a trapped run counts as untrapped before its
    ``t_trap``. With ``t_max = inf`` the plateau is read at the latest grid time with at
    least ``fraction`` of the runs untrapped: the run's ``T`` where few trap.
    """
    if not records:
        raise ValueError("records: need at least one record")
    longest = max(records, key=lambda r: float(r["t_end"]))
    grid = np.asarray(longest["t_coarse"], dtype=float)
    vbar = np.full((len(records), grid.size), np.nan)
    for i, r in enumerate(records):
        for j, t in enumerate(grid):
            vbar[i, j] = -run_displacement(r["t_coarse"], r["vbar_y"], float(t)) / t
    t_trap = np.array([float(r["t_trap"]) if bool(r["trapped"]) else math.nan
                       for r in records])
    return plateau_from_vbar(grid, vbar, t_trap, fraction=fraction, t_max=t_max)


def stationarity_table(
    conditions: Iterable[tuple[Mapping[str, float], Sequence[Mapping[str, Any]]]],
    fraction: float = 0.5,
) -> pd.DataFrame:
    """One row per condition: its labels (``l``, ``rho_l2``, ...) and
    :data:`STATIONARITY_KEYS` from :func:`condition_stationarity` at the records' own
    ``T``.

    Parameters
    ----------
    conditions : iterable of (labels, records)
        ``labels`` a mapping such as ``{"l": 1000.0, "rho_l2": 73.4, "mu": 0.0}``,
        ``records`` that condition's run records.
    """
    rows = []
    for labels, records in conditions:
        s = condition_stationarity(records, fraction=fraction)
        rows.append({**labels, **dict(zip(STATIONARITY_KEYS, (
            s.t_half, s.t_end, s.n, s.speed_half, s.speed_half_se, s.speed_end,
            s.speed_end_se, s.speed_late, s.speed_late_se, s.rise, s.rise_se, s.rise_z,
            s.stationary), strict=True))})
    return pd.DataFrame(rows)
