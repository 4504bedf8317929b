"""The paper's figures, one module per figure (matplotlib; no physics computed here).

====  =========================  ==============================================  ========
fig   module                     draws                                           preset
====  =========================  ==============================================  ========
1     :mod:`.fig1_model`         the model, from a stored configuration          any
2     :mod:`.fig2_dynamics`      trajectories and cumulative descent speeds      fig2
3     :mod:`.fig3_speed`         plateau speed in three scalings                 paper
4     :mod:`.fig4_rotation`      rotational relaxation time                      paper
5     :mod:`.fig5_trapping`      survival against trapping, mean trap distance   paper
6     :mod:`.fig6_friction`      plateau speed with friction                     friction
-     :mod:`.needle_gas`         ``D_cm``, ``D_rot`` without gravity (beyond     needle-gas
                                 the paper: the needle-gas limit)
====  =========================  ==============================================  ========

Each module has ``draw(...)`` on plain data (summary ``DataFrame``, run records,
trajectories), taking the axes to draw on or making its own figure and returning
``(figure, axes)``, and ``from_campaign(campaign)`` returning ``(figure, notes)``; notes
say what the campaign lacks. :func:`render` picks the module by number and adds notes
on the campaign's unfinished and stale runs; the animation of a single run is :mod:`.animation`.
"""

from __future__ import annotations

from collections.abc import Callable, Sequence
from typing import Any

from matplotlib.figure import Figure

from . import (
    data,
    fig1_model,
    fig2_dynamics,
    fig3_speed,
    fig4_rotation,
    fig5_trapping,
    fig6_friction,
    needle_gas,
    style,
)
from .data import MissingDataError
from .style import FORMATS, save_figure

__all__ = [
    "FIGURES",
    "FORMATS",
    "NAMED_FIGURES",
    "MissingDataError",
    "data",
    "export_needs",
    "fig1_model",
    "fig2_dynamics",
    "fig3_speed",
    "fig4_rotation",
    "fig5_trapping",
    "fig6_friction",
    "needle_gas",
    "render",
    "save_figure",
    "style",
]

#: Figure number -> ``from_campaign`` of its module.
FIGURES: dict[int, Callable[[Any], tuple[Figure, list[str]]]] = {
    1: fig1_model.from_campaign,
    2: fig2_dynamics.from_campaign,
    3: fig3_speed.from_campaign,
    4: fig4_rotation.from_campaign,
    5: fig5_trapping.from_campaign,
    6: fig6_friction.from_campaign,
}
#: Figures beyond the paper, by name (``rodfall figure needle-gas DIR``).
NAMED_FIGURES: dict[str, Callable[[Any], tuple[Figure, list[str]]]] = {
    "needle-gas": needle_gas.from_campaign,
}


def export_needs(available: Sequence[data.Condition]) -> tuple[list[Any], list[Any]]:
    """What an export must keep exactly for the figures to be drawn from it as from the
    directory: ``(trajectory conditions, full-record conditions)`` among ``available``.

    Fig. 1 draws the first stored trajectory of its preferred condition, Fig. 2 the first
    trajectory and the records' ``vbar_y`` of each of its conditions; Figs. 3-6 read the
    summary table and the records' scalars only.
    """
    available = list(available)
    fig2 = [m for c in fig2_dynamics.REQUIREMENT.conditions
            if (m := data.match_condition(c, available)) is not None]
    fig2 = [c for c in available if any(data.Condition(*m).matches(c) for m in fig2)]
    trajs = list(fig2)
    if available:
        pick = sorted(available, key=fig1_model._preference)[0]
        if pick not in trajs:
            trajs.append(pick)
    return trajs, fig2


def render(number: int | str, campaign: Any, where: dict[str, Any] | None = None,
           ) -> tuple[Figure, list[str]]:
    """Draw paper figure ``number`` (1-6), or one of :data:`NAMED_FIGURES` by name, from a
    campaign; returns ``(figure, notes)``.

    ``where`` fixes values of the campaign's axes (``{"eps": 0.9}``, see
    :func:`.data.select`). Raises :class:`MissingDataError` when the campaign has none of
    the figure's data, :class:`.data.AxisMixError` when the conditions it would draw
    differ in an axis it does not plot (or ``where`` names no axis or value there).
    """
    if isinstance(number, str) and number in NAMED_FIGURES:
        draw = NAMED_FIGURES[number]
    elif number in FIGURES:
        draw = FIGURES[number]  # type: ignore[index]
    else:
        raise ValueError(f"no figure {number}; the paper has figures 1-6 (also: "
                         f"{', '.join(NAMED_FIGURES)})")
    campaign = data.select(campaign, where)
    fig, notes = draw(campaign)
    stale = getattr(campaign, "stale_note", None)
    return fig, notes + data.unfinished_note(campaign) + (stale() if callable(stale) else [])
