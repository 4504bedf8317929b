"""Scripted legibility checks of a drawn figure (display coordinates after a draw).

:func:`talk_problems` lists what a reader (or an audience) would object to, each check
also a function of its own that a figure's tests can call:

- :func:`small_fonts`: a text smaller than 8 pt where the figure is printed at the
  journal's column width (:func:`printed_scale`);
- :func:`covered_data`: a legend, an inset or (``texts=True``) a text written on the
  axes (a guide's label, a panel label) over plotted data, a legend over an inset;
- :func:`insets_at_frame`: an inset whose labels reach its panel's frame (its inward
  ticks, spines or labels);
- :func:`texts_on_other_axes`: a text lying on the area of an axes it does not belong
  to (an inset's label on the main axis, a legend on the next panel);
- :func:`text_overlaps`: two pieces of text that overlap;
- :func:`unlabelled_guides`: a guide line (``gid == "guide"``) with no text next to it
  that states its slope (``∝ x^-1/2``).

:func:`problems` is the layout part alone (legends and insets over data, insets at the
frame, overlapping texts): what the figures' tests asserted before the print and slide
checks; a new figure's tests should assert :func:`talk_problems`.

Data are the vertices of every line except the guides, sampled along their segments,
inside the axes. Two checks for particular figures: :func:`duplicate_symbols` (series
told apart only by something other than marker and colour) and :func:`thin_series`
(lines or markers too thin to read on a slide).
"""

from __future__ import annotations

import re
from fractions import Fraction

import numpy as np
from matplotlib.axes import Axes
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.colors import to_rgba
from matplotlib.figure import Figure
from matplotlib.legend import Legend
from matplotlib.text import Text
from matplotlib.transforms import Bbox

from rodfall.figures import style

#: Overlaps smaller than this many pixels (at 200 dpi) are not counted.
PAD = 0.5
#: Dots per inch the checks draw at (that of the saved figures).
DPI = 200.0
#: Largest gap between a guide and the text that states its slope, in points.
GUIDE_LABEL_GAP_PT = 8.0


def _all_axes(fig: Figure) -> list[Axes]:
    out = []
    for ax in fig.axes:
        out.append(ax)
        out.extend(ax.child_axes)
    return list(dict.fromkeys(out))


def _name(fig: Figure, ax: Axes | None) -> str:
    if ax is None:
        return "figure"
    i = _all_axes(fig).index(ax)
    return f"axes{i}" + ("(inset)" if ax not in fig.axes else "")


def _overlap(a: Bbox, b: Bbox, pad: float = PAD) -> bool:
    return (min(a.x1, b.x1) - max(a.x0, b.x0) > pad) and (min(a.y1, b.y1) - max(a.y0, b.y0) > pad)


def draw(fig: Figure, dpi: float = DPI) -> None:
    """Draw ``fig`` at ``dpi`` so that extents are those of the saved figure."""
    if not hasattr(fig.canvas, "get_renderer"):
        FigureCanvasAgg(fig)  # a Figure made without pyplot has no renderer yet
    fig.set_dpi(dpi)
    fig.canvas.draw()


def _pt(fig: Figure) -> float:
    """Pixels per point at the figure's dpi."""
    return fig.dpi / 72.0


def _sampled(disp: np.ndarray, per_segment: int) -> np.ndarray:
    t = np.linspace(0, 1, per_segment, endpoint=False)[None, :, None]
    seg = disp[:-1, None, :] + t * (disp[1:, None, :] - disp[:-1, None, :])
    return np.vstack([seg.reshape(-1, 2), disp[-1:]])


def data_points(ax: Axes, per_segment: int = 8) -> np.ndarray:
    """Display coordinates of the data drawn in ``ax`` (markers and the segments between
    them, ``per_segment`` samples each; the outlines of unfilled patches, i.e. step
    histograms), limited to the axes' box."""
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
            disp = _sampled(disp, per_segment)
        pts.append(disp)
    for patch in ax.patches:
        if patch.get_visible() and not patch.get_fill():
            disp = patch.get_transform().transform(patch.get_path().vertices)
            disp = disp[np.all(np.isfinite(disp), axis=1)]
            if len(disp) > 1:
                pts.append(_sampled(disp, per_segment))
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


def legends(fig: Figure) -> list[tuple[Axes | None, Legend]]:
    """Every legend with the axes it belongs to (None: the figure's own)."""
    out: list[tuple[Axes | None, Legend]] = []
    for ax in _all_axes(fig):
        found = [a for a in ax.artists if isinstance(a, Legend)]
        if ax.get_legend() is not None:
            found.append(ax.get_legend())
        out += [(ax, leg) for leg in dict.fromkeys(found)]
    out += [(None, leg) for leg in fig.legends]
    return out


def _shown(artist: Text) -> bool:
    return bool(artist.get_visible() and artist.get_text().strip())


def axes_texts(ax: Axes) -> list[tuple[str, Text]]:
    """The visible texts of one axes, legends aside: axis labels, titles, the tick labels
    inside the view, texts and annotations."""
    texts = [("xlabel", ax.xaxis.label), ("ylabel", ax.yaxis.label)]
    texts += [(f"title {k}", t) for k, t in (("center", ax.title),
                                              ("left", getattr(ax, "_left_title", None)),
                                              ("right", getattr(ax, "_right_title", None)))
              if t is not None]
    for axis, which in ((ax.xaxis, "x"), (ax.yaxis, "y")):
        lo, hi = sorted(axis.get_view_interval())
        for tick in [*axis.get_major_ticks(), *axis.get_minor_ticks()]:
            if lo * (1 - 1e-9) <= tick.get_loc() <= hi * (1 + 1e-9):
                for j, label in enumerate((tick.label1, tick.label2)):
                    if label.get_visible():
                        texts.append((f"{which}tick{'' if j == 0 else '2'} "
                                      f"{label.get_text()}", label))
    texts += [(f"text {t.get_text()!r}", t) for t in ax.texts]
    return [(k, t) for k, t in texts if _shown(t)]


def text_artists(fig: Figure) -> list[tuple[str, Axes | None, Text]]:
    """Every visible text of the figure with its name and the axes it belongs to (None:
    the figure's), legends' entries and titles included."""
    out: list[tuple[str, Axes | None, Text]] = []
    for ax in _all_axes(fig):
        out += [(f"{_name(fig, ax)} {k}", ax, t) for k, t in axes_texts(ax)]
    for j, (ax, leg) in enumerate(legends(fig)):
        for t in [leg.get_title(), *leg.get_texts()]:
            if _shown(t):
                out.append((f"{_name(fig, ax)} legend{j} {t.get_text()!r}", ax, t))
    texts = list(fig.texts)
    if getattr(fig, "_suptitle", None) is not None:
        texts.append(fig._suptitle)
    out += [(f"figure text {t.get_text()!r}", None, t) for t in texts if _shown(t)]
    return out


def text_boxes(fig: Figure) -> list[tuple[str, Bbox]]:
    """Named extents of every visible text of the figure; a legend counts as one box."""
    renderer = fig.canvas.get_renderer()
    boxes = [(f"{_name(fig, ax)} {k}", t.get_window_extent(renderer))
             for ax in _all_axes(fig) for k, t in axes_texts(ax)]
    boxes += [(f"figure text {t.get_text()!r}", t.get_window_extent(renderer))
              for t in fig.texts if _shown(t)]
    boxes += [(f"{_name(fig, ax)} legend{j}", leg.get_window_extent(renderer))
              for j, (ax, leg) in enumerate(legends(fig))]
    return boxes


def saved_width(fig: Figure) -> float:
    """Width of the saved figure in inches (``bbox_inches="tight"`` and its padding, as
    :func:`rodfall.figures.save_figure` writes it)."""
    tight = fig.get_tightbbox(fig.canvas.get_renderer())
    return float(tight.width) + 2 * float(style.RC.get("savefig.pad_inches", 0.1))


def column_width(fig: Figure) -> float:
    """The journal column the figure is drawn for: single where its width fits one."""
    return (style.SINGLE_COLUMN if fig.get_figwidth() <= style.SINGLE_COLUMN * (1 + 1e-6)
            else style.DOUBLE_COLUMN)


def printed_scale(fig: Figure) -> float:
    """How much the saved figure shrinks when printed at its column width (1: not)."""
    return min(1.0, column_width(fig) / saved_width(fig))


def small_fonts(fig: Figure, min_pt: float = style.MIN_FONT_PT) -> list[str]:
    """Texts under ``min_pt`` points at the printed size; also a figure wider than two
    columns (printed shrunk)."""
    scale = printed_scale(fig)
    found = []
    if fig.get_figwidth() > style.DOUBLE_COLUMN * (1 + 1e-6):
        found.append(f"figure {fig.get_figwidth():.2f} in wide, more than two columns "
                     f"({style.DOUBLE_COLUMN} in)")
    for name, _, t in text_artists(fig):
        size = float(t.get_fontsize()) * scale
        if size < min_pt - 1e-6:
            found.append(f"small font: {name} at {size:.2f} pt (printed x{scale:.2f})")
    return found


def covered_data(fig: Figure, texts: bool = True) -> list[str]:
    """Legends and insets over the data (of any axes), legends over an inset; with
    ``texts``, also the texts written on the axes over the data."""
    renderer = fig.canvas.get_renderer()
    found = []
    all_axes = _all_axes(fig)
    points = {ax: data_points(ax) for ax in all_axes}
    for ax_of, leg in legends(fig):
        box = leg.get_window_extent(renderer)
        for ax in all_axes:
            n = _inside(points[ax], box)
            if n:
                found.append(f"{_name(fig, ax_of)}: a legend covers {n} data point(s) of "
                             f"{_name(fig, ax)}")
        if ax_of is not None and any(_overlap(box, sub.get_tightbbox(renderer))
                                     for sub in ax_of.child_axes):
            found.append(f"{_name(fig, ax_of)}: a legend overlaps an inset")
    for ax in all_axes:
        for sub in ax.child_axes:
            n = _inside(points[ax], sub.get_tightbbox(renderer))
            if n:
                found.append(f"{_name(fig, ax)}: an inset covers {n} data point(s)")
        for t in ax.texts if texts else []:
            if not _shown(t):
                continue
            box = t.get_window_extent(renderer)
            for other in all_axes:
                n = _inside(points[other], box)
                if n:
                    found.append(f"{_name(fig, ax)}: text {t.get_text()!r} covers {n} data "
                                 f"point(s) of {_name(fig, other)}")
    return found


def _frame_margin(fig: Figure, ax: Axes) -> float:
    """Pixels next to the frame of ``ax`` that its inward ticks take, plus 1 pt."""
    ticks = [t.tick1line.get_markersize() for axis in (ax.xaxis, ax.yaxis)
             for t in axis.get_major_ticks()[:1]]
    return (max(ticks, default=0.0) + 1.0) * _pt(fig)


def insets_at_frame(fig: Figure) -> list[str]:
    """Insets whose labels come within the parent's inward ticks of its frame."""
    renderer = fig.canvas.get_renderer()
    found = []
    for ax in _all_axes(fig):
        panel = ax.get_window_extent(renderer)
        m = _frame_margin(fig, ax)
        for sub in ax.child_axes:
            tight = sub.get_tightbbox(renderer)
            if (tight.x0 < panel.x0 + m or tight.y0 < panel.y0 + m
                    or tight.x1 > panel.x1 - m or tight.y1 > panel.y1 - m):
                found.append(f"{_name(fig, ax)}: an inset's labels reach the panel's frame")
    return found


def texts_on_other_axes(fig: Figure) -> list[str]:
    """Texts (legends included) on the area of axes they do not belong to: an inset's
    text must stay clear of its parent's frame and ticks, any other text off every other
    axes' area (a text of the main axes off its insets too)."""
    renderer = fig.canvas.get_renderer()
    found = []
    boxes: list[tuple[str, Axes | None, Bbox]] = [
        (f"{_name(fig, ax)} {k}", ax, t.get_window_extent(renderer))
        for ax in _all_axes(fig) for k, t in axes_texts(ax)]
    boxes += [(f"{_name(fig, ax)} legend{j}", ax, leg.get_window_extent(renderer))
              for j, (ax, leg) in enumerate(legends(fig))]
    for name, owner, box in boxes:
        for other in _all_axes(fig):
            if other is owner:
                continue
            area = other.get_window_extent(renderer)
            if owner is not None and owner in other.child_axes:
                m = _frame_margin(fig, other)
                inner = Bbox.from_extents(area.x0 + m, area.y0 + m, area.x1 - m, area.y1 - m)
                if not (inner.x0 <= box.x0 and box.x1 <= inner.x1
                        and inner.y0 <= box.y0 and box.y1 <= inner.y1):
                    found.append(f"{name} reaches the frame of {_name(fig, other)}")
            elif _overlap(box, area):
                found.append(f"{name} lies on the area of {_name(fig, other)}")
    return found


def text_overlaps(fig: Figure) -> list[str]:
    """Pairs of texts (a legend as one box) that overlap."""
    boxes = text_boxes(fig)
    return [f"text overlap: {boxes[a][0]} / {boxes[b][0]}"
            for a in range(len(boxes)) for b in range(a + 1, len(boxes))
            if _overlap(boxes[a][1], boxes[b][1])]


_EXPONENT = re.compile(r"\^\{?\s*([-+−]?\d+(?:\.\d+)?(?:/\d+)?)\s*\}?")


def stated_slope(text: str) -> float | None:
    """The exponent a guide's label states, the last one in it (``$\\propto x^{-1/2}$``
    -> -0.5, ``$\\propto (\\rho l^2)^{0.8}$`` -> 0.8), else None."""
    found = _EXPONENT.findall(text)
    if not found:
        return None
    return float(Fraction(found[-1].replace("−", "-")))


def _distance(box: Bbox, points: np.ndarray) -> float:
    dx = np.maximum(np.maximum(box.x0 - points[:, 0], points[:, 0] - box.x1), 0.0)
    dy = np.maximum(np.maximum(box.y0 - points[:, 1], points[:, 1] - box.y1), 0.0)
    return float(np.min(np.hypot(dx, dy)))


def unlabelled_guides(fig: Figure, gap_pt: float = GUIDE_LABEL_GAP_PT) -> list[str]:
    """Guides with no text of their axes within ``gap_pt`` that states their slope, the
    nearest guide to that text being this one; and such a text outside its axes."""
    renderer = fig.canvas.get_renderer()
    found = []
    for ax in _all_axes(fig):
        guides = [ln for ln in ax.get_lines() if ln.get_gid() == "guide"]
        tracks = {}
        for line in guides:
            xy = line.get_xydata()
            disp = ax.transData.transform(xy)
            t = np.linspace(0.0, 1.0, 64)[:, None]
            tracks[line] = disp[0] + t * (disp[-1] - disp[0])
        area = ax.get_window_extent(renderer)
        for line in guides:
            slope = style.line_slope(line)
            ok = False
            for t in ax.texts:
                said = stated_slope(t.get_text()) if _shown(t) else None
                if said is None or abs(said - slope) > 1e-9:
                    continue
                box = t.get_window_extent(renderer)
                gaps = {g: _distance(box, tracks[g]) for g in guides}
                if gaps[line] <= gap_pt * _pt(fig) and min(gaps, key=gaps.get) is line:
                    ok = True
                    if not (area.x0 <= box.x0 and box.x1 <= area.x1
                            and area.y0 <= box.y0 and box.y1 <= area.y1):
                        found.append(f"{_name(fig, ax)}: the label of the guide of slope "
                                     f"{slope:g} leaves the axes")
            if not ok:
                found.append(f"{_name(fig, ax)}: the guide of slope {slope:g} has no label "
                             f"stating its slope within {gap_pt:g} pt")
    return found


def problems(fig: Figure, dpi: float = DPI) -> list[str]:
    """The layout problems of ``fig`` drawn at ``dpi`` (that of the saved figures):
    legends or insets over data, insets at the frame, overlapping texts. Empty when
    none."""
    draw(fig, dpi)
    return covered_data(fig, texts=False) + insets_at_frame(fig) + text_overlaps(fig)


def talk_problems(fig: Figure, dpi: float = DPI) -> list[str]:
    """Everything illegible in ``fig`` drawn at ``dpi``, in print or on a slide: the
    layout (:func:`problems`), fonts under 8 pt at the column width, texts over data or
    on other axes, guides without their slope. Empty when legible."""
    draw(fig, dpi)
    return (small_fonts(fig) + covered_data(fig) + insets_at_frame(fig)
            + texts_on_other_axes(fig) + text_overlaps(fig) + unlabelled_guides(fig))


def symbols(ax: Axes, gid_prefix: str) -> dict[str, tuple[str, bool, tuple[float, ...]]]:
    """``gid -> (marker, filled, colour)`` of the lines of ``ax`` whose gid starts with
    ``gid_prefix``; filled: the marker's face has a colour."""
    out = {}
    for line in ax.get_lines():
        gid = str(line.get_gid())
        if gid.startswith(gid_prefix):
            face = line.get_markerfacecolor()
            filled = not (isinstance(face, str) and face.lower() == "none") \
                and to_rgba(face)[3] > 0
            out[gid] = (str(line.get_marker()), bool(filled),
                        tuple(round(c, 6) for c in to_rgba(line.get_color())))
    return out


def duplicate_symbols(ax: Axes, gid_prefix: str) -> list[str]:
    """Series (lines whose gid starts with ``gid_prefix``) sharing marker, fill and
    colour: a reader cannot tell them apart."""
    by_symbol: dict[tuple[str, bool, tuple[float, ...]], list[str]] = {}
    for gid, sym in symbols(ax, gid_prefix).items():
        by_symbol.setdefault(sym, []).append(gid)
    return [f"{' and '.join(gids)} share marker {sym[0]!r} "
            f"({'filled' if sym[1] else 'open'}) and colour"
            for sym, gids in by_symbol.items() if len(gids) > 1]


def thin_series(fig: Figure, gid_prefix: str, min_lw_pt: float = 1.0,
                min_ms_pt: float = 4.0) -> list[str]:
    """Data lines (gid starting with ``gid_prefix``) of the main axes thinner than
    ``min_lw_pt`` or with markers smaller than ``min_ms_pt`` at the printed size."""
    scale = printed_scale(fig)
    found = []
    for ax in fig.axes:
        for line in ax.get_lines():
            if not str(line.get_gid()).startswith(gid_prefix):
                continue
            lw, ms = line.get_linewidth() * scale, line.get_markersize() * scale
            if line.get_linestyle() not in ("None", "none", "", " ") and lw < min_lw_pt:
                found.append(f"{line.get_gid()}: line {lw:.2f} pt")
            if line.get_marker() not in ("None", "none", "", " ", None) and ms < min_ms_pt:
                found.append(f"{line.get_gid()}: marker {ms:.2f} pt")
    return found
