"""Fig. 5: distance to trapping.

(a) Survival ``P(-y_trap > -y)`` (Kaplan-Meier, :func:`rodfall.analysis.trap_survival`)
against ``-y rho^3 l^2 d^3`` (:func:`~rodfall.analysis.scaled_fall_distance`), inset
against ``-y/d``; as the caption says, colours denote ``l/d`` and symbols ``rho l^2``
(a symbol of its own for every density drawn: :func:`~rodfall.figures.style.rho_symbol`).
Curves are drawn for conditions with at least ``MIN_TRAPS`` traps (those the paper fits).
(b) ``-<y_trap> l^2/d^3`` vs ``rho d^2`` with a solid guide of slope -3, inset
``-<y_trap>/d``; ``<y_trap>`` and its standard error are the ``y_trap_mean, y_trap_se``
columns of a campaign summary (exponential fit of
:func:`rodfall.analysis.mean_trap_distance`). Units ``d = g = 1``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from ..analysis import MIN_TRAPS, scaling, trap_survival
from . import data, style

__all__ = ["REQUIREMENT", "draw", "draw_mean_distance", "draw_survival", "from_campaign"]

REQUIREMENT = data.Requirement("Fig. 5", "paper")

Records = Mapping[tuple[float, float], Sequence[Mapping[str, Any]]]
#: Inset positions in axes coordinates: (a) lower left, (b) upper right.
SURVIVAL_INSET = (0.2, 0.22, 0.36, 0.36)
MEAN_INSET = (0.65, 0.69, 0.26, 0.26)


def _survival_curve(records: Sequence[Mapping[str, Any]]) -> Any:
    fall = [float(r["fall"]) for r in records]
    trapped = [bool(r["trapped"]) for r in records]
    return trap_survival(fall, trapped)


@style.styled
def draw_survival(ax: Axes, records: Records, min_traps: int = MIN_TRAPS,
                  inset: bool = True) -> Axes:
    """Panel (a): survival curves of each ``(l, rho_l2)`` in ``records``.

    Data lines have ``gid = "survival l=<l> rho_l2=<rho_l2>"`` (main, scaled abscissa) and
    ``"survival_raw ..."`` (inset). The point ``(0, 1)`` is not drawn (log abscissa).
    """
    keep = {key: recs for key, recs in records.items()
            if sum(bool(r["trapped"]) for r in recs) >= max(min_traps, 1)}
    rhos = sorted({float(r) for _, r in keep})
    # lower left, where the curves are still at P = 1 above it; far enough from the
    # frame that its labels stay clear of the panel's ticks
    sub = ax.inset_axes(SURVIVAL_INSET) if inset else None
    for (l, rho_l2), recs in sorted(keep.items()):
        curve = _survival_curve(recs)
        rho = float(rho_l2) / float(l) ** 2
        x_scaled = scaling.scaled_fall_distance(curve.distance, rho, l)
        marker, filled = style.rho_symbol(rho_l2, rhos)
        color = style.color_for_l(l)
        kw = dict(color=color, marker=marker, ds="steps-post",
                  mfc=color if filled else "none", markevery=max(1, curve.distance.size // 6))
        xs, ys = style.positive(x_scaled, curve.survival)
        (line,) = ax.plot(xs, ys, ms=4, lw=0.9, mew=0.8, **kw)
        line.set_gid(f"survival l={float(l):g} rho_l2={float(rho_l2):g}")
        if sub is not None:
            xr, yr = style.positive(curve.distance, curve.survival)
            (raw,) = sub.plot(xr, yr, ms=2.5, lw=0.7, mew=0.6, **kw)
            raw.set_gid(f"survival_raw l={float(l):g} rho_l2={float(rho_l2):g}")
    ax.set_xscale("log")
    ax.set_ylim(-0.04, 1.05)  # lifts the "0.0" label clear of the first x tick label
    ax.set_xlabel(style.LABELS["fall_scaled"])
    ax.set_ylabel(style.LABELS["survival"])
    if sub is not None:
        sub.set_xscale("log")
        sub.set_ylim(-0.04, 1.05)
        sub.set_xlabel(style.LABELS["fall"])
        sub.set_yticks([0.5, 1.0])  # a "0.0" would meet the first x tick label
        style.inset_style(sub)
    ls = sorted({float(l) for l, _ in keep})
    # beside the panel (the curves cover it from side to side): symbols above, colours
    # below, as lines only (the symbols are the densities')
    colours = style.l_legend(ax, ls, loc="lower left", bbox_to_anchor=(1.01, 0.0),
                             borderaxespad=0.0, markers=False)
    if colours is not None:
        ax.add_artist(colours)  # kept when the symbol legend below becomes ax's legend
    style.rho_marker_legend(ax, rhos, loc="upper left", bbox_to_anchor=(1.01, 1.0), ncol=2,
                            handletextpad=0.2, borderaxespad=0.0, labelspacing=0.2,
                            columnspacing=0.6, handlelength=1.0)
    return ax


def _mean_points(ax: Axes, table: pd.DataFrame, scaled: bool, gid: str, label: bool,
                 ) -> tuple[np.ndarray, np.ndarray]:
    series = []
    for l, rows in table.groupby("l", sort=True):
        rho = rows["rho_l2"].to_numpy(dtype=float) / float(l) ** 2
        mean = -rows["y_trap_mean"].to_numpy(dtype=float)
        se = rows["y_trap_se"].to_numpy(dtype=float)
        x = scaling.rho_d2(rho)
        y = scaling.scaled_trap_distance(mean, l) if scaled else mean
        e = scaling.scaled_trap_distance(se, l) if scaled else se
        series.append((l, x, y, e))
    return style.loglog_series(ax, series, gid, label)


@style.styled
def draw_mean_distance(ax: Axes, summary: pd.DataFrame, inset: bool = True) -> Axes:
    """Panel (b) from summary rows (``l, rho_l2, y_trap_mean, y_trap_se``).

    Data lines have ``gid = "trap l=<l>"`` (main) and ``"trap_raw l=<l>"`` (inset).
    """
    mean = -summary["y_trap_mean"].to_numpy(dtype=float)
    table = summary[np.isfinite(mean) & (mean > 0)]
    x, y = _mean_points(ax, table, scaled=True, gid="trap", label=True)
    ax.set_xlabel(style.LABELS["rho_d2"])
    ax.set_ylabel(style.LABELS["trap_scaled"])
    if x.size:
        span = (float(x.min()), float(x.max()))
        # its slope written towards the lower end, clear of the legend
        style.guide_through_data(ax, scaling.PAPER_SLOPES["trap_distance"], x, y, span,
                                 style="solid", factor=0.4, text_at=0.72)
    style.l_legend(ax, sorted(table["l"].unique()), loc="lower left")
    if inset:
        # the upper right stays empty; its labels kept clear of the frame
        sub = ax.inset_axes(MEAN_INSET)
        _mean_points(sub, table, scaled=False, gid="trap_raw", label=False)
        sub.set_xlabel(style.LABELS["rho_d2"])
        sub.set_ylabel(style.LABELS["trap"])
        style.inset_style(sub, max_xticks=2)
    return ax


@style.styled
def draw(records: Records, summary: pd.DataFrame, axes: Sequence[Axes] | None = None,
         ) -> tuple[Figure | SubFigure, Sequence[Axes]]:
    """Fig. 5: (a) survival curves from ``records``, (b) mean distance from ``summary``."""
    if axes is None:
        fig = style.new_figure((style.DOUBLE_COLUMN, 3.0))
        axes = list(fig.subplots(1, 2))
    draw_survival(axes[0], records)
    draw_mean_distance(axes[1], summary)
    for i, ax in enumerate(axes):
        ax.text(-0.02, 1.02, f"({'ab'[i]})", transform=ax.transAxes, ha="right")
    return axes[0].figure, axes


def from_campaign(campaign: data.CampaignLike, mu: float = 0.0) -> tuple[Figure, list[str]]:
    """Fig. 5 from a campaign's records and summary; returns ``(figure, notes)``."""
    table = data.summary_rows(campaign, [mu])
    conds, notes = data.check_any(REQUIREMENT, data.conditions_of(table))
    records = {(l, r): campaign.records(l, r, m) for l, r, m in conds}
    n_fit = int(np.isfinite(table["y_trap_mean"].to_numpy(dtype=float)).sum())
    if n_fit == 0:
        notes.append(f"Fig. 5: no condition has at least {MIN_TRAPS} trapped runs; "
                     f"the panels are empty")
    fig, _ = draw(records, table)
    return cast(Figure, fig), notes  # no axes given: draw made a Figure
