"""Two campaigns of one grid against each other: each observable of B against A per
condition (log-log, the identity dashed), coloured by ``l/d`` (and marked by ``mu``
where the table has several), and the distribution of the differences in combined
standard errors ``z`` beside a unit normal.

Draws :func:`rodfall.analysis.agreement.compare_summaries` rows; nothing is computed here.
"""

from __future__ import annotations

import itertools
from typing import Any

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure
from matplotlib.ticker import NullFormatter

from ..analysis.agreement import OBSERVABLES
from . import style

__all__ = ["LABELS", "draw"]

#: Markers of the friction coefficients, in increasing order (cycled beyond five), where a
#: table has several.
MU_MARKERS = ("o", "s", "^", "D", "v")
LABELS = {"plateau_speed": r"plateau speed $v_\infty$", "tau_rot": r"$\tau_\mathrm{rot}$",
          "trapped_fraction": "trapped fraction", "trap_distance": r"mean trap distance"}


@style.styled
def draw(table: pd.DataFrame, names: tuple[str, str] = ("exact", "fast"),
         ) -> tuple[Figure | SubFigure, np.ndarray]:
    """Four scatter panels (B against A per observable) and one of the ``z`` histograms;
    returns ``(figure, axes)``. Points have ``gid = "<observable> l=<l>"`` (with several
    ``mu``: ``"<observable> l=<l> mu=<mu>"``)."""
    fig = style.new_figure((style.DOUBLE_COLUMN, 4.8))
    axes = fig.subplots(2, 3)
    lengths = sorted(table["l"].unique())
    colors = {l: style.color_for_l(l) for l in lengths}
    mus = sorted(table["mu"].unique()) if "mu" in table.columns else []
    markers = dict(zip(mus, itertools.cycle(MU_MARKERS))) if len(mus) > 1 else {}
    for ax, (name, _, _) in zip(axes.flat, OBSERVABLES, strict=False):
        _scatter(ax, table, name, lengths, colors, markers, names)
    z_handles = _z_panel(axes.flat[4], table)
    # the legends in the empty sixth panel, clear of the histograms and points
    key = axes.flat[5]
    key.set_axis_off()
    if z_handles:
        key.add_artist(key.legend(handles=z_handles, title="z of", loc="upper center",
                                  frameon=False))
    handles = [axes.flat[0].plot([], [], "o", color=colors[l], ms=4, label=f"{l:g}")[0]
               for l in lengths]
    legend = key.legend(handles=handles, title=r"$l/d$",
                        loc="lower left" if markers else "lower center", ncols=2,
                        frameon=False)
    if markers:
        key.add_artist(legend)
        handles = [axes.flat[0].plot([], [], m, color="0.3", ms=4, label=f"{mu:g}")[0]
                   for mu, m in markers.items()]
        key.legend(handles=handles, title=r"$\mu$", loc="lower right", frameon=False)
    return fig, axes


def _scatter(ax: Axes, table: pd.DataFrame, name: str, lengths: list[float],
             colors: dict[float, Any], markers: dict[float, str],
             names: tuple[str, str]) -> None:
    """One observable, B against A: a point per condition (``markers``: per ``mu``, or
    empty for one marker)."""
    a, b = table[f"{name}_a"].to_numpy(float), table[f"{name}_b"].to_numpy(float)
    log = name != "trapped_fraction"
    ok = np.isfinite(a) & np.isfinite(b) & ((a > 0) & (b > 0) if log else True)
    groups: list[tuple[float | None, str, np.ndarray]] = [
        (mu, m, table["mu"].to_numpy() == mu) for mu, m in markers.items()]
    if not groups:
        groups = [(None, "o", np.ones(len(table), dtype=bool))]
    for l in lengths:
        for mu, marker, of_mu in groups:
            sel = ok & of_mu & (table["l"].to_numpy() == l)
            if not sel.any():
                continue
            ax.errorbar(a[sel], b[sel], xerr=table[f"{name}_a_se"].to_numpy(float)[sel],
                        yerr=table[f"{name}_b_se"].to_numpy(float)[sel], fmt=marker, ms=3,
                        color=colors[l], elinewidth=0.6,
                        gid=f"{name} l={l:g}" + ("" if mu is None else f" mu={mu:g}"))
    if ok.any():
        lo, hi = min(a[ok].min(), b[ok].min()), max(a[ok].max(), b[ok].max())
        if log:
            ax.set_xscale("log")
            ax.set_yscale("log")
            for axis in (ax.xaxis, ax.yaxis):  # labelled minor ticks collide on a short span
                axis.set_minor_formatter(NullFormatter())
        ax.plot([lo, hi], [lo, hi], "--", color="0.5", lw=0.8, gid="identity")
    ax.set_xlabel(f"{LABELS[name]}, {names[0]}")
    ax.set_ylabel(names[1])
    z = table[f"{name}_z"].to_numpy(float)
    z = z[np.isfinite(z)]
    if z.size:
        ax.set_title(f"z: {z.mean():+.2f} ± {z.std(ddof=1) if z.size > 1 else 0:.2f}\n"
                     f"n = {z.size}, |z| > 3: {int(np.sum(np.abs(z) > 3))}",
                     fontsize=style.MIN_FONT_PT)
    else:  # e.g. tau_rot where no ensemble C(t) reaches 1/e within the lag window
        ax.text(0.5, 0.5, "no condition with a value\nin both campaigns", ha="center",
                va="center", transform=ax.transAxes, fontsize=style.MIN_FONT_PT,
                gid="no values")
        ax.set_xticks([])
        ax.set_yticks([])


def _z_panel(ax: Axes, table: pd.DataFrame) -> list[Any]:
    """Histograms of ``z`` per observable and the unit normal; returns the histograms'
    legend handles (drawn beside the panel)."""
    bins = list(np.linspace(-5, 5, 21))
    handles = []
    for name, _, _ in OBSERVABLES:
        z = table[f"{name}_z"].to_numpy(float)
        z = np.clip(z[np.isfinite(z)], -4.99, 4.99)
        if not z.size:
            continue
        *_, patches = ax.hist(z, bins=bins, histtype="step", density=True, label=LABELS[name],
                              gid=f"z {name}", lw=1.0)
        handles.append(patches[0] if isinstance(patches, list) else patches)
    grid = np.linspace(-5, 5, 201)
    ax.plot(grid, np.exp(-0.5 * grid**2) / np.sqrt(2 * np.pi), color="k", lw=0.8,
            gid="normal")
    ax.set_xlabel(r"$z$ (clipped at $\pm 5$)")
    ax.set_ylabel("density")
    return handles
