"""Fig. 3: mean descent speed before trapping, in the paper's three scalings.

(a) ``-<vbar_y>/sqrt(gd)`` vs ``rho d^2``; (b) ``-<vbar_y>/sqrt(gl)`` vs ``rho l^2`` with
guides of slopes -1/2 (dashed) and 1 (solid); (c) ``-<vbar_y> d^(1/3)/(sqrt(g) l^(5/6))``
vs ``rho d^(1/3) l^(5/3)`` with guides of slopes 1 (solid) and -1/2 (dotted). The speed is
the plateau speed of :func:`rodfall.analysis.summarize_condition` (the ``plateau_speed``
and ``plateau_speed_se`` columns of a campaign summary), the error bars its standard
error across the untrapped realizations; scaled with :mod:`rodfall.analysis.scaling`.
A condition where runs left the soft contact's domain (the summary's ``frac_left_domain``
above 0; its speed is read from the other runs) is crossed out with a black ``x``.
Units ``d = g = 1``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any, cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from ..analysis import scaling
from . import data, style

__all__ = ["REQUIREMENT", "SCALINGS", "draw", "draw_panel", "from_campaign"]

REQUIREMENT = data.Requirement("Fig. 3", "paper")

#: Panel name -> (x function, y function, x label, y label, guides).
#: Guides are (slope key in PAPER_SLOPES, style, x range, placement factor, envelope):
#: placed ``factor`` times the upper or lower envelope of the data inside the range
#: (:func:`~rodfall.figures.style.guide_through_data`), clear of the curves.
GuideSpec = tuple[str, str, tuple[float, float], float, str]
SCALINGS: dict[str, tuple[Any, Any, str, str, tuple[GuideSpec, ...]]] = {
    "d": (lambda rho, l: scaling.rho_d2(rho), lambda v, l: np.asarray(v, dtype=float),
          "rho_d2", "speed_d", ()),
    "l": (scaling.rho_l2, scaling.scaled_speed_dilute, "rho_l2", "speed_l",
          (("speed_dilute", "dashed", (0.05, 0.7), 1.7, "upper"),
           ("speed_intermediate", "solid", (1.5, 15.0), 1.7, "upper"))),
    "dense": (scaling.rho_d13_l53, scaling.scaled_speed_dense, "rho_d13_l53", "speed_dense",
              (("speed_intermediate", "solid", (0.15, 1.0), 0.6, "lower"),
               ("speed_dense", "dotted", (1.0, 100.0), 2.0, "upper"))),
}


def _finite(table: pd.DataFrame, column: str) -> pd.DataFrame:
    values = table[column].to_numpy(dtype=float)
    return table[np.isfinite(values) & (values > 0)].sort_values(["l", "rho_l2"])


def drawn_lengths(summary: pd.DataFrame) -> list[float]:
    """The ``l/d`` a panel of these rows draws: those with a finite, positive speed."""
    return sorted(float(l) for l in _finite(summary, "plateau_speed")["l"].unique())


@style.styled
def draw_panel(
    ax: Axes,
    summary: pd.DataFrame,
    scaling_name: str = "l",
    guides: bool = True,
    legend: bool = True,
) -> Axes:
    """One speed-vs-density panel on ``ax``.

    Parameters
    ----------
    ax : Axes
    summary : DataFrame
        Rows with ``l, rho_l2, plateau_speed, plateau_speed_se`` (a campaign summary).
    scaling_name : {"d", "l", "dense"}
        Panel (a), (b) or (c) of Fig. 3.
    guides : bool
        Draw the paper's guide lines of this panel.

    Returns
    -------
    Axes
        One errorbar per ``l/d``; its data line has ``gid = "speed l=<l>"``.
    """
    fx, fy, xlabel, ylabel, guide_specs = SCALINGS[scaling_name]
    table = _finite(summary, "plateau_speed")
    series = []
    for l, rows in table.groupby("l", sort=True):
        rho = rows["rho_l2"].to_numpy(dtype=float) / float(l) ** 2
        series.append((float(l), fx(rho, l), fy(rows["plateau_speed"].to_numpy(dtype=float), l),
                       fy(rows["plateau_speed_se"].to_numpy(dtype=float), l)))
    x, y = style.loglog_series(ax, series, "speed", label=True)
    if "frac_left_domain" in table.columns:
        gone = table[table["frac_left_domain"].fillna(0).to_numpy(dtype=float) > 0]
        if len(gone):
            rho = gone["rho_l2"].to_numpy(dtype=float) / gone["l"].to_numpy(dtype=float) ** 2
            ax.plot(fx(rho, gone["l"].to_numpy(dtype=float)),
                    fy(gone["plateau_speed"].to_numpy(dtype=float),
                       gone["l"].to_numpy(dtype=float)),
                    ls="none", marker="x", color="k", ms=5, mew=0.9, zorder=6,
                    gid="left domain")
    ax.set_xlabel(style.LABELS[xlabel])
    ax.set_ylabel(style.LABELS[ylabel])
    if guides and x.size:
        for key, line_style, x_range, factor, envelope in guide_specs:
            style.guide_through_data(ax, scaling.PAPER_SLOPES[key], x, y, x_range,
                                     style=line_style, factor=factor, envelope=envelope)
    if legend:
        style.l_legend(ax, sorted(table["l"].unique()), loc="upper right")
    return ax


@style.styled
def draw(
    summary: pd.DataFrame,
    axes: Sequence[Axes] | None = None,
    panels: Sequence[str] = ("d", "l", "dense"),
) -> tuple[Figure | SubFigure, Sequence[Axes]]:
    """Fig. 3: one panel per scaling in ``panels`` (default (a), (b), (c)).

    One column wide (:data:`~rodfall.figures.style.SINGLE_COLUMN`), the panels stacked,
    the legend of the lengths above them (it would cover the curves inside a panel).
    Returns ``(figure, axes)``.
    """
    fig: Figure | SubFigure
    if axes is None:
        fig = style.new_figure((style.SINGLE_COLUMN, 0.55 + 2.35 * len(panels)))
        axes = list(np.atleast_1d(fig.subplots(len(panels), 1)))
    fig = axes[0].figure
    for i, (ax, name) in enumerate(zip(axes, panels, strict=True)):
        draw_panel(ax, summary, name, legend=False)
        if len(panels) > 1:
            ax.text(0.03, 0.05, f"({'abc'[i]})", transform=ax.transAxes)
    style.l_figure_legend(fig, drawn_lengths(summary))
    return fig, axes


def from_campaign(campaign: data.CampaignLike, mu: float = 0.0,
                  panels: Sequence[str] = ("d", "l", "dense"),
                  ) -> tuple[Figure, list[str]]:
    """Fig. 3 from a campaign's summary (``mu = 0`` rows); returns ``(figure, notes)``."""
    table = data.summary_rows(campaign, [mu])
    _, notes = data.check_any(REQUIREMENT, data.conditions_of(table))
    if not np.isfinite(table["plateau_speed"].to_numpy(dtype=float)).any():
        notes.append("Fig. 3: no condition has a plateau speed (all trap too early?)")
    if "frac_left_domain" in table.columns:
        n = int((table["frac_left_domain"].fillna(0).to_numpy(dtype=float) > 0).sum())
        if n:
            notes.append(f"Fig. 3: x marks {n} condition(s) where runs left the soft "
                         "contact's domain (an overlap past d/4); their speed is read from "
                         "the other runs")
    fig, _ = draw(table, panels=panels)
    return cast(Figure, fig), notes  # no axes given: draw made a Figure
