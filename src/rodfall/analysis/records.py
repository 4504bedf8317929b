"""Per-run records and the per-condition summary row of a sweep.

:func:`run_record` reduces one trajectory to the few numbers and short arrays a sweep
keeps per run; :func:`summarize_condition` turns the records of one ``(l, rho l^2)``
condition into one row of the summary table, from those records alone.

Record keys (a plain ``dict``; scalars are Python ``float``/``bool``/``int``, arrays are
float64 ``ndarray`` — HDF5 attributes and datasets respectively):

=============  ======  =====================================================================
key            shape   meaning
=============  ======  =====================================================================
``l``          ()      rod length (NaN if unknown)
``rho_l2``     ()      ``rho l^2`` (NaN if unknown)
``sample_dt``  ()      sample interval of the trajectory
``max_lag``    ()      lag window used for ``C``
``coarse_dt``  ()      step of the uniform part of the coarse grid
``trapped``    ()      bool
``t_trap``     ()      trapping time, NaN if untrapped
``y_trap``     ()      ``y(t_trap) - y(0)``, NaN if untrapped
``fall``       ()      ``-y_trap`` if trapped, else ``y(0) - y(end)`` (censored)
``t_end``      ()      time of the last sample
``n_samples``  ()      number of samples
``t_coarse``   (m,)    coarse times (see :func:`coarse_indices`), all ``<= t_end``
``vbar_y``     (m,)    ``(y(t) - y(0)) / t`` at ``t_coarse``
``lags``       (k,)    log-spaced lags (see :func:`~rodfall.analysis.rotation.lag_indices`)
``C``          (k,)    per-run ``<cos 2[theta(t0 + t) - theta(t0)]>`` at ``lags``
=============  ======  =====================================================================

Runs of one condition share ``sample_dt``, so their coarse times and lags are prefixes of
one grid; a trapped run's are just shorter.
"""

from __future__ import annotations

import math
from collections.abc import Mapping, Sequence
from typing import Any, Literal

import numpy as np
from numpy.typing import ArrayLike, NDArray

from .drift import EnsembleDescentSpeed, ensemble_descent_speed, plateau_from_vbar
from .rotation import ensemble_orientation_correlation, lag_window, orientation_correlation
from .rotation import tau_rot as _tau_rot
from .trapping import MIN_TRAPS, mean_trap_distance

__all__ = [
    "RECORD_KEYS",
    "SUMMARY_KEYS",
    "coarse_indices",
    "condition_descent_speed",
    "run_record",
    "summarize_condition",
]

RECORD_KEYS = (
    "l", "rho_l2", "sample_dt", "max_lag", "coarse_dt", "trapped", "t_trap", "y_trap",
    "fall", "t_end", "n_samples", "t_coarse", "vbar_y", "lags", "C",
)  # fmt: skip
SUMMARY_KEYS = (
    "l", "rho_l2", "n_runs", "n_trapped", "plateau_speed", "plateau_speed_se", "t_plateau",
    "n_plateau", "tau_rot", "tau_rot_err", "tau_rot_reason", "y_trap_mean", "y_trap_se",
)  # fmt: skip


def coarse_indices(
    n_samples: int, sample_dt: float, coarse_dt: float = 1.0, n_log: int = 40
) -> NDArray[np.int64]:
    """Sample indices of the coarse grid on which a record keeps ``vbar_y``.

    ``n_log`` log-spaced samples from ``sample_dt`` to ``coarse_dt`` (the acceleration
    phase), then every ``coarse_dt`` (rounded to whole samples), cut at the last sample.
    The grid depends only on ``sample_dt`` and ``coarse_dt``, so the plateau time that
    :func:`summarize_condition` finds lies within one grid step before the sample-grid one.
    """
    step = max(1, round(coarse_dt / sample_dt))
    early = np.rint(np.geomspace(1, step, max(n_log, 2))).astype(np.int64)
    idx = np.unique(np.concatenate([early, np.arange(step, n_samples, step)]))
    return idx[idx <= n_samples - 1]


def run_record(
    trajectory: Any = None,
    *,
    t: ArrayLike | None = None,
    y: ArrayLike | None = None,
    theta: ArrayLike | None = None,
    trapped: bool | None = None,
    t_trap: float = math.nan,
    y_trap: float = math.nan,
    l: float = math.nan,
    rho_l2: float = math.nan,
    max_lag: float | None = None,
    coarse_dt: float = 1.0,
    per_decade: int = 10,
) -> dict[str, Any]:
    """Reduce one run to its record (keys in the module docstring).

    Parameters
    ----------
    trajectory : object, optional
        Anything with arrays ``t, y, theta`` (samples at ``t = i sample_dt`` from 0),
        scalars ``trapped, t_trap, y_trap`` and ``params`` with ``l, rho_l2, run_time``.
        Give either it or the arrays below.
    t, y, theta : array_like, shape (n,)
        Times (``t[0] = 0``, uniform), unwrapped ``y`` (in ``d``) and ``theta`` (rad).
    trapped, t_trap, y_trap
        Trapping outcome; ``trapped`` defaults to ``t_trap`` being finite.
    l, rho_l2 : float
        Condition labels stored in the record.
    max_lag : float, optional
        Lag window for ``C``; default :func:`~rodfall.analysis.rotation.lag_window` of
        ``l`` (half of ``params.run_time`` when a trajectory is given).
    coarse_dt : float
        Uniform step of the coarse ``vbar_y`` grid (see :func:`coarse_indices`).
    per_decade : int
        Density of the log lag grid.
    """
    if trajectory is not None:
        if any(a is not None for a in (t, y, theta)):
            raise ValueError("give either a trajectory or the arrays t, y, theta, not both")
        t, y, theta = trajectory.t, trajectory.y, trajectory.theta
        trapped, t_trap, y_trap = trajectory.trapped, trajectory.t_trap, trajectory.y_trap
        params = getattr(trajectory, "params", None)
        if params is not None:
            l, rho_l2 = params.l, params.rho_l2
            run_time = getattr(params, "run_time", None)
            if max_lag is None and run_time is not None:
                max_lag = lag_window(l, run_time)
    if t is None or y is None or theta is None:
        raise ValueError("need t, y and theta (or a trajectory)")
    t, y, theta = (np.asarray(a, dtype=float).reshape(-1) for a in (t, y, theta))
    if not t.shape == y.shape == theta.shape or t.size < 2:
        raise ValueError("t, y and theta must be 1-d of one length >= 2")
    sample_dt = float(t[1] - t[0])
    if not (sample_dt > 0 and abs(t[0]) <= 1e-9 * sample_dt):
        raise ValueError("t must start at 0 and increase")
    if np.max(np.abs(np.diff(t) - sample_dt)) > 1e-6 * sample_dt:
        raise ValueError("t must be uniformly spaced")
    t_trap, y_trap = float(t_trap), float(y_trap)
    trapped = bool(math.isfinite(t_trap)) if trapped is None else bool(trapped)
    if trapped and not math.isfinite(t_trap):
        raise ValueError("a trapped run needs a finite t_trap")
    if not trapped:
        t_trap = y_trap = math.nan
    elif not math.isfinite(y_trap):
        y_trap = float(y[-1] - y[0])
    if max_lag is None:
        if not math.isfinite(l):
            raise ValueError("give max_lag (or l) for the lag window")
        max_lag = lag_window(l)
    idx = coarse_indices(t.size, sample_dt, coarse_dt)
    lags, corr = orientation_correlation(theta, sample_dt, max_lag, per_decade=per_decade)
    return {
        "l": float(l),
        "rho_l2": float(rho_l2),
        "sample_dt": sample_dt,
        "max_lag": float(max_lag),
        "coarse_dt": float(coarse_dt),
        "trapped": trapped,
        "t_trap": t_trap,
        "y_trap": y_trap,
        "fall": -y_trap if trapped else float(y[0] - y[-1]),
        "t_end": float(t[-1]),
        "n_samples": int(t.size),
        "t_coarse": t[idx],
        "vbar_y": (y[idx] - y[0]) / t[idx],
        "lags": lags,
        "C": corr,
    }


def _common_grid(
        records: Sequence[Mapping[str, Any]]) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
    """Coarse times of the longest record and ``vbar_y`` of all, NaN-padded."""
    longest = max(records, key=lambda r: len(r["t_coarse"]))
    grid = np.asarray(longest["t_coarse"], dtype=float)
    table = np.full((len(records), grid.size), np.nan)
    for i, rec in enumerate(records):
        times = np.asarray(rec["t_coarse"], dtype=float)
        if not np.allclose(times, grid[: times.size], rtol=1e-9, atol=0.0):
            raise ValueError("records of one condition must share their coarse time grid")
        table[i, : times.size] = rec["vbar_y"]
    return grid, table


def _label(records: Sequence[dict[str, Any]], key: str) -> float:
    values = np.array([float(r[key]) for r in records])
    if np.all(np.isnan(values)):
        return math.nan
    if not np.allclose(values, values[0], rtol=1e-12, atol=0.0):
        raise ValueError(f"records mix several values of {key!r}: {np.unique(values)}")
    return float(values[0])


def condition_descent_speed(records: Sequence[Mapping[str, Any]]) -> EnsembleDescentSpeed:
    """``<vbar_y>_untrap`` and ``<vbar_y>_all`` of a condition from its records.

    On ``t = 0`` followed by the records' coarse grid (see
    :func:`~rodfall.analysis.drift.ensemble_descent_speed`; trapped runs hold their
    ``y_trap`` in the "all" average).
    """
    grid, vbar = _common_grid(records)
    t = np.concatenate([[0.0], grid])
    y = np.concatenate([np.zeros((len(records), 1)), vbar * grid], axis=1)
    t_trap = [r["t_trap"] for r in records]
    y_trap = [r["y_trap"] for r in records]
    return ensemble_descent_speed(t, y, t_trap, y_trap)


def summarize_condition(
    records: Sequence[dict[str, Any]],
    *,
    fraction: float = 0.7,
    t_max: float = 5000.0,
    min_traps: int = MIN_TRAPS,
    method: Literal["mle", "lsq"] = "mle",
    max_lag: float | None = None,
) -> dict[str, Any]:
    """One summary row (keys :data:`SUMMARY_KEYS`) from the records of one condition.

    ``plateau_speed, plateau_speed_se, t_plateau, n_plateau`` follow
    :func:`~rodfall.analysis.drift.plateau_speed` on the coarse grid; ``tau_rot,
    tau_rot_err, tau_rot_reason`` follow :func:`~rodfall.analysis.rotation.tau_rot` on the
    equal-weight ensemble of the records' ``C`` within ``max_lag`` (default: the records'
    own window); ``y_trap_mean = <y_trap>`` (negative: ``-1`` times the mean trapping
    distance of :func:`~rodfall.analysis.trapping.mean_trap_distance`) and ``y_trap_se``,
    NaN with fewer than ``min_traps`` traps.
    """
    if not records:
        raise ValueError("need at least one record")
    grid, vbar = _common_grid(records)
    t_trap = np.array([float(r["t_trap"]) for r in records])
    plateau = plateau_from_vbar(grid, vbar, t_trap, fraction=fraction, t_max=t_max)
    window = _label(records, "max_lag") if max_lag is None else max_lag
    ens = ensemble_orientation_correlation([(r["lags"], r["C"]) for r in records])
    tau = _tau_rot(ens.lags, ens.C, ens.se, max_lag=window)
    fall = np.array([float(r["fall"]) for r in records])
    trapped = np.array([bool(r["trapped"]) for r in records])
    trap = mean_trap_distance(fall, trapped, method=method, min_traps=min_traps)
    return {
        "l": _label(records, "l"),
        "rho_l2": _label(records, "rho_l2"),
        "n_runs": len(records),
        "n_trapped": int(trapped.sum()),
        "plateau_speed": plateau.speed,
        "plateau_speed_se": plateau.se,
        "t_plateau": plateau.t,
        "n_plateau": plateau.n,
        "tau_rot": tau.tau,
        "tau_rot_err": tau.err,
        "tau_rot_reason": tau.reason,
        "y_trap_mean": -trap.mean,
        "y_trap_se": trap.se,
    }
