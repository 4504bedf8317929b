"""Scripted legibility checks of a drawn figure (display coordinates after a draw).

:func:`problems` lists what a reader would object to: a legend over plotted data or over
an inset, an inset over the main panel's data or reaching its frame (its labels then
run into the panel's spines, ticks or labels), and any two pieces of text (axis labels,
tick labels, panel labels, legends) that overlap. Data are the vertices of every line
except the guides (``gid == "guide"``), sampled along their segments, inside the axes.
"""

from __future__ import annotations

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from matplotlib.transforms import Bbox

#: Overlaps smaller than this many pixels (at 200 dpi) are not counted.
PAD = 0.5


def _all_axes(fig: Figure) -> list[Axes]:
    out = []
    for ax in fig.axes:
        out.append(ax)
        out.extend(ax.child_axes)
    return list(dict.fromkeys(out))


def _overlap(a: Bbox, b: Bbox, pad: float = PAD) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > pad) and (min(a.y1, b.y1) - max(a.y0, b.y0) > pad)


def data_points(ax: Axes, per_segment: int = 8) -> np.ndarray:
    """Display coordinates of the data drawn in ``ax`` (markers and the segments between
    them, ``per_segment`` samples each), limited to the axes' box."""
    pts = []
    for line in ax.get_lines():
        if line.get_gid() == "guide" or not line.get_visible():
            continue
        xy = line.get_xydata()
        xy = xy[np.all(np.isfinite(xy), axis=1)]
        if xy.size == 0:
            continue
        disp = ax.transData.transform(xy)
        if line.get_linestyle() not in ("None", "none", "", " ") and len(disp) > 1:
            t = np.linspace(0, 1, per_segment, endpoint=False)[None, :, None]
            seg = disp[:-1, None, :] + t * (disp[1:, None, :] - disp[:-1, None, :])
            disp = np.vstack([seg.reshape(-1, 2), disp[-1:]])
        pts.append(disp)
    if not pts:
        return np.zeros((0, 2))
    pts = np.vstack(pts)
    box = ax.get_window_extent()
    inside = ((pts[:, 0] >= box.x0) & (pts[:, 0] <= box.x1)
              & (pts[:, 1] >= box.y0) & (pts[:, 1] <= box.y1))
    return pts[inside]


def _inside(points: np.ndarray, box: Bbox) -> int:
    return int(np.sum((points[:, 0] > box.x0) & (points[:, 0] < box.x1)
                      & (points[:, 1] > box.y0) & (points[:, 1] < box.y1)))


def text_boxes(fig: Figure) -> list[tuple[str, Bbox]]:
    """Named extents of every visible text of the figure; a legend counts as one box."""
    renderer = fig.canvas.get_renderer()
    boxes = []
    for i, ax in enumerate(_all_axes(fig)):
        name = f"axes{i}" + ("(inset)" if ax not in fig.axes else "")
        texts = [("xlabel", ax.xaxis.label), ("ylabel", ax.yaxis.label), ("title", ax.title)]
        for axis, which in ((ax.xaxis, "x"), (ax.yaxis, "y")):
            lo, hi = sorted(axis.get_view_interval())
            for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
                if lo * (1 - 1e-9) <= tick.get_loc() <= hi * (1 + 1e-9):
                    texts += [(f"{which}tick {tick.label1.get_text()}", tick.label1),
                              (f"{which}tick2 {tick.label2.get_text()}", tick.label2)]
        texts += [(f"text {t.get_text()!r}", t) for t in ax.texts]
        for kind, artist in texts:
            if artist.get_visible() and artist.get_text().strip():
                boxes.append((f"{name} {kind}", artist.get_window_extent(renderer)))
        legends = [a for a in ax.artists if hasattr(a, "legend_handles")]
        if ax.get_legend() is not None:
            legends.append(ax.get_legend())
        for j, leg in enumerate(dict.fromkeys(legends)):
            boxes.append((f"{name} legend{j}", leg.get_window_extent(renderer)))
    return boxes


def problems(fig: Figure, dpi: float = 200.0) -> list[str]:
    """Everything illegible in ``fig`` drawn at ``dpi`` (that of the saved figures): see
    the module docstring. Empty when legible."""
    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)  # a Figure made without pyplot has no renderer yet
    fig.set_dpi(dpi)
    fig.canvas.draw()
    renderer = fig.canvas.get_renderer()
    found = []
    for i, ax in enumerate(_all_axes(fig)):
        points = data_points(ax)
        insets = [sub.get_tightbbox(renderer) for sub in ax.child_axes]
        legends = [a for a in ax.artists if hasattr(a, "legend_handles")]
        if ax.get_legend() is not None:
            legends.append(ax.get_legend())
        for leg in dict.fromkeys(legends):
            box = leg.get_window_extent(renderer)
            n = _inside(points, box)
            if n:
                found.append(f"axes{i}: a legend covers {n} data point(s)")
            if any(_overlap(box, inset) for inset in insets):
                found.append(f"axes{i}: a legend overlaps an inset")
        panel = ax.get_window_extent(renderer)
        for sub in ax.child_axes:
            tight = sub.get_tightbbox(renderer)
            n = _inside(points, tight)
            if n:
                found.append(f"axes{i}: an inset covers {n} data point(s)")
            if (tight.x0 < panel.x0 + 1 or tight.y0 < panel.y0 + 1
                    or tight.x1 > panel.x1 - 1 or tight.y1 > panel.y1 - 1):
                found.append(f"axes{i}: an inset's labels reach the panel's frame")
    boxes = text_boxes(fig)
    for a in range(len(boxes)):
        for b in range(a + 1, len(boxes)):
            if _overlap(boxes[a][1], boxes[b][1]):
                found.append(f"text overlap: {boxes[a][0]} / {boxes[b][0]}")
    return found
