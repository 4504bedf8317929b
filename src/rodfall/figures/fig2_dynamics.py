"""Fig. 2: representative dynamics for ``l/d = 30`` and ``300``.

(a), (b) Centre-of-mass trajectories ``(x/d, y/d)`` over ``0 <= t sqrt(g/d) <= 600`` at
``rho l^2 = 0.1, 0.7, 5, 30``, each shifted to start at ``y = 0`` and displaced
horizontally for clarity; black squares mark the starts, black circles the trapping
positions (when trapping happens within the window). (c), (d) Cumulative descent speeds
``-vbar_y / sqrt(gd)`` against ``t sqrt(g/d)``: thin curves, five single realizations
(the records' ``vbar_y``); thick solid, ``-<vbar_y>_untrap``; dashed, ``-<vbar_y>_all``
(both :func:`rodfall.analysis.condition_descent_speed`). One colour per ``rho l^2``.
"""

from __future__ import annotations

from collections.abc import Mapping, Sequence
from typing import Any, cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from ..analysis import condition_descent_speed
from . import data, style

__all__ = ["LS", "REQUIREMENT", "RHOS", "T_MAX", "draw", "draw_speeds",
           "draw_trajectories", "from_campaign"]

#: Rod lengths, densities and time window of the figure.
LS = (30.0, 300.0)
RHOS = (0.1, 0.7, 5.0, 30.0)
T_MAX = 600.0
N_SINGLE = 5
REQUIREMENT = data.Requirement("Fig. 2", "fig2",
                               tuple(data.Condition(l, r, 0.0) for l in LS for r in RHOS))

Key = tuple[float, float]


@style.styled
def draw_trajectories(ax: Axes, trajectories: Mapping[float, Any], t_max: float = T_MAX,
                      gap: float | None = None, rhos: Sequence[float] = RHOS) -> Axes:
    """Panel (a)/(b): one trajectory per ``rho l^2`` (the mapping's keys), side by side.

    Each is drawn as ``(x - x(0) + offset, y - y(0))`` for ``t <= t_max``; offsets put
    each trajectory ``gap`` (default 15% of the widest) to the right of the previous
    one. Colours are ranked among ``rhos`` and the keys. Lines have
    ``gid = "trajectory rho_l2=<value>"``; the start and trap markers
    ``"start ..."`` and ``"trap ..."``.
    """
    shown = []
    palette = sorted({*rhos, *trajectories})
    for rho_l2 in sorted(trajectories):
        tr = trajectories[rho_l2]
        keep = np.asarray(tr.t) <= t_max * (1 + 1e-12)
        x = np.asarray(tr.x)[keep] - tr.x[0]
        y = np.asarray(tr.y)[keep] - tr.y[0]
        trapped = bool(tr.trapped) and float(tr.t_trap) <= t_max
        shown.append((rho_l2, x, y, trapped))
    widths = [float(np.ptp(x)) for _, x, _, _ in shown] or [1.0]
    gap = 0.15 * max(max(widths), 1.0) if gap is None else gap
    offset = 0.0
    for i, (rho_l2, x, y, trapped) in enumerate(shown):
        if i:
            offset += gap - float(x.min())
        (line,) = ax.plot(x + offset, y, color=style.color_for_rho(rho_l2, palette), lw=0.8,
                          label=rf"$\rho l^2={rho_l2:g}$")
        line.set_gid(f"trajectory rho_l2={rho_l2:g}")
        (start,) = ax.plot([offset], [0.0], "ks", ms=4, zorder=3)
        start.set_gid(f"start rho_l2={rho_l2:g}")
        if trapped:
            (trap,) = ax.plot([x[-1] + offset], [y[-1]], "o", mfc="none", mec="k", ms=5,
                              mew=1.0, zorder=3)
            trap.set_gid(f"trap rho_l2={rho_l2:g}")
        offset += float(x.max())
    ax.set_xlabel(style.LABELS["x"])
    ax.set_ylabel(style.LABELS["y"])
    style.rho_legend(ax, [r for r, *_ in shown], palette=palette)
    return ax


@style.styled
def draw_speeds(ax: Axes, records: Mapping[float, Sequence[Mapping[str, Any]]],
                n_single: int = N_SINGLE, rhos: Sequence[float] = RHOS) -> Axes:
    """Panel (c)/(d): cumulative descent speeds of each ``rho l^2`` (the mapping's keys).

    Thin lines (``gid = "single rho_l2=<v> i=<k>"``) are ``-vbar_y`` of the first
    ``n_single`` records; the thick solid (``"untrap rho_l2=<v>"``) and dashed
    (``"all rho_l2=<v>"``) ones are ``-mean_untrap`` and ``-mean_all`` of
    :func:`~rodfall.analysis.condition_descent_speed`. Non-positive values (a rod
    momentarily above its start) are not drawn on the log axes.
    """
    palette = sorted({*rhos, *records})
    for rho_l2 in sorted(records):
        recs = list(records[rho_l2])
        if not recs:
            continue
        color = style.color_for_rho(rho_l2, palette)
        for i, rec in enumerate(recs[:n_single]):
            x, y = style.positive(rec["t_coarse"], -np.asarray(rec["vbar_y"]))
            (thin,) = ax.plot(x, y, color=color, lw=0.35, alpha=0.7)
            thin.set_gid(f"single rho_l2={rho_l2:g} i={i}")
        ens = condition_descent_speed(recs)
        x, y = style.positive(ens.t, -ens.mean_untrap)
        (thick,) = ax.plot(x, y, color=color, lw=1.8, label=rf"$\rho l^2={rho_l2:g}$")
        thick.set_gid(f"untrap rho_l2={rho_l2:g}")
        x, y = style.positive(ens.t, -ens.mean_all)
        (dashed,) = ax.plot(x, y, "--", color=color, lw=1.0)
        dashed.set_gid(f"all rho_l2={rho_l2:g}")
    ax.set_xscale("log")
    ax.set_yscale("log")
    ax.set_xlabel(style.LABELS["t"])
    ax.set_ylabel(style.LABELS["vbar"])
    return ax


@style.styled
def draw(trajectories: Mapping[Key, Any], records: Mapping[Key, Sequence[Mapping[str, Any]]],
         ls: Sequence[float] = LS, axes: Sequence[Axes] | None = None,
         t_max: float = T_MAX, rhos: Sequence[float] = RHOS,
         ) -> tuple[Figure | SubFigure, Sequence[Axes]]:
    """Fig. 2 from one trajectory and the records of each ``(l, rho_l2)``.

    ``axes`` (four, default a 2x2 grid): trajectories of ``ls[0]``, ``ls[1]``, then the
    speeds of ``ls[0]``, ``ls[1]``. Returns ``(figure, axes)``.
    """
    if axes is None:
        fig = style.new_figure((min(3.5 * len(ls), style.DOUBLE_COLUMN), 5.6))
        grid = fig.subplots(2, len(ls), squeeze=False)
        axes = [*grid[0], *grid[1]]
    letters = "abcdefgh"
    for j, l in enumerate(ls):
        trajs = {r: tr for (ll, r), tr in trajectories.items() if data._close(ll, l)}
        recs = {r: rs for (ll, r), rs in records.items() if data._close(ll, l)}
        top, bottom = axes[j], axes[len(ls) + j]
        draw_trajectories(top, trajs, t_max=t_max, rhos=rhos)
        draw_speeds(bottom, recs, rhos=rhos)
        for k, ax in ((j, top), (len(ls) + j, bottom)):
            ax.set_title(rf"({letters[k]}) $l/d={l:g}$", loc="left")
    return axes[0].figure, axes


def from_campaign(campaign: data.CampaignLike, ls: Sequence[float] = LS,
                  rhos: Sequence[float] = RHOS) -> tuple[Figure, list[str]]:
    """Fig. 2 from a campaign: the first stored trajectory and all records per condition.

    Returns ``(figure, notes)``; raises :class:`~rodfall.figures.data.MissingDataError`
    when none of the conditions is there.
    """
    req = data.Requirement("Fig. 2", REQUIREMENT.preset,
                           tuple(data.Condition(float(l), float(r), 0.0)
                                 for l in ls for r in rhos))
    available = campaign.conditions()
    present, notes = data.check(req, available)
    trajectories, records = {}, {}
    for cond in present:
        found = data.match_condition(cond, available)
        assert found is not None  # data.check found it there
        l, rho_l2, mu = found
        recs = campaign.records(l, rho_l2, mu)
        trajs = campaign.trajectories(l, rho_l2, mu, n=1)
        if recs:
            records[(l, rho_l2)] = recs
        if trajs:
            trajectories[(l, rho_l2)] = trajs[0]
        else:
            notes.append(f"Fig. 2: no stored trajectory for l/d={l:g}, rho l^2={rho_l2:g}")
    fig, _ = draw(trajectories, records, ls=ls, rhos=rhos)
    return cast(Figure, fig), notes  # no axes given: draw made a Figure
