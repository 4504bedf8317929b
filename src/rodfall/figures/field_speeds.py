"""Beyond the paper: the speed and trapping of the rod in ordered fields and among disks.

Two figures from summary tables (``validation/fields/report.py`` selects the rows;
nothing is computed here):

- :func:`draw_lattice`: the plateau speed (top) and the trapped fraction (bottom) against
  ``rho l^2`` at one ``l/d``, square lattices left and triangular right, one line per
  disorder ``sigma`` (colour) and angle (solid: rows along gravity at angle 0; dashed:
  ``pi/8``), the Poisson field in black.
- :func:`draw_obstacle_size`: the plateau speed against ``rho l^2`` per obstacle radius
  ``a/d`` (colour) and ``l/d`` (marker), and the trapped fraction against the gap between
  obstacle surfaces ``1/(2 sqrt(rho)) - 2a`` over the rod's width ``d``.
"""

from __future__ import annotations

import numpy as np
import pandas as pd
from matplotlib.figure import Figure

from . import style

__all__ = ["draw_lattice", "draw_obstacle_size"]

_SIGMA_COLORS = {0.0: "tab:blue", 0.1: "tab:orange", 1.0: "tab:green"}
_RADIUS_COLORS = {0.0: "k", 0.5: "tab:blue", 2.0: "tab:orange", 5.0: "tab:red"}


def _color(table: dict[float, str], value: float) -> str:
    return next((c for v, c in table.items() if np.isclose(v, value)), "tab:gray")


def draw_lattice(lattice: pd.DataFrame, poisson: pd.DataFrame) -> tuple[Figure, np.ndarray]:
    """Speed and trapping in lattices beside Poisson.

    Parameters
    ----------
    lattice : DataFrame
        Summary rows of one ``l/d``: ``field`` ("square", "triangular"), ``field_angle``
        (rad), ``field_disorder``, ``rho_l2``, ``plateau_speed``, ``plateau_speed_se``
        (sqrt(g d)), ``n_trapped``, ``n_runs``.
    poisson : DataFrame
        The Poisson field's rows (same columns but the field's).

    Returns
    -------
    (Figure, 2x2 array of Axes): speed (top) and trapped fraction (bottom), square (left)
    and triangular (right).
    """
    fig = style.new_figure((style.DOUBLE_COLUMN, 4.6))
    axes = fig.subplots(2, 2, sharex=True)
    for col, kind in enumerate(("square", "triangular")):
        ax_v, ax_t = axes[0, col], axes[1, col]
        groups = [("Poisson", poisson, "k", "-")]
        rows = lattice[lattice["field"] == kind]
        for (angle, sigma), g in rows.groupby(["field_angle", "field_disorder"], sort=True):
            ls = "-" if np.isclose(angle, 0.0) else "--"
            label = (rf"$\sigma={sigma:g}$, " + ("angle 0" if ls == "-" else r"angle $\pi/8$"))
            groups.append((label, g, _color(_SIGMA_COLORS, float(sigma)), ls))
        for label, g, color, ls in groups:
            g = g.sort_values("rho_l2")
            v = g["plateau_speed"].to_numpy(dtype=float)
            ok = np.isfinite(v) & (v > 0)
            (line,) = ax_v.plot(g["rho_l2"][ok], v[ok], color=color, ls=ls, lw=1.0,
                                marker="o", ms=2.5, label=label)
            line.set_gid(f"speed {kind} {label}")
            frac = g["n_trapped"].to_numpy(dtype=float) / g["n_runs"].to_numpy(dtype=float)
            (line,) = ax_t.plot(g["rho_l2"], frac, color=color, ls=ls, lw=1.0, marker="o",
                                ms=2.5)
            line.set_gid(f"trapped {kind} {label}")
        ax_v.set(xscale="log", yscale="log", title=f"{kind} lattices",
                 ylabel=r"$-\langle\bar v_y\rangle$ $[\sqrt{gd}]$")
        ax_t.set(xscale="log", xlabel=r"$\rho l^2$", ylabel="trapped fraction",
                 ylim=(-0.03, 1.03))
        ax_v.legend(fontsize=6, loc="lower left", frameon=False, ncols=2)
    return fig, axes


def draw_obstacle_size(table: pd.DataFrame) -> tuple[Figure, np.ndarray]:
    """Speed and trapping among disks of radius ``a``.

    Parameters
    ----------
    table : DataFrame
        Summary rows: ``l``, ``obstacle_radius`` (``a``, in d), ``rho_l2``,
        ``plateau_speed``, ``plateau_speed_se``, ``n_trapped``, ``n_runs``, and ``gap``
        (``1/(2 sqrt(rho)) - 2a``, in d).

    Returns
    -------
    (Figure, the two Axes): speed against ``rho l^2``; trapped fraction against the gap.
    """
    fig = style.new_figure((style.DOUBLE_COLUMN, 2.7))
    ax_v, ax_t = fig.subplots(1, 2)
    for (l, a), g in table.groupby(["l", "obstacle_radius"], sort=True):
        g = g.sort_values("rho_l2")
        color, marker = _color(_RADIUS_COLORS, float(a)), style.marker_for_l(float(l))
        label = rf"$l/d={l:g}$, $a/d={a:g}$"
        v = g["plateau_speed"].to_numpy(dtype=float)
        ok = np.isfinite(v) & (v > 0)
        (line,) = ax_v.plot(g["rho_l2"][ok], v[ok], color=color, marker=marker, mfc="none",
                            ms=3.5, lw=1.0, label=label)
        line.set_gid(f"speed l={l:g} a={a:g}")
        frac = g["n_trapped"].to_numpy(dtype=float) / g["n_runs"].to_numpy(dtype=float)
        gap = g["gap"].to_numpy(dtype=float)
        keep = gap > 0
        (line,) = ax_t.plot(gap[keep], frac[keep], color=color, marker=marker, mfc="none",
                            ms=3.5, lw=1.0)
        line.set_gid(f"trapped l={l:g} a={a:g}")
    ax_v.set(xscale="log", yscale="log", xlabel=r"$\rho l^2$",
             ylabel=r"$-\langle\bar v_y\rangle$ $[\sqrt{gd}]$")
    ax_v.legend(fontsize=6, loc="lower left", frameon=False, ncols=2)
    ax_t.axvline(1.0, color="0.5", lw=0.8, ls=":").set_gid("gap = d")
    ax_t.set(xscale="log", xlabel=r"gap between obstacle surfaces $[d]$",
             ylabel="trapped fraction", ylim=(-0.03, 1.03))
    return fig, np.array([ax_v, ax_t])
