"""Local slopes of the plateau speed and of ``tau_rot`` against density (beyond the paper).

Three panels, one line per ``l/d``: (a) ``d ln v / d ln(rho l^2)`` against ``rho l^2``
with the paper's guide exponents of Fig. 3(b), -1/2 (dilute) and 1 (intermediate); (b) the
same slopes against ``rho d^(1/3) l^(5/3)`` with those of Fig. 3(c), 1 and -1/2 (dense);
(c) ``d ln tau_rot / d ln(rho l^2)`` with Fig. 4's 1/2 and 1. The guides are labelled
horizontal lines. Each point is a slope between neighbouring densities at their geometric
midpoint with its standard error, as :func:`rodfall.analysis.slopes.local_slope_table`
computes them (nothing is computed here). Filled markers: both ends stationary; open
markers: an end whose cumulative speed still changes from ``T/2`` to ``T``
(:mod:`rodfall.analysis.stationarity`). A second table (``compare``, e.g. the same rods
run three times longer) is drawn dashed with smaller markers.
"""

from __future__ import annotations

from collections.abc import Sequence

import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure
from matplotlib.lines import Line2D

from . import style

__all__ = ["GUIDES", "draw"]

#: Guide exponents per panel: (value, label), from the paper's Figs. 3(b), 3(c) and 4.
GUIDES = {
    "speed_rho_l2": ((-0.5, r"$-1/2$: $\sqrt{g/(\rho l)}$"),
                     (1.0, r"$1$: $\sqrt{g}\,\rho l^{5/2}$")),
    "speed_x_dense": ((1.0, r"$1$: $\sqrt{g}\,\rho l^{5/2}$"),
                      (-0.5, r"$-1/2$: $\sqrt{g/(\rho d)}$")),
    "tau_rho_l2": ((0.5, r"$1/2$: $(\rho l^2)^{1/2}$"), (1.0, r"$1$: $\rho l^2$")),
}


def _guides(ax: Axes, guides: Sequence[tuple[float, str]]) -> None:
    for value, text in guides:
        line = ax.axhline(value, color="0.35", lw=0.8, ls=":", zorder=1)
        line.set_gid(f"guide {value:g}")
        # a negative guide is shared by both ends of the curve: its label goes below the
        # line mid-panel, where the curve is above it
        below = value < 0
        ax.annotate(text, (0.5 if below else 1.0, value),
                    xycoords=("axes fraction", "data"), xytext=(0 if below else -2,
                                                                -2 if below else 2),
                    textcoords="offset points", ha="center" if below else "right",
                    va="top" if below else "bottom",
                    fontsize=6, color="0.25", zorder=4,
                    bbox={"fc": "white", "ec": "none", "alpha": 0.75, "pad": 0.5})
    ax.axhline(0.0, color="0.8", lw=0.6, zorder=0)


def _series(ax: Axes, table: pd.DataFrame, x: str, gid: str, dashed: bool) -> None:
    for l, rows in table.groupby("l", sort=True):
        color, marker = style.color_for_l(float(l)), style.marker_for_l(float(l))
        xs, ys = rows[x].to_numpy(dtype=float), rows["slope"].to_numpy(dtype=float)
        es = rows["slope_se"].to_numpy(dtype=float)
        (line,) = ax.plot(xs, ys, ls="--" if dashed else "-", color=color, lw=0.7, zorder=2)
        line.set_gid(f"{gid} l={float(l):g}")
        ax.errorbar(xs, ys, yerr=es, ls="none", color=color, elinewidth=0.5, capsize=0,
                    zorder=2)
        steady = rows["stationary"].to_numpy(dtype=bool)
        size = 2.5 if dashed else 3.5
        for mask, face in ((steady, color), (~steady, "white")):
            if mask.any():
                pts = ax.plot(xs[mask], ys[mask], ls="none", marker=marker, color=color,
                              mfc=face, ms=size, zorder=3)[0]
                pts.set_gid(f"{gid} l={float(l):g} " + ("stationary" if face == color
                                                         else "not stationary"))
    ax.set_xscale("log")


@style.styled
def draw(speed: pd.DataFrame, tau: pd.DataFrame | None = None,
         compare: tuple[pd.DataFrame, pd.DataFrame | None] | None = None,
         labels: tuple[str, str] = ("", ""),
         ) -> tuple[Figure, list[Axes]]:
    """The local-slope figure from :func:`~rodfall.analysis.slopes.local_slope_table`
    tables (columns ``l, rho_l2_mid, x_dense_mid, slope, slope_se, stationary``).

    Parameters
    ----------
    speed, tau : DataFrame
        Local slopes of the plateau speed and of ``tau_rot`` (``tau`` optional: two panels
        without it).
    compare : (DataFrame, DataFrame or None), optional
        The same two tables from another campaign, drawn dashed.
    labels : (str, str)
        Legend entries of the line styles (``speed`` and ``compare``), e.g. the two ``T``.

    Returns
    -------
    (Figure, list of Axes)
        Data lines have ``gid = "<panel> l=<l>"`` with panels ``speed``, ``speed_dense``,
        ``tau`` (``compare``'s with a ``" compare"`` suffix on the panel); guides
        ``"guide <value>"``.
    """
    n = 3 if tau is not None else 2
    fig = style.new_figure((3.0 * n, 2.6))
    axes = list(fig.subplots(1, n, sharey=False))
    panels: list[tuple[Axes, str, str, str, str]] = [
        (axes[0], "speed", "rho_l2_mid", "speed_rho_l2", "rho_l2"),
        (axes[1], "speed_dense", "x_dense_mid", "speed_x_dense", "rho_d13_l53")]
    if tau is not None:
        panels.append((axes[2], "tau", "rho_l2_mid", "tau_rho_l2", "rho_l2"))
    for i, (ax, gid, x, guides, xlabel) in enumerate(panels):
        own = tau if gid == "tau" else speed
        if own is not None:
            _series(ax, own, x, gid, dashed=False)
        if compare is not None:
            other = compare[1] if gid == "tau" else compare[0]
            if other is not None:
                _series(ax, other, x, gid + " compare", dashed=True)
        _guides(ax, GUIDES[guides])
        ax.set_xlabel(style.LABELS[xlabel])
        quantity = r"\tau_\mathrm{rot}" if gid == "tau" else r"\langle\bar v_y\rangle"
        ax.set_ylabel(rf"$d\ln {quantity}/d\ln\rho$")
        ax.set_title(f"({'abc'[i]})", loc="left")
    ls = sorted({float(v) for t in (speed, tau, *(compare or ())) if t is not None
                 for v in t["l"].unique()})
    legend = style.l_legend(axes[-1], ls, loc="upper left", bbox_to_anchor=(1.02, 1.0),
                            borderaxespad=0.0)
    extra = [Line2D([], [], color="0.3", marker="o", ms=3.5, label="stationary"),
             Line2D([], [], color="0.3", marker="o", mfc="white", ms=3.5, ls="none",
                    label="not stationary at T")]
    if compare is not None:
        extra = [Line2D([], [], color="0.3", ls="-", label=labels[0] or "speed"),
                 Line2D([], [], color="0.3", ls="--", label=labels[1] or "compare"), *extra]
    if legend is not None:
        axes[-1].add_artist(legend)
    axes[-1].legend(handles=extra, loc="lower left", bbox_to_anchor=(1.02, 0.0),
                    borderaxespad=0.0)
    fig.set_layout_engine("constrained")
    return fig, axes
