"""Rods ten times longer than the paper's: speed, the contact's domain and orientation.

Three panels (beyond the paper; the tables come from ``validation/long-rods/report.py``,
nothing is computed here): (a) the cumulative fall speed at the run's end ``T`` against
``rho l^2``, one line per ``l/d`` (the paper's exact grid for ``l/d <= 10000`` at its ``T``,
the fast ``long-rods`` preset beyond, exact spot checks as open squares), with the speed
at which a head-on impact overlaps by ``d/4`` drawn dotted; (b) the fraction of runs that
left the soft contact's domain (an overlap past ``d/4``); (c) the mean ``|sin theta|`` in
each quarter of ``T`` where the speed still rises (1: upright).
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import style

__all__ = ["draw"]


def draw(speeds: pd.DataFrame, left: pd.DataFrame, orientation: pd.DataFrame,
         v_guard: float) -> tuple[Figure, dict[str, object]]:
    """The three-panel figure.

    Parameters
    ----------
    speeds : DataFrame
        Columns ``source`` ("paper", "fast", "exact" or another label, e.g. a stiffer
        contact's, drawn as grey diamonds), ``l``, ``rho_l2``, ``v``, ``v_se`` (sqrt(g d));
        one row per condition with runs that ran to ``T``.
    left : DataFrame
        Columns ``l``, ``rho_l2``, ``frac_left`` (0-1), ``n`` (runs): the fast runs.
    orientation : DataFrame
        Columns ``l``, ``rho_l2``, ``quarter`` (1-4), ``sin_mean``, ``sin_se``.
    v_guard : float
        The impact speed whose overlap ``v sqrt(m/k)`` is ``d/4``, in sqrt(g d).

    Returns
    -------
    (Figure, dict of the three Axes by panel letter)
    """
    fig = style.new_figure((style.DOUBLE_COLUMN, 2.9))
    axes = fig.subplots(1, 3)
    ax_v, ax_f, ax_o = axes
    for l, rows in speeds[speeds["source"].isin(["paper", "fast"])].groupby("l", sort=True):
        rows = rows.sort_values("rho_l2")
        style.errorbar_series(ax_v, float(l), rows["rho_l2"].to_numpy(float),
                              rows["v"].to_numpy(float), rows["v_se"].to_numpy(float),
                              "speed", True)
    exact = speeds[speeds["source"] == "exact"]
    if len(exact):
        ax_v.errorbar(exact["rho_l2"], exact["v"], yerr=exact["v_se"], ls="none", marker="s",
                      ms=7, mfc="none", mec="k", ecolor="k", mew=0.9, zorder=5,
                      label="exact, same seeds").lines[0].set_gid("exact spot")
    others = speeds[~speeds["source"].isin(["paper", "fast", "exact"])]
    for (source, _), rows in others.groupby(["source", "l"], sort=True):
        ax_v.errorbar(rows["rho_l2"], rows["v"], yerr=rows["v_se"], ls="none", marker="D",
                      ms=4, color="0.3", zorder=5, label=str(source)
                      ).lines[0].set_gid(f"speed {source}")
    ax_v.axhline(v_guard, color="0.35", lw=0.8, ls=":", zorder=1).set_gid("guard speed")
    ax_v.annotate(rf"overlap $d/4$ head-on: $v={v_guard:.0f}$", (0.02, v_guard),
                  xycoords=("axes fraction", "data"), xytext=(0, 2),
                  textcoords="offset points", fontsize=7, color="0.25", va="bottom")
    ax_v.set(xscale="log", yscale="log", xlabel=r"$\rho l^2$", xlim=style.RHO_RANGE,
             ylabel=r"$-\Delta y / T$ $[\sqrt{gd}]$", ylim=(10.0, 3.0 * v_guard))
    if len(exact) or len(others):
        ax_v.legend(fontsize=6, loc="lower right", frameon=False)
    style.l_figure_legend(fig, sorted({float(x) for x in speeds["l"]}), ncols=5, fontsize=7,
                          title_fontsize=7)
    for l, rows in left.groupby("l", sort=True):
        rows = rows.sort_values("rho_l2")
        (line,) = ax_f.plot(rows["rho_l2"], rows["frac_left"], marker=style.marker_for_l(float(l)),
                            color=style.color_for_l(float(l)), mfc="none", ms=4.5, lw=1.0)
        line.set_gid(f"left l={float(l):g}")
    ax_f.set(xscale="log", xlim=style.RHO_RANGE, ylim=(-0.03, 1.03), xlabel=r"$\rho l^2$",
             ylabel="fraction left the domain")
    cmap = style.color_for_rho
    rhos = sorted(orientation["rho_l2"].unique())
    for (l, rho), rows in orientation.groupby(["l", "rho_l2"], sort=True):
        rows = rows.sort_values("quarter")
        ax_o.errorbar(rows["quarter"], rows["sin_mean"], yerr=rows["sin_se"],
                      marker=style.marker_for_l(float(l)), color=cmap(float(rho), rhos),
                      mfc="none", ms=4.5, lw=1.0,
                      label=rf"$\rho l^2={float(rho):.3g}$")
    ax_o.set(xticks=np.arange(1, 5), xticklabels=["1", "2", "3", "4"],
             xlabel=r"quarter of $T$ (fast, speed still rising)",
             ylabel=r"$\langle|\sin\theta|\rangle$", ylim=(0, 1.05))
    if len(orientation):
        ax_o.legend(fontsize=6, loc="lower right", frameon=False)
    for ax, letter in zip(axes, "abc", strict=True):
        ax.text(0.0, 1.02, f"({letter})", transform=ax.transAxes, fontsize=9, va="bottom")
    return fig, dict(zip("abc", axes, strict=True))
