"""Animation of one run: the rod and the obstacles around it, moving, with the time shown.

Obstacles are not stored in a run file; they are regenerated from the run's parameters
and seed (:func:`rodfall.figures.fig1_model.obstacles_of`) and, in each frame, those near
the rod are picked with :meth:`rodfall.ObstacleField.near_segment`. The view follows the
rod (a square of side about ``1.4 (l + d)``) and a grey trail shows the path of its
centre. Obstacles of radius ``a > 0`` (``Params.obstacle_radius``) are drawn as disks of
that radius, to scale; point obstacles as dots. MP4 needs ffmpeg; without it the
animation is written as a GIF (Pillow) next to the requested name, and the returned note
says so.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import matplotlib as mpl
import numpy as np
from matplotlib import animation
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.collections import Collection, EllipseCollection
from matplotlib.figure import Figure
from matplotlib.patches import Polygon

from ..obstacles import ObstacleField
from . import style
from .fig1_model import capsule, obstacles_of

__all__ = ["FORMATS", "animate", "frame_indices", "resolve_output", "scene"]

#: Suffixes accepted for the output.
FORMATS = (".mp4", ".gif")


def frame_indices(t: np.ndarray, max_frames: int, t_max: float | None = None) -> np.ndarray:
    """Sample indices of at most ``max_frames`` frames evenly spaced in time up to ``t_max``
    (default the end of the run); always includes the first and the last sample shown."""
    t = np.asarray(t, dtype=float)
    last = t.size - 1 if t_max is None else int(np.searchsorted(t, t_max, side="right")) - 1
    last = max(last, 0)
    n = max(1, min(int(max_frames), last + 1))
    times = np.linspace(t[0], t[last], n)
    return np.unique(np.clip(np.searchsorted(t, times), 0, last))


def resolve_output(out: str | Path) -> tuple[Path, str, str]:
    """``(path, writer, note)``: MP4 with ffmpeg when available, else a GIF with Pillow.

    Raises ValueError for a suffix other than ``.mp4`` or ``.gif``.
    """
    path = Path(out)
    suffix = path.suffix.lower()
    if suffix not in FORMATS:
        raise ValueError(f"unsupported animation format {path.suffix!r}; use .mp4 or .gif")
    if suffix == ".gif":
        return path, "pillow", ""
    if animation.writers.is_available("ffmpeg"):
        return path, "ffmpeg", ""
    gif = path.with_suffix(".gif")
    return gif, "pillow", f"ffmpeg is not installed on this machine: wrote a GIF, {gif}"


def animate(trajectory: Any, out: str | Path, fps: int = 25, max_frames: int = 300,
            t_max: float | None = None, dpi: int = 100) -> tuple[Path, str]:
    """Write an animation of ``trajectory`` (a :class:`~rodfall.Trajectory` with its seed).

    Parameters
    ----------
    trajectory : Trajectory
        A run (e.g. ``Trajectory.load(RUN.h5)``); its stored samples are the frames.
    out : path
        ``.mp4`` (needs ffmpeg, else a ``.gif`` is written instead) or ``.gif``.
    fps, max_frames : int
        Frame rate and the most frames (evenly spaced in time).
    t_max : float, optional
        Last time shown (default: the end of the run).

    Returns
    -------
    (path, note)
        The file written and a note (empty, or why the format changed).
    """
    path, writer_name, note = resolve_output(out)
    frames = frame_indices(np.asarray(trajectory.t, dtype=float), max_frames, t_max)
    fig, update = scene(trajectory)
    path.parent.mkdir(parents=True, exist_ok=True)
    writer = (animation.PillowWriter(fps=fps) if writer_name == "pillow"
              else animation.FFMpegWriter(fps=fps))
    with writer.saving(fig, str(path), dpi):  # one draw per frame
        for i in frames:
            update(int(i))
            writer.grab_frame()
    return path, note


def scene(trajectory: Any) -> tuple[Figure, Callable[[int], None]]:
    """The animation's figure and ``update(i)``, which draws sample ``i`` into it.

    The obstacles are the artist of ``gid = "obstacles"``: an
    :class:`~matplotlib.collections.EllipseCollection` of disks of diameter ``2a`` in data
    units when ``a = obstacle_radius > 0``, else a scatter of dots.
    """
    p = trajectory.params
    field = ObstacleField(obstacles_of(trajectory), p.box)
    t = np.asarray(trajectory.t, dtype=float)
    x, y, theta = (np.asarray(a, dtype=float) for a in (trajectory.x, trajectory.y,
                                                         trajectory.theta))
    a = p.obstacle_radius
    half = 0.7 * (p.l + p.d)
    radius = math.sqrt(2.0) * half + p.d + a

    with mpl.rc_context(style.RC):
        fig = Figure(figsize=(4.0, 4.2))  # fixed margins: no layout solve per frame
        FigureCanvasAgg(fig)
        fig.subplots_adjust(left=0.2, right=0.96, bottom=0.12, top=0.92)
        ax = fig.subplots()
        ax.set_aspect("equal")
        ax.set_xlabel(style.LABELS["x"])
        ax.set_ylabel(style.LABELS["y"])
        (trail,) = ax.plot([], [], color="0.6", lw=0.8, zorder=1)
        dots: Collection
        if a > 0:
            dots = EllipseCollection(np.zeros(0), np.zeros(0), np.zeros(0), units="xy",
                                     offsets=np.zeros((0, 2)), offset_transform=ax.transData,
                                     fc="k", ec="none", zorder=3)
            ax.add_collection(dots)
        else:
            dots = ax.scatter(np.zeros(0), np.zeros(0), s=8, color="k", zorder=3)
        dots.set_gid("obstacles")
        rod = Polygon(capsule(x[0], y[0], theta[0], p.l, p.d), closed=True, fc="tab:orange",
                      ec="k", lw=0.8, zorder=2)
        ax.add_patch(rod)
        # the centre line keeps a long, thin rod visible when d is below a pixel
        (axis_line,) = ax.plot([], [], color="tab:orange", lw=2.0, solid_capstyle="round",
                               zorder=2.5)
        label = ax.text(0.03, 0.96, "", transform=ax.transAxes, va="top", fontsize=8,
                        bbox=dict(fc="white", ec="none", alpha=0.8))
        ax.set_title(rf"$l/d={p.l:g}$, $\rho l^2={p.rho_l2:g}$"
                     + (rf", $\mu={p.mu:g}$" if p.mu else "")
                     + (rf", $a/d={a:g}$" if a else "")
                     + (f", {p.field}" if p.field != "poisson" else "")
                     + f", seed {trajectory.seed}", fontsize=8)

    def update(i: int) -> None:
        near, _ = field.near_segment(x[i], y[i], theta[i], 0.5 * p.l, radius)
        dots.set_offsets(near if len(near) else np.zeros((0, 2)))
        if isinstance(dots, EllipseCollection):
            n = len(near)
            dots.set_widths(np.full(n, 2.0 * a))
            dots.set_heights(np.full(n, 2.0 * a))
            dots.set_angles(np.zeros(n))
        rod.set_xy(capsule(x[i], y[i], theta[i], p.l, p.d))
        ux, uy = 0.5 * p.l * math.cos(theta[i]), 0.5 * p.l * math.sin(theta[i])
        axis_line.set_data([x[i] - ux, x[i] + ux], [y[i] - uy, y[i] + uy])
        trail.set_data(x[: i + 1], y[: i + 1])
        ax.set_xlim(x[i] - half, x[i] + half)
        ax.set_ylim(y[i] - half, y[i] + half)
        status = ""
        if trajectory.trapped and t[i] >= float(trajectory.t_trap) - 0.5 * trajectory.sample_dt:
            status = "  trapped"
        label.set_text(rf"$t\sqrt{{g/d}}={t[i]:.1f}$" + status)

    return fig, update
