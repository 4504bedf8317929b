"""Local log-log slopes of a campaign's summary, one rod length at a time.

:func:`local_slope_table` applies :func:`~.scaling.local_slopes` to a summary column
(the plateau speed, ``tau_rot``) against density within each ``l/d``: at fixed ``l`` the
slope against ``rho l^2`` is the slope against ``rho d^(1/3) l^(5/3)`` (both are
``d ln y / d ln rho``), so one table gives both of the paper's abscissae (Fig. 3(b) and
3(c)); its midpoints are given in each. Units ``d = g = 1``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd

from . import scaling
from .fits import MIN_RUNS, usable

__all__ = ["LOCAL_SLOPE_COLUMNS", "local_slope_table"]

#: Columns of :func:`local_slope_table`.
LOCAL_SLOPE_COLUMNS = ("l", "rho_l2_lo", "rho_l2_hi", "rho_l2_mid", "x_dense_mid", "slope",
                       "slope_se", "stationary")


def local_slope_table(summary: pd.DataFrame, value: str = "plateau_speed",
                      se: str = "plateau_speed_se", count: str | None = "n_plateau",
                      stationarity: pd.DataFrame | None = None, mu: float = 0.0,
                      ) -> pd.DataFrame:
    """Local slopes of ``value`` against density between neighbouring conditions of each
    ``l/d`` (columns :data:`LOCAL_SLOPE_COLUMNS`).

    Parameters
    ----------
    summary : DataFrame
        A campaign's summary (``l``, ``rho_l2``, ``mu`` and the columns named below).
    value, se : str
        The column and its standard error (``"tau_rot", "tau_rot_err"`` for Fig. 4's).
    count : str or None
        Runs behind each value (``n_plateau``): conditions with fewer than
        :data:`~.fits.MIN_RUNS` are left out, as are those without a value or an error
        (:func:`~.fits.usable`); the slope then joins the usable neighbours either side.
    stationarity : DataFrame, optional
        A :func:`~.stationarity.stationarity_table`; ``stationary`` is False where either
        end of a slope is "rising" or "falling" there, True otherwise (also without it).
    mu : float
        The friction coefficient of the rows used.

    Returns
    -------
    DataFrame
        One row per slope: ``rho_l2_lo``, ``rho_l2_hi`` its ends, ``rho_l2_mid`` their
        geometric mean and ``x_dense_mid`` the same point in ``rho d^(1/3) l^(5/3)``.
    """
    table = summary
    if "mu" in table.columns:
        table = table[np.isclose(table["mu"].to_numpy(dtype=float), mu, atol=1e-12)]
    ok, _ = usable(table, value, se, MIN_RUNS, count)
    table = table[ok]
    unsteady: list[tuple[float, float]] = []
    if stationarity is not None:
        bad = stationarity[~stationarity["stationary"].isin(["yes", "not measured"])]
        unsteady = [(float(r.l), float(r.rho_l2)) for r in bad.itertuples()]

    def steady(l: float, rho_l2: float) -> bool:
        return not any(np.isclose(l, a, rtol=1e-9) and np.isclose(rho_l2, b, rtol=1e-9)
                       for a, b in unsteady)

    rows = []
    for l, part in table.groupby("l", sort=True):
        part = part.sort_values("rho_l2")
        if len(part) < 2:
            continue
        rho = part["rho_l2"].to_numpy(dtype=float)
        mid, slope, slope_se = scaling.local_slopes(rho, part[value], part[se])
        x_dense = scaling.rho_d13_l53(mid / float(l) ** 2, float(l))
        for i in range(mid.size):
            rows.append((float(l), rho[i], rho[i + 1], mid[i], float(x_dense[i]),
                         float(slope[i]), float(slope_se[i]),
                         steady(float(l), rho[i]) and steady(float(l), rho[i + 1])))
    return pd.DataFrame(rows, columns=list(LOCAL_SLOPE_COLUMNS))
