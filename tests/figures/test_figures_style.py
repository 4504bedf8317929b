"""Shared styling: guide lines, symbols and colours."""

from __future__ import annotations

import numpy as np
import pytest
from figure_helpers import xy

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
    assert line.get_linestyle() == "--" and line.get_gid() == "guide"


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
    assert gx[0] >= 0.05 and gx[1] <= 1.0 * (1 + 1e-12)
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
    assert x.tolist() == [1, 5] and y.tolist() == [1, 4]


def test_save_figure_refuses_an_unknown_format(tmp_path):
    fig = style.new_figure((2, 2))
    with pytest.raises(ValueError, match=r"pdf, \.png, \.svg"):
        style.save_figure(fig, tmp_path / "a.jpg")
