"""Shared styling: guide lines, symbols and colours."""

from __future__ import annotations

import numpy as np
import pytest
from figure_helpers import xy
from legibility import draw

from rodfall.figures import style


@pytest.fixture
def ax():
    fig = style.new_figure((3, 3))
    ax = fig.subplots()
    ax.set_xscale("log")
    ax.set_yscale("log")
    return ax


@pytest.mark.parametrize("slope", [-3.0, -0.5, 0.5, 1.0])
def test_guide_has_the_stated_slope_and_passes_through_its_anchor(ax, slope):
    line = style.guide(ax, slope, anchor=(2.0, 5.0), x_range=(0.1, 40.0), style="dashed")
    assert style.line_slope(line) == pytest.approx(slope, rel=1e-12)
    x, y = xy(line)
    assert x.tolist() == [0.1, 40.0]
    assert y[0] * (2.0 / 0.1) ** slope == pytest.approx(5.0)
    assert line.get_linestyle() == "--"
    assert line.get_gid() == "guide"


def test_guide_through_data_sits_beside_the_data_inside_its_range(ax):
    x = np.geomspace(0.01, 100, 30)
    y = 3.0 * x**-0.5
    line = style.guide_through_data(ax, -0.5, x, y, (0.05, 1.0), factor=0.5)
    gx, gy = xy(line)
    assert 0.05 <= gx[0] < gx[1] <= 1.0
    np.testing.assert_allclose(gy, 1.5 * gx**-0.5)
    assert style.guide_through_data(ax, 1.0, x, y, (1e3, 1e4)) is None


def test_guide_through_sparse_data_is_widened_but_kept_in_its_range(ax):
    line = style.guide_through_data(ax, 1.0, [1.0, 50.0], [2.0, 3.0], (0.05, 1.0))
    gx, _ = xy(line)
    assert gx[0] >= 0.05
    assert gx[1] <= 1.0 * (1 + 1e-12)
    assert gx[1] / gx[0] == pytest.approx(3.0)


def test_markers_and_colours_are_fixed_per_rod_length():
    assert [style.marker_for_l(l) for l in (10, 30.0, 1e4)] == ["o", "s", "h"]
    assert len({style.marker_for_l(l) for l in style.L_MARKERS}) == len(style.L_MARKERS)
    assert style.color_for_l(300) == style.color_for_l(300.0000001)
    # a length outside the paper's gets a marker no paper length uses
    assert style.marker_for_l(42.0) in style.EXTRA_MARKERS
    assert style.marker_for_l(42.0) not in style.L_MARKERS.values()


def test_density_colours_by_rank_are_distinct():
    rhos = (0.1, 0.7, 5, 30)
    colours = {style.color_for_rho(r, rhos) for r in rhos}
    assert len(colours) == 4
    assert style.marker_for_rho(5, rhos) == "^"


def test_positive_keeps_what_a_log_axis_can_show():
    x, y = style.positive([1, 2, 3, np.nan, 5], [1, -1, 0, 2, 4])
    assert x.tolist() == [1, 5]
    assert y.tolist() == [1, 4]


def test_save_figure_refuses_an_unknown_format(tmp_path):
    fig = style.new_figure((2, 2))
    with pytest.raises(ValueError, match=r"pdf, \.png, \.svg"):
        style.save_figure(fig, tmp_path / "a.jpg")


def test_density_symbols_are_distinct_for_the_papers_25_densities():
    """Open markers for the first 13 densities, the same filled for the next 13."""
    rhos = np.geomspace(0.05, 500.0, 25)
    syms = [style.rho_symbol(r, rhos) for r in rhos]
    assert len(set(syms)) == 25
    assert [f for _, f in syms] == [False] * 13 + [True] * 12
    assert syms[13] == (syms[0][0], True)  # 1.58 open circle, 232-like filled circle
    assert style.marker_for_rho(rhos[13], rhos) == syms[13][0]


@pytest.mark.parametrize(("factor", "envelope", "side"),
                         [(0.5, "upper", "below"), (2.0, "upper", "above"),
                          (0.5, "lower", "below")])
def test_guide_through_data_writes_its_slope_away_from_the_data(ax, factor, envelope, side):
    x = np.geomspace(0.01, 100, 30)
    y = np.vstack([3.0 * x, 30.0 * x])  # two branches: the envelopes differ by 10
    line = style.guide_through_data(ax, 1.0, np.concatenate([x, x]), y.reshape(-1),
                                    (0.1, 10.0), factor=factor, envelope=envelope)
    gx, gy = xy(line)
    amp = {"upper": 30.0, "lower": 3.0}[envelope] * factor
    np.testing.assert_allclose(gy, amp * gx)
    (label,) = [t for t in ax.texts if t.get_gid() == "guide label"]
    assert label.get_text() == style.slope_text(1.0) == r"$\propto x^{1}$"
    draw(ax.figure)
    box = label.get_window_extent()
    # the line's height at the label's horizontal extent, in display coordinates
    ends = ax.transData.transform(np.column_stack((gx, gy)))
    at = np.interp([box.x0, box.x1], ends[:, 0], ends[:, 1])
    if side == "below":
        assert box.y1 < at.min()
    else:
        assert box.y0 > at.max()
    with pytest.raises(ValueError, match="envelope"):
        style.guide_through_data(ax, 1.0, x, x, (0.1, 10.0), envelope="middle")


def test_inset_style_keeps_few_labelled_decades(ax):
    ax.plot([1e-9, 1e-1], [1.0, 1e3])
    style.inset_style(ax, max_xticks=2)
    lo, hi = ax.get_xlim()
    ticks = [t for t in ax.xaxis.get_majorticklocs() if lo <= t <= hi]
    assert len(ticks) == 2
    assert ticks[0] > 1e-9
    assert all(t.get_fontsize() >= style.MIN_FONT_PT for t in ax.get_xticklabels())
