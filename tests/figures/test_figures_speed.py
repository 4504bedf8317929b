"""Figs. 3 and 6: plateau speeds on the axes equal the analysis output in each scaling."""

from __future__ import annotations

import numpy as np
from figure_helpers import guides, line_by_gid, xy
from synthetic import LS, MUS

from rodfall.analysis import (
    PAPER_SLOPES,
    rho_d2,
    rho_d13_l53,
    rho_l2,
    scaled_speed_dense,
    scaled_speed_dilute,
)
from rodfall.figures import fig3_speed, fig6_friction, style

SCALED = {
    "d": (lambda rho, l: rho_d2(rho), lambda v, l: v),
    "l": (rho_l2, scaled_speed_dilute),
    "dense": (rho_d13_l53, scaled_speed_dense),
}


def _expected(summary, l, panel):
    rows = summary[summary["l"] == l].sort_values("rho_l2")
    rows = rows[np.isfinite(rows["plateau_speed"])]
    rho = rows["rho_l2"].to_numpy() / l**2
    fx, fy = SCALED[panel]
    return fx(rho, l), fy(rows["plateau_speed"].to_numpy(), l), fy(
        rows["plateau_speed_se"].to_numpy(), l)


def test_fig3_points_are_the_plateau_speeds_in_the_three_scalings(summary):
    _, axes = fig3_speed.draw(summary)
    for ax, panel in zip(axes, ("d", "l", "dense"), strict=True):
        assert ax.get_xscale() == ax.get_yscale() == "log"
        for l in LS:
            x, y = xy(line_by_gid(ax, f"speed l={l:g}"))
            ex, ey, _ = _expected(summary, l, panel)
            assert x.size == ex.size > 0
            np.testing.assert_allclose(x, ex, rtol=1e-12)
            np.testing.assert_allclose(y, ey, rtol=1e-12)


def test_fig3_error_bars_are_the_standard_errors(summary):
    _, axes = fig3_speed.draw(summary, panels=("l",))
    ax = axes[0]
    l = LS[1]
    data_line = line_by_gid(ax, f"speed l={l:g}")
    container = next(c for c in ax.containers if c.lines[0] is data_line)
    segments = container.lines[2][0].get_segments()
    _, ey, ese = _expected(summary, l, "l")
    tops = np.array([seg[1][1] for seg in segments])
    np.testing.assert_allclose(tops, ey + ese, rtol=1e-12)


def test_fig3_labels_are_the_papers(summary):
    _, axes = fig3_speed.draw(summary)
    labels = [(ax.get_xlabel(), ax.get_ylabel()) for ax in axes]
    assert labels == [
        (r"$\rho d^2$", r"$-\langle\bar v_y\rangle/\sqrt{gd}$"),
        (r"$\rho l^2$", r"$-\langle\bar v_y\rangle/\sqrt{gl}$"),
        (r"$\rho d^{1/3} l^{5/3}$", r"$-\langle\bar v_y\rangle d^{1/3}/(\sqrt{g}\,l^{5/6})$"),
    ]
    markers = {line_by_gid(axes[0], f"speed l={l:g}").get_marker() for l in LS}
    assert markers == {style.marker_for_l(l) for l in LS}


def test_fig3_guides_have_the_stated_slopes_and_styles(summary):
    _, axes = fig3_speed.draw(summary)
    assert guides(axes[0]) == []
    found_b = sorted((round(style.line_slope(g), 12), g.get_linestyle())
                     for g in guides(axes[1]))
    assert found_b == [(PAPER_SLOPES["speed_dilute"], "--"),
                       (PAPER_SLOPES["speed_intermediate"], "-")] == [(-0.5, "--"), (1.0, "-")]
    found_c = sorted((round(style.line_slope(g), 12), g.get_linestyle())
                     for g in guides(axes[2]))
    assert found_c == [(PAPER_SLOPES["speed_dense"], ":"),
                       (PAPER_SLOPES["speed_intermediate"], "-")] == [(-0.5, ":"), (1.0, "-")]


def test_fig6_has_one_panel_per_friction_coefficient(campaign):
    fig, notes = fig6_friction.from_campaign(campaign)
    axes = [ax for ax in fig.axes if ax.get_lines()]
    assert len(axes) == 3
    assert notes
    table = campaign.summary()
    for ax, mu in zip(axes, MUS, strict=True):
        assert ax.get_xscale() == ax.get_yscale() == "log"
        rows = table[np.isclose(table["mu"], mu)]
        for l in LS:
            x, y = xy(line_by_gid(ax, f"speed l={l:g}"))
            ex, ey, _ = _expected(rows, l, "d")
            np.testing.assert_allclose(x, ex, rtol=1e-12)
            np.testing.assert_allclose(y, ey, rtol=1e-12)
    assert axes[0].get_ylabel() == r"$-\langle\bar v_y\rangle/\sqrt{gd}$"


def _line_or_none(ax, gid):
    return next((line for line in ax.get_lines() if line.get_gid() == gid), None)


def test_fig6_legend_names_a_length_drawn_at_one_mu_only(campaign):
    # a campaign still running: the longest rod done at mu = 0.3 only
    table = campaign.summary()
    longest = max(LS)
    keep = (table["l"] != longest) | np.isclose(table["mu"], 0.3)
    _, axes = fig6_friction.draw(table[keep])
    assert [bool(_line_or_none(ax, f"speed l={longest:g}")) for ax in axes] == [
        False, True, False]
    (legend,) = axes[0].figure.legends  # one, above the panels
    assert legend.get_title().get_text() == r"$l/d$"
    assert [t.get_text() for t in legend.get_texts()] == [f"{l:g}" for l in sorted(LS)]


def test_fig6_legend_leaves_out_a_length_with_no_speed_drawn(campaign):
    table = campaign.summary().copy()
    longest = max(LS)
    table.loc[table["l"] == longest, "plateau_speed"] = np.nan  # e.g. every rod trapped
    _, axes = fig6_friction.draw(table)
    assert not any(_line_or_none(ax, f"speed l={longest:g}") for ax in axes)
    (legend,) = axes[0].figure.legends
    assert [t.get_text() for t in legend.get_texts()] == [
        f"{l:g}" for l in sorted(LS) if l != longest]


def test_fig3_crosses_out_the_conditions_where_runs_left_the_contact_domain(summary):
    table = summary.copy()
    table["frac_left_domain"] = 0.0
    gone = table.index[(table["l"] == LS[-1]) & np.isfinite(table["plateau_speed"])][-2:]
    table.loc[gone, "frac_left_domain"] = 0.5
    _, axes = fig3_speed.draw(table)
    for ax, panel in zip(axes, ("d", "l", "dense"), strict=True):
        x, y = xy(line_by_gid(ax, "left domain"))
        rows = table.loc[gone]
        fx, fy = SCALED[panel]
        np.testing.assert_allclose(x, fx(rows["rho_l2"].to_numpy() / LS[-1] ** 2, LS[-1]))
        np.testing.assert_allclose(y, fy(rows["plateau_speed"].to_numpy(), LS[-1]))
    _, axes = fig3_speed.draw(summary)  # a summary without the column: no crosses
    assert not [ln for ln in axes[0].get_lines() if ln.get_gid() == "left domain"]
