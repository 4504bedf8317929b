"""The local-slope figure: it draws the slopes the analysis computed, guides at the
paper's exponents, open markers where a slope's end is not stationary; legible at full
data (the synthetic paper grid of :mod:`paper_like`)."""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest
from figure_helpers import line_by_gid, xy
from legibility import problems

sys.path.insert(0, str(Path(__file__).resolve().parents[1] / "analysis"))
from paper_like import paper_like_summary

from rodfall.analysis.slopes import local_slope_table
from rodfall.figures import local_slopes


@pytest.fixture(scope="module")
def tables():
    summary = paper_like_summary(seed=0)
    dense = float(summary.loc[summary["l"] == 10000.0, "rho_l2"].max())
    stationarity = summary[["l", "rho_l2"]].assign(stationary="yes")
    stationarity.loc[(stationarity["l"] == 10000.0) & (stationarity["rho_l2"] == dense),
                     "stationary"] = "rising"
    speed = local_slope_table(summary, stationarity=stationarity)
    tau = local_slope_table(summary, "tau_rot", "tau_rot_err", None)
    return summary, speed, tau, dense


def test_panels_draw_the_table_slopes_against_both_abscissae(tables):
    _, speed, tau, _ = tables
    _, axes = local_slopes.draw(speed, tau)
    assert len(axes) == 3
    for l, rows in speed.groupby("l"):
        x, y = xy(line_by_gid(axes[0], f"speed l={l:g}"))
        np.testing.assert_array_equal(x, rows["rho_l2_mid"])
        np.testing.assert_array_equal(y, rows["slope"])
        x, _ = xy(line_by_gid(axes[1], f"speed_dense l={l:g}"))
        np.testing.assert_allclose(x, rows["rho_l2_mid"] / l**2 * l ** (5 / 3), rtol=1e-12)
    for l, rows in tau.groupby("l"):
        _, y = xy(line_by_gid(axes[2], f"tau l={l:g}"))
        np.testing.assert_array_equal(y, rows["slope"])


def test_guides_are_the_papers_exponents(tables):
    _, speed, tau, _ = tables
    _, axes = local_slopes.draw(speed, tau)
    found = [sorted(float(ln.get_gid().split()[1]) for ln in ax.get_lines()
                    if (ln.get_gid() or "").startswith("guide")) for ax in axes]
    assert found == [[-0.5, 1.0], [-0.5, 1.0], [0.5, 1.0]]


def test_slopes_touching_a_non_stationary_condition_are_open(tables):
    _, speed, tau, dense = tables
    _, axes = local_slopes.draw(speed, tau)
    x, _ = xy(line_by_gid(axes[0], "speed l=10000 not stationary"))
    last = speed[speed["l"] == 10000.0].iloc[-1]
    assert last["rho_l2_hi"] == dense
    assert x.tolist() == [last["rho_l2_mid"]]
    opened = line_by_gid(axes[0], "speed l=10000 not stationary")
    assert opened.get_markerfacecolor() == "white"
    # the other lengths are all stationary
    assert all("not stationary" not in (ln.get_gid() or "") or "10000" in ln.get_gid()
               for ln in axes[0].get_lines())


def test_a_compared_table_is_drawn_dashed_and_the_figure_is_legible(tables):
    _, speed, tau, _ = tables
    long = speed[speed["l"] >= 1000].assign(slope=lambda t: t["slope"] * 0.9)
    fig, axes = local_slopes.draw(speed, tau, compare=(long, None), labels=("T", "3T"))
    line = line_by_gid(axes[0], "speed compare l=3000")
    assert line.get_linestyle() == "--"
    np.testing.assert_array_equal(xy(line)[1], long[long["l"] == 3000.0]["slope"])
    assert problems(fig) == []
    assert problems(local_slopes.draw(speed)[0]) == []
