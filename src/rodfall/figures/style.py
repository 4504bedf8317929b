"""Shared look of the paper's figures: symbols per ``l/d``, colours, labels, guide lines.

Conventions (kept the same in every figure so that a rod length is recognised at a
glance):

- one marker per ``l/d`` (:func:`marker_for_l`), and in Figs. 3, 4, 5(b), 6 one colour
  per ``l/d`` as well (:func:`color_for_l`);
- one colour per ``rho l^2`` in Fig. 2 (:func:`color_for_rho`); Fig. 5(a) follows its
  caption: colours denote ``l/d`` and symbols ``rho l^2`` (:func:`marker_for_rho`: a
  different symbol for every density drawn, open then filled);
- guides are straight lines on log-log axes, ``y = y0 (x / x0)^slope``, drawn by
  :func:`guide` between two abscissae, with their slope written beside them
  (:func:`slope_text`, e.g. ``∝ x^-1/2``); the returned ``Line2D`` holds exactly those
  two points, so the slope can be read back from it (:func:`line_slope`);
- sizes for print and slides: every figure is as wide as one column of the journal
  (:data:`SINGLE_COLUMN`, 3.375 in) or two (:data:`DOUBLE_COLUMN`, 7 in), every text at
  least :data:`MIN_FONT_PT` (8 pt) at that width, the legend of the rod lengths above the
  panels (:func:`l_figure_legend`) where the data fill the panels.

Plotting never computes physics: the numbers come from :mod:`rodfall.analysis`.
"""

from __future__ import annotations

import json
import math
import os
from collections.abc import Callable, Iterable, Sequence
from fractions import Fraction
from pathlib import Path
from typing import TYPE_CHECKING, Any, ParamSpec, TypeVar

import matplotlib as mpl
import numpy as np
from matplotlib.axes import Axes
from matplotlib.figure import Figure, SubFigure
from matplotlib.legend import Legend
from matplotlib.lines import Line2D
from numpy.typing import ArrayLike, NDArray

if TYPE_CHECKING:  # annotations only: older matplotlib may lack these aliases
    from matplotlib.typing import LegendLocType, RcKeyType

_P = ParamSpec("_P")
_R = TypeVar("_R")

__all__ = [
    "DOUBLE_COLUMN",
    "FORMATS",
    "GUIDE_STYLE",
    "LABELS",
    "L_MARKERS",
    "MIN_FONT_PT",
    "RC",
    "SINGLE_COLUMN",
    "color_for_l",
    "color_for_rho",
    "guide",
    "guide_through_data",
    "inset_style",
    "l_figure_legend",
    "l_legend",
    "line_slope",
    "marker_for_l",
    "marker_for_rho",
    "new_figure",
    "positive",
    "rho_legend",
    "rho_marker_legend",
    "rho_symbol",
    "save_figure",
    "slope_text",
    "styled",
]

#: Output formats of :func:`save_figure`.
FORMATS = ("pdf", "png", "svg")

#: Markers of the paper's rod lengths; other lengths take :data:`EXTRA_MARKERS` in turn.
L_MARKERS = {10.0: "o", 30.0: "s", 100.0: "^", 300.0: "D", 1000.0: "v", 3000.0: "p",
             10000.0: "h"}
EXTRA_MARKERS = ("<", ">", "*", "P", "X", "d", "8", "H")
#: Colours of the paper's rod lengths.
L_COLORS = dict(zip(L_MARKERS, ("tab:blue", "tab:orange", "tab:green", "tab:red",
                                "tab:purple", "tab:brown", "tab:pink"), strict=True))
#: Markers for ``rho l^2`` (Fig. 5(a)), by rank of the value among those drawn: open
#: for the first ``len(RHO_MARKERS)`` densities, filled for the next as many.
RHO_MARKERS = ("o", "s", "^", "D", "v", "p", "h", "<", ">", "*", "P", "X", "d")
#: Ranges of the colour scales: ``l/d`` and ``rho l^2`` of the paper's grid.
L_RANGE = (10.0, 10000.0)
RHO_RANGE = (0.05, 500.0)
#: Line styles of the guides, named as the captions name them.
GUIDE_STYLE = {"solid": "-", "dashed": "--", "dotted": ":"}

#: Axis labels in mathtext (units m = d = g = 1 are kept explicit as in the paper).
LABELS = {
    "x": r"$x/d$",
    "y": r"$y/d$",
    "t": r"$t\sqrt{g/d}$",
    "vbar": r"$-\bar v_y/\sqrt{gd}$",
    "speed_d": r"$-\langle\bar v_y\rangle/\sqrt{gd}$",
    "speed_l": r"$-\langle\bar v_y\rangle/\sqrt{gl}$",
    "speed_dense": r"$-\langle\bar v_y\rangle d^{1/3}/(\sqrt{g}\,l^{5/6})$",
    "rho_d2": r"$\rho d^2$",
    "rho_l2": r"$\rho l^2$",
    "rho_d13_l53": r"$\rho d^{1/3} l^{5/3}$",
    "tau_l": r"$\tau_\mathrm{rot}\sqrt{g/l}$",
    "tau_d": r"$\tau_\mathrm{rot}\sqrt{g/d}$",
    "survival": r"$P(-y_\mathrm{trap}>-y)$",
    "fall_scaled": r"$-y\rho^3 l^2 d^3$",
    "fall": r"$-y/d$",
    "trap_scaled": r"$-\langle y_\mathrm{trap}\rangle l^2/d^3$",
    "trap": r"$-\langle y_\mathrm{trap}\rangle/d$",
}

#: Widths of the journal's columns (APS: 8.6 cm and 17.8 cm), in inches: every figure is
#: drawn at one of them, so that its fonts print at their nominal size.
SINGLE_COLUMN = 3.375
DOUBLE_COLUMN = 7.0
#: The smallest font of any text at the printed size, in points.
MIN_FONT_PT = 8.0

#: rcParams of the figures (print-like, every text at least :data:`MIN_FONT_PT`).
RC: dict[RcKeyType, Any] = {
    "font.size": 8,
    "axes.labelsize": 9,
    "axes.titlesize": 9,
    "xtick.labelsize": 8,
    "ytick.labelsize": 8,
    "legend.fontsize": 8,
    "legend.title_fontsize": 8,
    "legend.frameon": False,
    "legend.handlelength": 1.6,
    "legend.handletextpad": 0.4,
    "legend.borderaxespad": 0.3,
    "legend.columnspacing": 1.0,
    "legend.labelspacing": 0.3,
    "xtick.direction": "in",
    "ytick.direction": "in",
    "xtick.top": True,
    "ytick.right": True,
    "lines.markersize": 4.5,
    "lines.linewidth": 1.0,
    "lines.markeredgewidth": 0.9,
    "errorbar.capsize": 1.5,
    "savefig.dpi": 200,
    "savefig.bbox": "tight",
    "savefig.pad_inches": 0.02,  # the saved figure stays within its column
    "mathtext.fontset": "cm",
}

_L_CMAP = "plasma"
_RHO_CMAP = "viridis"


def _key(value: float) -> float:
    return float(f"{float(value):.6g}")


def marker_for_l(l: float) -> str:
    """Marker of rod length ``l`` (in ``d``): fixed for the paper's lengths."""
    key = _key(l)
    if key in L_MARKERS:
        return L_MARKERS[key]
    return EXTRA_MARKERS[int(abs(hash(key))) % len(EXTRA_MARKERS)]


def _log_position(value: float, lo: float, hi: float) -> float:
    if not value > 0:
        return 0.0
    pos = (math.log10(value) - math.log10(lo)) / (math.log10(hi) - math.log10(lo))
    return min(max(pos, 0.0), 1.0)


def color_for_l(l: float) -> str | tuple[float, float, float, float]:
    """Colour of rod length ``l``: fixed, distinct colours for the paper's lengths (in
    order blue, orange, green, red, purple, brown, pink); other lengths take grey-free
    ``plasma`` shades on a log scale over ``l/d`` in [10, 1e4]."""
    key = _key(l)
    if key in L_COLORS:
        return L_COLORS[key]
    return mpl.colormaps[_L_CMAP](0.05 + 0.8 * _log_position(l, *L_RANGE))


def color_for_rho(rho_l2: float, values: Iterable[float] | None = None,
                  ) -> tuple[float, float, float, float]:
    """Colour of ``rho l^2``: ``viridis`` on a log scale over [0.05, 500], or, given the
    ``values`` drawn together, by rank among them (evenly spread, so that a few densities
    are told apart easily)."""
    cmap = mpl.colormaps[_RHO_CMAP]
    if values is None:
        return cmap(0.9 * _log_position(rho_l2, *RHO_RANGE))
    ranks = sorted({_key(v) for v in values})
    pos = ranks.index(_key(rho_l2)) / max(len(ranks) - 1, 1)
    return cmap(0.88 * pos)


def marker_for_rho(rho_l2: float, values: Iterable[float]) -> str:
    """Marker of ``rho l^2`` among the sorted distinct ``values`` drawn (Fig. 5(a))."""
    return rho_symbol(rho_l2, values)[0]


def rho_symbol(rho_l2: float, values: Iterable[float]) -> tuple[str, bool]:
    """Symbol ``(marker, filled)`` of ``rho l^2`` among the sorted distinct ``values``.

    The first ``len(RHO_MARKERS)`` (13) densities take the open markers in turn, the next
    13 the same markers filled, so up to 26 densities drawn together (the paper's grid
    has 25) have a symbol each; beyond, the symbols repeat.
    """
    ranks = sorted({_key(v) for v in values})
    rank = ranks.index(_key(rho_l2)) % (2 * len(RHO_MARKERS))
    return RHO_MARKERS[rank % len(RHO_MARKERS)], rank >= len(RHO_MARKERS)


def positive(*arrays: ArrayLike) -> tuple[NDArray[np.float64], ...]:
    """The arrays as floats, keeping only the entries where all are finite and > 0.

    Log axes cannot show the others; dropping them here keeps matplotlib from warning.
    """
    arrs = [np.asarray(a, dtype=float).reshape(-1) for a in arrays]
    keep = np.ones(arrs[0].shape, dtype=bool)
    for a in arrs:
        keep &= np.isfinite(a) & (a > 0)
    return tuple(a[keep] for a in arrs)


def slope_text(slope: float, var: str = "x") -> str:
    """The label of a guide of ``slope``: mathtext ``∝ x^slope``, the exponent as a
    fraction where it is one of halves, thirds, quarters or sixths (``-1/2``, ``5/3``),
    else ``:g`` (``0.8``)."""
    frac = Fraction(slope).limit_denominator(6)
    if abs(float(frac) - slope) < 1e-9 and frac.denominator != 5:
        exponent = str(frac.numerator) if frac.denominator == 1 else \
            f"{frac.numerator}/{frac.denominator}"
    else:
        exponent = f"{slope:g}"
    return rf"$\propto {var}^{{{exponent}}}$"


def guide(
    ax: Axes,
    slope: float,
    anchor: tuple[float, float],
    x_range: tuple[float, float],
    style: str = "solid",
    color: str = "0.25",
    label: str | None = None,
    text: str | None = "",
    side: str = "below",
    text_at: float = 0.5,
) -> Line2D:
    """Draw the power law ``y = y0 (x / x0)^slope`` through ``anchor = (x0, y0)``, its
    slope written beside it.

    Parameters
    ----------
    ax : Axes
        Log-log axes to draw on.
    slope : float
        Exponent of the guide.
    anchor : (float, float)
        A point the line passes through.
    x_range : (float, float)
        Abscissae of its two ends.
    style : {"solid", "dashed", "dotted"}
        Line style, as the captions name them.
    label : str, optional
        Legend entry of the line (none by default: the text beside it names it).
    text : str or None
        Written beside the line's middle (``gid = "guide label"``): default
        :func:`slope_text` of ``slope``; None writes nothing.
    side : {"below", "above"}
        Side of the line the text goes on: away from the data it is a guide for.
    text_at : float
        Where along the line (0: left end, 1: right end; on log axes) the text goes.

    Returns
    -------
    Line2D
        Two points, the ends; its ``gid`` is ``"guide"`` and :func:`line_slope` reads the
        slope back.
    """
    x0, y0 = anchor
    xs = np.asarray(x_range, dtype=float)
    ys = y0 * (xs / x0) ** slope
    (line,) = ax.plot(xs, ys, GUIDE_STYLE[style], color=color, lw=1.0, label=label,
                      zorder=1)
    line.set_gid("guide")
    if text is not None:
        _guide_text(ax, slope, xs, ys, slope_text(slope) if text == "" else text, side, color,
                    text_at)
    return line


def _guide_text(ax: Axes, slope: float, xs: np.ndarray, ys: np.ndarray, text: str,
                side: str, color: str, at: float) -> None:
    """``text`` at fraction ``at`` along the guide (geometric, as on log axes), offset to
    ``side`` and to the end of the line that stays clear of a horizontal text there."""
    if side not in ("below", "above"):
        raise ValueError(f"side must be 'below' or 'above', not {side!r}")
    mid = (xs[0] * (xs[1] / xs[0]) ** at, ys[0] * (ys[1] / ys[0]) ** at)
    above = side == "above"
    rising = slope > 0
    ha = "center" if slope == 0 else ("right" if rising == above else "left")
    dx = {"center": 0.0, "right": -2.0, "left": 2.0}[ha]
    ax.annotate(text, mid, xytext=(dx, 3.0 if above else -3.0), textcoords="offset points",
                ha=ha, va="bottom" if above else "top", color=color, gid="guide label",
                annotation_clip=False)


def guide_through_data(
    ax: Axes,
    slope: float,
    x: ArrayLike,
    y: ArrayLike,
    x_range: tuple[float, float],
    style: str = "solid",
    factor: float = 0.5,
    label: str | None = None,
    envelope: str = "upper",
    text: str | None = "",
    text_at: float = 0.5,
) -> Line2D | None:
    """A :func:`guide` of ``slope`` over ``x_range``, placed beside the data.

    The anchor is the largest ``y / x^slope`` over the data inside ``x_range`` (the
    upper envelope: the branch that follows the power law, where shorter rods fall
    below it; ``envelope="lower"``: the smallest, for a branch that the others lie
    above), times ``factor`` (below it for ``factor < 1``), so the guide sits next
    to the points it is a guide for, its slope written on the side away from them. The
    ends span the data inside ``x_range``, widened to at least a factor 3 but kept
    inside ``x_range`` where it allows. Returns None (no guide) when no positive data lie
    inside ``x_range``.
    """
    xs, ys = positive(x, y)
    inside = (xs >= x_range[0]) & (xs <= x_range[1])
    if not inside.any():
        return None
    if envelope not in ("upper", "lower"):
        raise ValueError(f"envelope must be 'upper' or 'lower', not {envelope!r}")
    amps = np.log(ys[inside]) - slope * np.log(xs[inside])
    log_amp = float(np.max(amps) if envelope == "upper" else np.min(amps))
    lo, hi = float(xs[inside].min()), float(xs[inside].max())
    width = max(hi / lo, 3.0)
    if width >= x_range[1] / x_range[0]:
        lo, hi = x_range
    else:
        mid = math.sqrt(lo * hi)
        lo, hi = mid / math.sqrt(width), mid * math.sqrt(width)
        shift = max(x_range[0] / lo, 1.0) * min(x_range[1] / hi, 1.0)
        lo, hi = lo * shift, hi * shift
    mid = math.sqrt(lo * hi)
    y_mid = factor * math.exp(log_amp) * mid**slope
    return guide(ax, slope, (mid, y_mid), (lo, hi), style=style, label=label, text=text,
                 side="below" if factor < 1 else "above", text_at=text_at)


def inset_style(ax: Axes, max_xticks: int = 3, max_yticks: int = 3) -> None:
    """No minor-tick labels, tight label pads and at most ``max_xticks``, ``max_yticks``
    labelled decades on a log axis (an inset's axes are crowded; its fonts stay at the
    figures' minimum size), the first x label away from the lower left corner where the
    y labels are. Call it once the data are drawn."""
    from matplotlib.ticker import FixedLocator, NullFormatter

    ax.tick_params(labelsize=MIN_FONT_PT, pad=1.5)
    for axis, most, lims in ((ax.xaxis, max_xticks, ax.get_xlim()),
                             (ax.yaxis, max_yticks, ax.get_ylim())):
        axis.set_minor_formatter(NullFormatter())
        axis.label.set_fontsize(MIN_FONT_PT)
        lo, hi = sorted(lims)
        if axis.get_scale() == "log" and lo > 0:
            decades = list(range(math.ceil(math.log10(lo) - 1e-9),
                                 math.floor(math.log10(hi) + 1e-9) + 1))
            if len(decades) > most:
                step = math.ceil(len(decades) / most)
                # the x axis: of the offsets that keep as many labels, the latest start
                offsets = [k for k in range(step) if axis is ax.xaxis
                           and len(decades[k::step]) == len(decades[::step])] or [0]
                axis.set_major_locator(FixedLocator(
                    [10.0**k for k in decades[max(offsets)::step]]))
    ax.xaxis.labelpad = 1.5
    ax.yaxis.labelpad = 1.0


def line_slope(line: Line2D) -> float:
    """Log-log slope of a straight line through its first and last points."""
    x, y = (np.asarray(a, dtype=float) for a in line.get_data())
    return float(np.log(y[-1] / y[0]) / np.log(x[-1] / x[0]))


def _l_handles(ls: Sequence[float], markers: bool, short: bool) -> list[Line2D]:
    return [Line2D([], [], marker=marker_for_l(l) if markers else "", color=color_for_l(l),
                   ls="-", lw=1.0, mfc="none", label=f"{l:g}" if short else rf"$l/d={l:g}$")
            for l in sorted(ls)]


def l_legend(ax: Axes, ls: Sequence[float], loc: LegendLocType = "best",
             markers: bool = True, **kwargs: Any) -> Legend | None:
    """Legend of rod lengths: one (open) marker and colour per ``l/d`` (``markers=False``:
    colour only, where symbols denote something else); returns it."""
    handles = _l_handles(ls, markers, short=False)
    return ax.legend(handles=handles, loc=loc, **kwargs) if handles else None


def l_figure_legend(fig: Figure | SubFigure, ls: Sequence[float], ncols: int = 4,
                    **kwargs: Any) -> Legend | None:
    """Legend of rod lengths above the figure's panels (``l/d`` as its title, the values
    in ``ncols`` columns), outside every panel so it covers no data; returns it."""
    handles = _l_handles(ls, True, short=True)
    if not handles:
        return None
    kwargs.setdefault("title", r"$l/d$")
    return fig.legend(handles=handles, loc="outside upper center",
                      ncols=min(ncols, len(handles)), **kwargs)


def rho_marker_legend(ax: Axes, rhos: Sequence[float], loc: LegendLocType = "best",
                      **kwargs: Any) -> None:
    """Legend of densities by symbol (Fig. 5(a)): black markers per ``rho l^2``, open or
    filled as :func:`rho_symbol` gives them."""
    handles = []
    for r in sorted(rhos):
        marker, filled = rho_symbol(r, rhos)
        handles.append(Line2D([], [], marker=marker, color="k", ls="none",
                              mfc="k" if filled else "none", label=f"{r:.3g}"))
    if handles:
        kwargs.setdefault("title", r"$\rho l^2$")
        ax.legend(handles=handles, loc=loc, **kwargs)


def rho_legend(ax: Axes, rhos: Sequence[float], loc: LegendLocType = "best",
               palette: Sequence[float] | None = None, **kwargs: Any) -> None:
    """Legend of densities: one colour per ``rho l^2``, ranked among ``palette``
    (default ``rhos``) as in :func:`color_for_rho`."""
    palette = rhos if palette is None else palette
    handles = [Line2D([], [], color=color_for_rho(r, palette), label=rf"$\rho l^2={r:g}$")
               for r in sorted(rhos)]
    if handles:
        ax.legend(handles=handles, loc=loc, **kwargs)


def styled(fn: Callable[_P, _R]) -> Callable[_P, _R]:
    """Run a drawing function under :data:`RC` (fonts, ticks) without touching global state."""
    import functools

    @functools.wraps(fn)
    def wrapper(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with mpl.rc_context(RC):
            return fn(*args, **kwargs)

    return wrapper


def new_figure(figsize: tuple[float, float]) -> Figure:
    """A figure not registered with pyplot (no display, no global state), styled by RC."""
    with mpl.rc_context(RC):
        return Figure(figsize=figsize, layout="constrained")


def figure_metadata(fmt: str, provenance: dict[str, Any] | None) -> dict[str, str]:
    """File metadata carrying ``provenance`` (:meth:`rodfall.sweep.Campaign.provenance`).

    PNG: text chunks ``Source`` (campaign name and spec hash) and ``rodfall`` (the JSON).
    PDF: ``Subject`` = the source, ``Keywords`` = ``rodfall `` + the JSON (the PDF info
    dictionary has no free keys). SVG: ``Source`` and ``Description`` (the JSON).
    """
    if not provenance:
        return {}
    source = str(provenance.get("source", ""))
    blob = json.dumps(provenance, sort_keys=True)
    if fmt == "png":
        return {"Source": source, "rodfall": blob}
    if fmt == "pdf":
        return {"Subject": source, "Keywords": f"rodfall {blob}"}
    return {"Source": source, "Description": blob}


def save_figure(fig: Figure, path: str | os.PathLike[str], dpi: float | None = None,
                provenance: dict[str, Any] | None = None,
                notes: Sequence[str] = ()) -> Path:
    """Write ``fig`` to ``path``; the format follows the suffix (pdf, png, svg).

    ``dpi`` sets the resolution of a PNG (default ``RC["savefig.dpi"]``, 200);
    ``provenance`` goes into the file's metadata (:func:`figure_metadata`), with the
    figure's ``notes`` (what it was drawn without, e.g. the conditions a campaign still
    running lacks) under ``"notes"`` when there are any."""
    if notes:
        provenance = {**(provenance or {}), "notes": list(notes)}
    path = Path(path)
    fmt = path.suffix.lower().lstrip(".")
    if fmt not in FORMATS:
        raise ValueError(f"unsupported figure format {path.suffix!r}; use one of "
                         f"{', '.join('.' + f for f in FORMATS)}")
    path.parent.mkdir(parents=True, exist_ok=True)
    with mpl.rc_context(RC):
        fig.savefig(path, format=fmt, dpi=RC["savefig.dpi"] if dpi is None else dpi,
                    metadata=figure_metadata(fmt, provenance) or None)
    return path


def errorbar_series(ax: Axes, l: float, x: np.ndarray, y: np.ndarray, e: np.ndarray,
                    gid: str, label: bool) -> None:
    """One ``l/d`` series with error bars on log axes (the lower bar kept above zero).

    The data line gets ``gid = "<gid> l=<l>"`` so tests can find it; NaN errors draw none.
    ``label``: a main panel's series (named in a legend; lines 1 pt, markers 4.5 pt, as
    read on a slide), else an inset's (thinner, smaller).
    """
    e = np.where(np.isfinite(e), e, 0.0)
    bars = ax.errorbar(x, y, yerr=[np.minimum(e, 0.95 * y), e], marker=marker_for_l(l),
                       color=color_for_l(l), ls="-", lw=1.0 if label else 0.7, mfc="none",
                       elinewidth=0.8 if label else 0.6, ms=4.5 if label else 2.8,
                       mew=0.9 if label else 0.7, label=rf"$l/d={l:g}$" if label else None)
    bars.lines[0].set_gid(f"{gid} l={float(l):g}")


def loglog_series(ax: Axes, series: Iterable[tuple[float, np.ndarray, np.ndarray, np.ndarray]],
                  gid: str, label: bool) -> tuple[np.ndarray, np.ndarray]:
    """Draw ``(l, x, y, err)`` series with :func:`errorbar_series` on log-log axes.

    Returns all plotted ``x`` and ``y`` concatenated (empty arrays when there is none).
    """
    xs, ys = [], []
    for l, x, y, e in series:
        errorbar_series(ax, l, x, y, e, gid, label)
        xs.append(x)
        ys.append(y)
    ax.set_xscale("log")
    ax.set_yscale("log")
    if not xs:
        return np.zeros(0), np.zeros(0)
    return np.concatenate(xs), np.concatenate(ys)
