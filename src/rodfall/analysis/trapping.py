"""Survival of the falling rod against trapping and the mean trapping distance.

Implements the paper's Trapping section (Fig. 5): the survival probability
``P(-y_trap > -y)`` over the fall distance ``-y``, estimated from all realizations with
the untrapped ones right-censored at their final fall distance, and the mean trapping
distance ``-<y_trap>`` of an exponential law ``P = exp(-(-y) / (-<y_trap>))``, given only
where at least three realizations trap. Distances are in ``d``; a fall distance is
positive when the rod went down (``fall = -y_trap`` for a trapped run, ``y(0) - y(T)``
for an untrapped one).
"""

from __future__ import annotations

import math
from typing import Literal, NamedTuple

import numpy as np
import scipy.optimize
from numpy.typing import ArrayLike, NDArray

__all__ = ["MIN_TRAPS", "SurvivalCurve", "TrapMean", "mean_trap_distance", "trap_survival"]

#: The paper fits the exponential only where at least this many realizations trap.
MIN_TRAPS = 3


class SurvivalCurve(NamedTuple):
    """Kaplan-Meier step curve; every field has shape ``(k,)``.

    ``survival[j]`` is ``P(fall distance to trapping > distance[j])`` on
    ``[distance[j], distance[j + 1])``. The first point is ``(0, 1)``; then one point per
    distinct trapping distance (``n_events`` traps there out of ``n_at_risk`` rods still
    falling); a last point with ``n_events = 0`` at the largest censored distance when it
    lies beyond the last trap, where the curve ends.
    """

    distance: NDArray[np.float64]
    survival: NDArray[np.float64]
    n_at_risk: NDArray[np.int64]
    n_events: NDArray[np.int64]


class TrapMean(NamedTuple):
    """Mean trapping distance ``-<y_trap>`` (in ``d``, positive) and its standard error."""

    mean: float
    se: float


def _inputs(fall: ArrayLike,
            trapped: ArrayLike) -> tuple[NDArray[np.float64], NDArray[np.bool_]]:
    fall = np.asarray(fall, dtype=float).reshape(-1)
    trapped = np.asarray(trapped, dtype=bool).reshape(-1)
    if fall.shape != trapped.shape:
        raise ValueError(f"fall and trapped must have one shape, got {fall.shape}, {trapped.shape}")
    if not np.all(np.isfinite(fall)):
        raise ValueError("fall distances must be finite")
    return fall, trapped


def trap_survival(fall: ArrayLike, trapped: ArrayLike) -> SurvivalCurve:
    """Survival ``P(-y_trap > -y)`` by the Kaplan-Meier estimator.

    ``S(x) = prod_{x_j <= x} (1 - e_j / n_j)`` over the distinct trapping distances
    ``x_j``, with ``e_j`` traps at ``x_j`` and ``n_j`` realizations whose observed fall
    distance is ``>= x_j``. Without censoring this is the empirical fraction still falling;
    an untrapped run (censored at its final fall distance) counts as falling up to there.

    Parameters
    ----------
    fall : array_like, shape (R,)
        Fall distance of each realization: ``-y_trap`` if trapped, else its final one.
    trapped : array_like of bool, shape (R,)
        Whether each realization trapped.

    Returns
    -------
    SurvivalCurve
    """
    fall, trapped = _inputs(fall, trapped)
    x_events, e = np.unique(fall[trapped], return_counts=True)
    at_risk = fall.size - np.searchsorted(np.sort(fall), x_events, side="left")
    surv = np.cumprod(1.0 - e / at_risk)
    distance = np.concatenate([[0.0], x_events])
    survival = np.concatenate([[1.0], surv])
    n_at_risk = np.concatenate([[fall.size], at_risk])
    n_events = np.concatenate([[0], e])
    censored = fall[~trapped]
    if censored.size and censored.max() > distance[-1]:
        last = censored.max()
        distance = np.append(distance, last)
        survival = np.append(survival, survival[-1])
        n_at_risk = np.append(n_at_risk, int((fall >= last).sum()))
        n_events = np.append(n_events, 0)
    return SurvivalCurve(distance, survival, n_at_risk.astype(np.int64), n_events.astype(np.int64))


def mean_trap_distance(
    fall: ArrayLike,
    trapped: ArrayLike,
    method: Literal["mle", "lsq"] = "mle",
    min_traps: int = MIN_TRAPS,
    *,
    lsq_se: Literal["fit", "jackknife"] = "fit",
) -> TrapMean:
    """Mean trapping distance ``-<y_trap>`` of an exponential survival law, with its SE.

    Two estimators (negative fall distances count as 0):

    ``"mle"`` (default)
        Censored maximum likelihood: ``mean = sum_r fall_r / k`` over all ``R``
        realizations (trapped and censored), ``k`` the number trapped; standard error
        ``mean / sqrt(k)`` from the observed Fisher information. For 32 runs with ~22
        traps, ``mean +- se`` holds the true mean in ~69% of samples and
        ``mean +- 1.96 se`` in ~93.7% (the Wald interval is a little short at small ``k``;
        ``ln(mean) +- 1.96 / sqrt(k)`` covers ~94.6%).
    ``"lsq"``
        The fit the paper describes ("we fit the survival probability to an exponential"):
        nonlinear least squares of ``exp(-x / mean)`` to the Kaplan-Meier curve of
        :func:`trap_survival` at each trapping distance, taken at the middle of its step.
        ``lsq_se="fit"`` gives the fit's own standard error (Gauss-Newton covariance
        scaled by the residual variance). The points of a survival curve are cumulative
        and strongly correlated, so that error understates the true scatter of the
        estimate about six-fold for 32 runs (more for more); ``lsq_se="jackknife"`` gives the
        leave-one-realization-out jackknife error instead, which is about right.

    Parameters
    ----------
    fall : array_like, shape (R,)
        Fall distances (see :func:`trap_survival`), in ``d``.
    trapped : array_like of bool, shape (R,)
    method : {"mle", "lsq"}
    min_traps : int
        Fewer trapped realizations give ``(nan, nan)``; 3 in the paper.
    lsq_se : {"fit", "jackknife"}
        Standard error of the ``"lsq"`` estimate (ignored for ``"mle"``).

    Returns
    -------
    TrapMean
        ``(mean, se)`` in ``d``.
    """
    fall, trapped = _inputs(fall, trapped)
    if method not in ("mle", "lsq"):
        raise ValueError(f"method must be 'mle' or 'lsq', got {method!r}")
    if lsq_se not in ("fit", "jackknife"):
        raise ValueError(f"lsq_se must be 'fit' or 'jackknife', got {lsq_se!r}")
    k = int(trapped.sum())
    if k < max(min_traps, 1):
        return TrapMean(math.nan, math.nan)
    fall_clipped = np.maximum(fall, 0.0)
    if method == "mle":
        mle = float(fall_clipped.sum() / k)
        return TrapMean(mle, mle / math.sqrt(k))
    mean, se = _lsq_fit(fall_clipped, trapped)
    if lsq_se == "jackknife":
        n = fall_clipped.size
        keep = ~np.eye(n, dtype=bool)
        loo = np.array([_lsq_fit(fall_clipped[m], trapped[m])[0] for m in keep
                        if trapped[m].any()])
        se = math.sqrt((n - 1) / n * np.sum((loo - loo.mean()) ** 2)) if loo.size == n else math.nan
    return TrapMean(mean, se)


def _lsq_fit(fall: NDArray[np.float64], trapped: NDArray[np.bool_]) -> tuple[float, float]:
    """Least-squares exponential fit to the Kaplan-Meier curve: ``(mean, fit se)``."""
    curve = trap_survival(fall, trapped)
    events = curve.n_events > 0
    x = curve.distance[events]
    before = curve.survival[np.flatnonzero(events) - 1]
    s_mid = 0.5 * (before + curve.survival[events])
    guess = float(fall.sum() / trapped.sum())
    if not guess > 0:
        return 0.0, math.nan

    def rss(log_mean: float) -> float:
        return float(np.sum((s_mid - np.exp(-x / math.exp(log_mean))) ** 2))

    lo, hi = math.log(guess) - 5.0, math.log(guess) + 5.0
    best = scipy.optimize.minimize_scalar(
        rss, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10}
    )
    mean = math.exp(float(best.x))
    jac = np.exp(-x / mean) * x / mean**2
    dof = x.size - 1
    if dof < 1 or not np.any(jac > 0):
        return mean, math.nan
    return mean, math.sqrt(rss(math.log(mean)) / dof / float(np.sum(jac**2)))
