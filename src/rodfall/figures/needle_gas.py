"""Needle gas: rod diffusion without gravity, ``D_cm`` and ``D_rot`` vs ``rho l^2``.

Two log-log panels from the ``needle-gas`` campaign (``g = 0``, ``eps = 1``): the
centre-of-mass diffusion coefficient ``D_cm / (l v_T)`` and the rotational one
``D_rot l / v_T`` against ``n* = rho l^2``, with standard errors across realizations.
``v_T = sqrt(2 <E> / 3m)`` is each run's equipartition speed
(:func:`rodfall.analysis.thermal_speed`), so runs of different energies compare. Guides:
the published high-density exponents of an infinitely thin needle among point obstacles
(Höfling, Frey & Franosch, PRL 101, 120605 (2008)), ``D_cm ~ n*^0.8`` after its minimum
and ``D_rot ~ n*^-2`` (Doi-Edwards), and a dashed ``D_cm ~ n*^-1`` where ``rho d l`` nears
1: sliding along the tube ends on an obstacle in front of the rod's end after a free
path ``1 / (rho d)``, so a rod of finite ``d`` is no needle there. The coefficients are fitted by
:func:`rodfall.analysis.ensemble_diffusion` over a window of lags given as fractions of
the run length (:data:`FIT_WINDOW`); nothing is computed in :func:`draw`.
"""

from __future__ import annotations

from typing import cast

import numpy as np
import pandas as pd
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure

from ..analysis import ensemble_diffusion, thermal_speed
from . import data, style

__all__ = ["COLUMNS", "FIT_WINDOW", "GUIDES", "REQUIREMENT", "diffusion_table", "draw",
           "from_campaign"]

REQUIREMENT = data.Requirement("needle-gas figure", "needle-gas")
#: Fit window of the MSD slopes, as fractions of each condition's run length.
FIT_WINDOW = (0.05, 0.25)
#: Guides per panel: (slope, rho l^2 range, line style); the solid ones are the published
#: needle exponents, the dashed one the finite-thickness free path ``1 / (rho d)``.
GUIDES = {"D_cm": ((0.8, (5.0, 100.0), "solid"), (-1.0, (200.0, 1000.0), "dashed")),
          "D_rot": ((-2.0, (10.0, 1000.0), "solid"),)}
#: Columns of :func:`diffusion_table`.
COLUMNS = ("l", "rho_l2", "D_cm", "D_cm_se", "D_rot", "D_rot_se", "D_cm_early", "n")


def diffusion_table(campaign: data.CampaignLike, mu: float = 0.0,
                    window: tuple[float, float] = FIT_WINDOW) -> pd.DataFrame:
    """One row per condition with stored trajectories (:data:`COLUMNS`).

    Reads every stored trajectory of each condition and hands the arrays to
    :func:`rodfall.analysis.ensemble_diffusion` (speeds :func:`~rodfall.analysis.thermal_speed`,
    length ``l``), fitting over ``window`` times the run length.
    """
    rows = []
    for cond in campaign.conditions():
        l, rho_l2, m = (float(v) for v in tuple(cond)[:3])
        if m != mu:
            continue
        trajs = campaign.trajectories(l, rho_l2, m)
        if not trajs:
            continue
        p = trajs[0].params
        T = min(float(tr.t[-1]) for tr in trajs)
        est = ensemble_diffusion(
            [np.column_stack((tr.x, tr.y)) for tr in trajs], [tr.theta for tr in trajs],
            float(trajs[0].t[1] - trajs[0].t[0]), window[0] * T, window[1] * T,
            speeds=[thermal_speed(tr.vx, tr.vy, tr.omega, p.m, p.inertia) for tr in trajs],
            length=p.l)
        rows.append({"l": l, "rho_l2": rho_l2, **est._asdict()})
    return pd.DataFrame(rows, columns=list(COLUMNS))


@style.styled
def draw(table: pd.DataFrame, axes: tuple[Axes, Axes] | None = None,
         ) -> tuple[Figure | SubFigure, tuple[Axes, Axes]]:
    """Both panels from :func:`diffusion_table` rows; returns ``(figure, (ax_cm, ax_rot))``.

    Data lines have ``gid = "D_cm l=<l>"`` and ``"D_rot l=<l>"``; guides ``"guide"``.
    """
    if axes is None:
        fig = style.new_figure((style.DOUBLE_COLUMN, 2.9))
        axes = tuple(fig.subplots(1, 2))
    labels = {"D_cm": r"$D_\mathrm{cm}/(l v_T)$", "D_rot": r"$D_\mathrm{rot}\, l / v_T$"}
    for ax, key, tag in zip(axes, ("D_cm", "D_rot"), ("(a)", "(b)"), strict=True):
        series = []
        for l, rows in table.groupby("l", sort=True):
            rows = rows.sort_values("rho_l2")
            y = rows[key].to_numpy(dtype=float)
            ok = np.isfinite(y) & (y > 0)
            series.append((float(l), rows["rho_l2"].to_numpy(dtype=float)[ok], y[ok],
                           rows[f"{key}_se"].to_numpy(dtype=float)[ok]))
        x, y = style.loglog_series(ax, series, key, label=True)
        for slope, x_range, line_style in GUIDES[key]:
            style.guide_through_data(ax, slope, x, y, x_range, style=line_style,
                                     factor=2.0 if slope > 0 else 0.5,
                                     text=style.slope_text(slope, r"(\rho l^2)"))
        ax.set_xlabel(style.LABELS["rho_l2"])
        ax.set_ylabel(labels[key])
        ax.legend(loc="best")
        ax.set_title(tag, loc="left")
    return axes[0].figure, axes


def from_campaign(campaign: data.CampaignLike, mu: float = 0.0) -> tuple[Figure, list[str]]:
    """The needle-gas figure from a campaign's stored trajectories; ``(figure, notes)``."""
    table = diffusion_table(campaign, mu)
    if table.empty:
        raise data.MissingDataError(
            "the needle-gas figure needs stored trajectories of g = 0 runs; run the "
            "'needle-gas' preset (rodfall sweep run needle-gas --out DIR), or export it "
            "with --trajectories 12")
    notes = []
    lone = table[table["n"] < 2]
    if len(lone):
        notes.append(f"needle-gas: {len(lone)} condition(s) with one realization: no error bar")
    fig, _ = draw(table)
    return cast(Figure, fig), notes  # no axes given: draw made a Figure
