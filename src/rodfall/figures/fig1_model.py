"""Fig. 1: the model, drawn from a real configuration of a run.

The rod (a spherocylinder of length ``l`` and diameter ``d``, to scale) at one sample of
a stored trajectory, the obstacles of that run near it (regenerated from the run's
parameters and seed: :func:`rodfall.start.run_obstacles`,
selected with :meth:`rodfall.ObstacleField.near_segment`), and, for the obstacle
closest to the rod, the contact coordinate ``s`` along the axis and the contact normal
``u_n`` (from the rod toward the obstacle); an arrow shows gravity ``g``. The sample is
the first one in contact with an obstacle, else the first one. Obstacles of radius
``a > 0`` (``Params.obstacle_radius``) are drawn as disks of that radius, to scale.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any, cast

import numpy as np
from matplotlib.axes import Axes
from matplotlib.collections import Collection, PatchCollection
from matplotlib.figure import Figure, SubFigure
from matplotlib.patches import Circle, FancyArrowPatch, Polygon

from ..obstacles import ObstacleField, closest_points
from ..start import run_obstacles
from . import data, style

__all__ = ["REQUIREMENT", "Configuration", "capsule", "configuration", "draw",
           "from_campaign"]

REQUIREMENT = data.Requirement("Fig. 1", "demo", ())


@dataclass(frozen=True)
class Configuration:
    """A rod and the obstacles around it (lengths in ``d``)."""

    l: float
    d: float
    x: float
    y: float
    theta: float
    obstacles: np.ndarray  #: (k, 2) positions, nearest periodic images
    t: float = math.nan
    rho_l2: float = math.nan
    obstacle_radius: float = 0.0  #: disks of this radius (0: points)


def obstacles_of(trajectory: Any) -> np.ndarray:
    """The run's obstacle field, regenerated from its parameters and seed, shape (N, 2)."""
    if trajectory.seed is None:
        raise ValueError("the run has no seed (obstacles were supplied); cannot regenerate")
    return run_obstacles(trajectory.params, int(trajectory.seed))


def configuration(trajectory: Any, index: int | None = None, window: float | None = None,
                  field: ObstacleField | None = None) -> Configuration:
    """The configuration at sample ``index`` (default: first contact, else 0).

    Obstacles within ``window`` (default ``0.85 l + 2 d``, which covers the view that
    :func:`draw` shows) of the rod's axis are kept.
    """
    p = trajectory.params
    if index is None:
        touching = np.flatnonzero(np.asarray(trajectory.n_contacts) > 0)
        index = int(touching[0]) if touching.size else 0
    if field is None:
        field = ObstacleField(obstacles_of(trajectory), p.box)
    a = p.obstacle_radius
    window = 0.85 * p.l + 2.0 * p.d + a if window is None else window
    x, y, theta = (float(np.asarray(a)[index]) for a in (trajectory.x, trajectory.y,
                                                          trajectory.theta))
    pos, _ = field.near_segment(x, y, theta, 0.5 * p.l, window)
    return Configuration(p.l, p.d, x, y, theta, pos, float(trajectory.t[index]), p.rho_l2, a)


def capsule(x: float, y: float, theta: float, l: float, d: float, n: int = 24) -> np.ndarray:
    """Outline of a spherocylinder (centre ``(x, y)``, axis angle ``theta``), shape (m, 2)."""
    arc = np.linspace(-0.5 * math.pi, 0.5 * math.pi, n)
    right = np.column_stack((0.5 * l + 0.5 * d * np.cos(arc), 0.5 * d * np.sin(arc)))
    left = -right
    local = np.vstack((right, left))
    c, s = math.cos(theta), math.sin(theta)
    return cast("np.ndarray", local @ np.array([[c, s], [-s, c]]) + np.array([x, y]))


def _arrow(ax: Axes, start: np.ndarray, end: np.ndarray, color: str, style_: str = "-|>",
           lw: float = 1.0) -> None:
    ax.add_patch(FancyArrowPatch(tuple(start), tuple(end), arrowstyle=style_,
                                 mutation_scale=8, color=color, lw=lw, shrinkA=0,
                                 shrinkB=0, zorder=4))


@style.styled
def draw(config: Configuration, ax: Axes | None = None) -> tuple[Figure | SubFigure, Axes]:
    """Draw the model from ``config``; returns ``(figure, axes)``.

    The rod outline has ``gid = "rod"``, the obstacles ``"obstacles"``, the contact point
    and the obstacle it refers to ``"contact"``.
    """
    if ax is None:
        fig = style.new_figure((style.SINGLE_COLUMN, 3.0))
        ax = fig.subplots()
    c = config
    center = np.array([c.x, c.y])
    u = np.array([math.cos(c.theta), math.sin(c.theta)])
    rod = Polygon(capsule(c.x, c.y, c.theta, c.l, c.d), closed=True, fc="0.8", ec="k",
                  lw=0.8, zorder=2, gid="rod")
    ax.add_patch(rod)
    ax.plot([c.x - 0.5 * c.l * u[0], c.x + 0.5 * c.l * u[0]],
            [c.y - 0.5 * c.l * u[1], c.y + 0.5 * c.l * u[1]], color="0.4", lw=0.5, ls=":")
    obs = np.asarray(c.obstacles, dtype=float).reshape(-1, 2)
    pts: Collection  # disks (PatchCollection) or points (PathCollection)
    if c.obstacle_radius > 0:
        pts = PatchCollection([Circle(tuple(o), c.obstacle_radius) for o in obs], fc="k",
                              ec="none", zorder=3)
        ax.add_collection(pts)
    else:
        pts = ax.scatter(obs[:, 0], obs[:, 1], s=6, color="k", zorder=3)
    ax.plot([c.x], [c.y], "+", color="k", ms=5, mew=0.8)
    pts.set_gid("obstacles")
    scale = 0.5 * c.l + c.d
    if len(obs):
        s_all, q = closest_points(c.x, c.y, c.theta, 0.5 * c.l, obs)
        i = int(np.argmin(q))
        s_i, foot = float(s_all[i]), center + s_all[i] * u
        normal = (obs[i] - foot) / max(q[i], 1e-300)
        (mark,) = ax.plot(*obs[i], "o", color="tab:red", ms=4, zorder=5)
        mark.set_gid("contact")
        # s: from the centre along the axis to the contact coordinate, offset sideways
        side = -normal * (0.12 * scale)
        _arrow(ax, center + side, foot + side, "tab:blue", "<|-|>", 0.8)
        ax.annotate(r"$s$", tuple(center + 1.8 * side + 0.5 * s_i * u),
                    color="tab:blue", ha="center", va="center")
        tip = foot + normal * (0.25 * scale)
        _arrow(ax, foot, tip, "tab:red")
        ax.annotate(r"$\mathbf{u}_n$", tuple(tip + normal * 0.06 * scale), color="tab:red",
                    ha="center", va="center")
    ax.annotate("", xy=(0.93, 0.62), xytext=(0.93, 0.92), xycoords="axes fraction",
                arrowprops=dict(arrowstyle="-|>", color="k", lw=1.0, mutation_scale=8))
    ax.annotate(r"$g$", (0.95, 0.75), xycoords="axes fraction", va="center")
    away = np.array([-u[1], u[0]])
    if len(obs) and float(np.dot(away, normal)) > 0:
        away = -away  # label l on the side away from the contact
    off = away * (0.5 * c.d + 0.28 * scale)
    _arrow(ax, center - 0.5 * c.l * u + off, center + 0.5 * c.l * u + off, "0.35", "<|-|>",
           0.6)
    ax.annotate(r"$l$", tuple(center + off + away * 0.07 * scale), ha="center", va="center",
                color="0.35")
    ax.annotate(r"$d$", tuple(center + (0.5 * c.l + c.d) * u + u * (0.06 * scale)),
                ha="center", va="center")
    ax.set_aspect("equal")
    ax.set_xlim(c.x - 1.1 * scale, c.x + 1.1 * scale)
    ax.set_ylim(c.y - 0.8 * scale, c.y + 0.8 * scale)
    ax.set_xlabel(style.LABELS["x"])
    ax.set_ylabel(style.LABELS["y"])
    title = rf"$l/d={c.l:g}$, $\rho l^2={c.rho_l2:g}$, $t\sqrt{{g/d}}={c.t:.4g}$"
    if c.obstacle_radius > 0:
        title += rf", $a/d={c.obstacle_radius:g}$"
    ax.set_title(title, fontsize=style.MIN_FONT_PT)
    return ax.figure, ax


def _preference(cond: data.Condition) -> tuple[bool, float, float]:
    """Frictionless first, then the shortest rod (thickest on the page), then the density
    nearest ``rho l^2 = 5`` (a few obstacles along the rod)."""
    l, rho_l2, mu = cond
    return (mu != 0.0, l, abs(math.log(rho_l2 / 5.0)))


def from_campaign(campaign: data.CampaignLike) -> tuple[Figure, list[str]]:
    """Fig. 1 from a stored trajectory of the campaign; returns ``(figure, notes)``."""
    conditions = list(campaign.conditions())
    for cond in sorted(conditions, key=_preference):
        trajs = campaign.trajectories(*cond, n=1)
        if trajs:
            fig, _ = draw(configuration(trajs[0]))
            return cast(Figure, fig), []  # no axes given: draw made a Figure
    raise data.MissingDataError(
        "Fig. 1 needs one stored trajectory (any condition) in the campaign; "
        "the 'demo' campaign preset provides them.")
