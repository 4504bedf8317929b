"""The obstacle fields in the style of Fig. 1: a rod at its start in each kind of field.

Each panel is a real start (:func:`rodfall.start.draw_start` of a run's parameters and
seed: the field that run would use and the rod at the box centre, free of obstacles),
drawn by :func:`rodfall.figures.fig1_model.draw`: the paper's Poisson points, square and
triangular lattices at the same number density, turned by ``field_angle`` and displaced by
``field_disorder``, and obstacles of finite radius.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, replace

from matplotlib.figure import Figure

from ..params import Params
from ..start import draw_start
from . import style
from .fig1_model import Configuration, draw

__all__ = ["PANELS", "Panel", "configuration", "draw_fields"]


@dataclass(frozen=True)
class Panel:
    """One field to draw: its parameters, the run seed and a title."""

    params: Params
    seed: int
    title: str


_BASE = Params(l=20.0, rho_l2=15.0)
#: The panels of :func:`draw_fields`: Poisson, square and triangular lattices at angle 0
#: and pi/8, one displaced by 0.3 spacings, and Poisson disks of radius d.
PANELS = (
    Panel(_BASE, 1, "Poisson (the paper's)"),
    Panel(replace(_BASE, field="square"), 1, "square, angle 0"),
    Panel(replace(_BASE, field="square", field_angle=math.pi / 8), 1,
          r"square, angle $\pi/8$"),
    Panel(replace(_BASE, field="triangular"), 1, "triangular, angle 0"),
    Panel(replace(_BASE, field="triangular", field_angle=math.pi / 8, field_disorder=0.3), 1,
          r"triangular, $\pi/8$, $\sigma=0.3$"),
    Panel(replace(_BASE, rho_l2=5.0, obstacle_radius=1.0), 1, r"Poisson, disks $a/d=1$"),
)


def configuration(panel: Panel) -> Configuration:
    """The start of run ``panel.seed`` of ``panel.params``: the rod and the obstacles
    within reach of the view (lengths in ``d``)."""
    p = panel.params
    field, state, _ = draw_start(p, panel.seed)
    window = 0.85 * p.l + 2.0 * p.d + p.obstacle_radius
    pos, _ = field.near_segment(state.x, state.y, state.theta, 0.5 * p.l, window)
    return Configuration(p.l, p.d, state.x, state.y, state.theta, pos, 0.0, p.rho_l2,
                         p.obstacle_radius)


@style.styled
def draw_fields(panels: tuple[Panel, ...] = PANELS, columns: int = 3) -> Figure:
    """One Fig. 1-style panel per field; returns the figure (panel titles name them)."""
    rows = math.ceil(len(panels) / columns)
    fig = style.new_figure((2.4 * columns, 2.25 * rows))
    axes = fig.subplots(rows, columns, squeeze=False)
    for ax, panel in zip(axes.flat, panels, strict=False):
        draw(configuration(panel), ax=ax)
        p = panel.params
        ax.set_title(rf"{panel.title}: $l/d={p.l:g}$, $\rho l^2={p.rho_l2:g}$", fontsize=7)
    for ax in list(axes.flat)[len(panels):]:
        ax.set_visible(False)
    return fig
