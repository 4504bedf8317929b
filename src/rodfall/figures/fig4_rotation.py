"""Fig. 4: rotational relaxation time.

Main panel ``tau_rot sqrt(g/l)`` vs ``rho l^2`` with guides of slopes 1/2 (dashed,
``rho l^2 < 1``) and 1 (solid, ``rho l^2 > 1``); inset ``tau_rot sqrt(g/d)`` vs
``rho d^2``. ``tau_rot`` and its error are the ``tau_rot, tau_rot_err`` columns of a
campaign summary (:func:`rodfall.analysis.summarize_condition`: first lag at which the
ensemble ``<cos 2 dtheta>`` reaches ``1/e``; conditions that do not reach it are omitted).
Units ``d = g = 1``.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from ..analysis import scaling
from . import data, style

__all__ = ["INSET_BOUNDS", "REQUIREMENT", "draw", "from_campaign"]

REQUIREMENT = data.Requirement("Fig. 4", "paper")
#: Inset position in axes coordinates (upper left: tau_rot grows with density), far
#: enough from the frame that its labels stay clear of the main axis' ticks.
INSET_BOUNDS = (0.22, 0.62, 0.29, 0.34)


def _points(ax: Axes, table: pd.DataFrame, scaled_by_l: bool, gid: str,
            label: bool) -> tuple[np.ndarray, np.ndarray]:
    series = []
    for l, rows in table.groupby("l", sort=True):
        rho = rows["rho_l2"].to_numpy(dtype=float) / float(l) ** 2
        tau = rows["tau_rot"].to_numpy(dtype=float)
        err = rows["tau_rot_err"].to_numpy(dtype=float)
        if scaled_by_l:
            x, y, e = scaling.rho_l2(rho, l), scaling.scaled_tau_rot(tau, l), \
                scaling.scaled_tau_rot(err, l)
        else:
            x, y, e = scaling.rho_d2(rho), scaling.scaled_tau_rot_d(tau), \
                scaling.scaled_tau_rot_d(err)
        series.append((l, x, y, e))
    return style.loglog_series(ax, series, gid, label)


@style.styled
def draw(summary: pd.DataFrame, ax: Axes | None = None, inset: bool = True,
         ) -> tuple[Figure | SubFigure, Axes]:
    """Fig. 4 from summary rows (``l, rho_l2, tau_rot, tau_rot_err``).

    Returns ``(figure, main axes)``; the inset, if drawn, is ``main.child_axes[0]``. Data
    lines have ``gid = "tau l=<l>"`` (main) and ``"tau_d l=<l>"`` (inset).
    """
    if ax is None:
        fig = style.new_figure((style.SINGLE_COLUMN, 3.3))
        ax = fig.subplots()
    tau = summary["tau_rot"].to_numpy(dtype=float)
    table = summary[np.isfinite(tau) & (tau > 0)]
    x, y = _points(ax, table, scaled_by_l=True, gid="tau", label=True)
    ax.set_xlabel(style.LABELS["rho_l2"])
    ax.set_ylabel(style.LABELS["tau_l"])
    style.guide_through_data(ax, scaling.PAPER_SLOPES["tau_rot_dilute"], x, y, (0.05, 1.0),
                             style="dashed", factor=2.0)
    # below the long rods' branch (the short rods bend up above it; the inset is above)
    style.guide_through_data(ax, scaling.PAPER_SLOPES["tau_rot_intermediate"], x, y,
                             (2.0, 100.0), style="solid", factor=0.5, envelope="lower")
    # above the panel: the curves fill the lower right once the short rods bend up
    style.l_figure_legend(ax.figure, sorted(table["l"].unique()))
    if inset:
        sub = ax.inset_axes(INSET_BOUNDS)
        _points(sub, table, scaled_by_l=False, gid="tau_d", label=False)
        sub.set_xlabel(style.LABELS["rho_d2"])
        sub.set_ylabel(style.LABELS["tau_d"])
        style.inset_style(sub, max_xticks=2)
    return ax.figure, ax


def from_campaign(campaign: data.CampaignLike, mu: float = 0.0) -> tuple[Figure, list[str]]:
    """Fig. 4 from a campaign's summary; returns ``(figure, notes)``."""
    table = data.summary_rows(campaign, [mu])
    _, notes = data.check_any(REQUIREMENT, data.conditions_of(table))
    tau = table["tau_rot"].to_numpy(dtype=float)
    omitted = int((~np.isfinite(tau)).sum())
    if omitted:
        notes.append(f"Fig. 4: {omitted} condition(s) omitted: C(t) does not reach 1/e "
                     f"within the lag window (as in the paper)")
    fig, _ = draw(table)
    return cast(Figure, fig), notes  # no axes given: draw made a Figure
