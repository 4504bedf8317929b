"""Fig. 6 (End Matter): mean pre-trapping fall speed with contact friction.

One panel per friction coefficient ``mu = 0.1, 0.3, 1``, each drawn as a Fig. 3 panel
(:func:`rodfall.figures.fig3_speed.draw_panel`) from the summary rows of that ``mu``;
default the unscaled axes of Fig. 3(a), ``-<vbar_y>/sqrt(gd)`` vs ``rho d^2``, with one
ordinate range for all panels so that the weakening at ``mu = 1`` shows. Colours and
symbols identify ``l/d``.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from . import data, fig3_speed, style

__all__ = ["MUS", "REQUIREMENT", "draw", "from_campaign"]

#: Friction coefficients of the End Matter figure.
MUS = (0.1, 0.3, 1.0)
REQUIREMENT = data.Requirement("Fig. 6", "friction")


@style.styled
def draw(summary: pd.DataFrame, axes: Sequence[Axes] | None = None,
         mus: Sequence[float] = MUS, scaling_name: str = "d",
         ) -> tuple[Figure | SubFigure, Sequence[Axes]]:
    """Fig. 6 from summary rows with a ``mu`` column; returns ``(figure, axes)``.

    A panel whose ``mu`` has no rows says so on the axes. The legend, above the panels,
    names every ``l/d`` drawn in any panel.
    """
    if axes is None:
        fig = style.new_figure((style.SINGLE_COLUMN, 0.55 + 2.2 * len(mus)))
        axes = list(np.atleast_1d(fig.subplots(len(mus), 1, sharex=True, sharey=True)))
    mu_col = summary["mu"].to_numpy(dtype=float)
    drawn: set[float] = set()
    for i, (ax, mu) in enumerate(zip(axes, mus, strict=True)):
        rows = summary[np.isclose(mu_col, mu, rtol=data.REL_TOL, atol=1e-12)]
        fig3_speed.draw_panel(ax, rows, scaling_name, guides=False, legend=False)
        drawn.update(fig3_speed.drawn_lengths(rows))
        ax.text(0.03, 0.06, rf"({'abc'[i]}) $\mu={mu:g}$", transform=ax.transAxes)
        if rows.empty:
            ax.text(0.5, 0.5, "no data", transform=ax.transAxes, ha="center", color="0.5")
        if i < len(mus) - 1:
            ax.set_xlabel("")
    # one legend for every panel, above them: a length drawn at one mu only is named too
    style.l_figure_legend(axes[0].figure, sorted(drawn))
    return axes[0].figure, axes


def from_campaign(campaign: data.CampaignLike, mus: Sequence[float] = MUS,
                  ) -> tuple[Figure, list[str]]:
    """Fig. 6 from a campaign's summary; returns ``(figure, notes)``."""
    table = data.summary_rows(campaign, mus)
    _, notes = data.check_any(REQUIREMENT, data.conditions_of(table))
    fig, _ = draw(table, mus=mus)
    return cast(Figure, fig), notes  # no axes given: draw made a Figure
