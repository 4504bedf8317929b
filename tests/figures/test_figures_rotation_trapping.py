"""Figs. 4 and 5: tau_rot, survival curves and trapping distances as the analysis gives them."""

from __future__ import annotations

import numpy as np
from figure_helpers import guides, line_by_gid, xy
from synthetic import LS

from rodfall.analysis import (
    MIN_TRAPS,
    PAPER_SLOPES,
    rho_d2,
    rho_l2,
    scaled_fall_distance,
    scaled_tau_rot,
    scaled_tau_rot_d,
    scaled_trap_distance,
    trap_survival,
)
from rodfall.figures import fig4_rotation, fig5_trapping, style


def _rows(summary, l, column):
    rows = summary[summary["l"] == l].sort_values("rho_l2")
    values = rows[column].to_numpy(dtype=float)
    if column == "y_trap_mean":
        values = -values
    rows = rows[np.isfinite(values) & (values > 0)]
    return rows, rows["rho_l2"].to_numpy() / l**2


def test_fig4_main_panel_and_inset_are_scaled_tau_rot(summary):
    _, ax = fig4_rotation.draw(summary)
    inset = ax.child_axes[0]
    for a in (ax, inset):
        assert a.get_xscale() == a.get_yscale() == "log"
    assert (ax.get_xlabel(), ax.get_ylabel()) == (r"$\rho l^2$", r"$\tau_\mathrm{rot}\sqrt{g/l}$")
    assert (inset.get_xlabel(), inset.get_ylabel()) == (r"$\rho d^2$",
                                                        r"$\tau_\mathrm{rot}\sqrt{g/d}$")
    for l in LS:
        rows, rho = _rows(summary, l, "tau_rot")
        assert len(rows) > 0
        tau = rows["tau_rot"].to_numpy()
        x, y = xy(line_by_gid(ax, f"tau l={l:g}"))
        np.testing.assert_allclose(x, rho_l2(rho, l), rtol=1e-12)
        np.testing.assert_allclose(y, scaled_tau_rot(tau, l), rtol=1e-12)
        x, y = xy(line_by_gid(inset, f"tau_d l={l:g}"))
        np.testing.assert_allclose(x, rho_d2(rho), rtol=1e-12)
        np.testing.assert_allclose(y, scaled_tau_rot_d(tau), rtol=1e-12)


def test_fig4_guides_have_slopes_one_half_dashed_and_one_solid(summary):
    _, ax = fig4_rotation.draw(summary)
    found = sorted((round(style.line_slope(g), 12), g.get_linestyle()) for g in guides(ax))
    assert found == [(PAPER_SLOPES["tau_rot_dilute"], "--"),
                     (PAPER_SLOPES["tau_rot_intermediate"], "-")] == [(0.5, "--"), (1.0, "-")]


def test_fig5a_survival_curves_are_kaplan_meier_in_both_abscissae(campaign, summary):
    records = {(l, r): campaign.records(l, r) for l, r, mu in campaign.conditions() if mu == 0}
    _, axes = fig5_trapping.draw(records, summary)
    ax, inset = axes[0], axes[0].child_axes[0]
    assert ax.get_xscale() == "log"
    assert ax.get_yscale() == "linear"
    assert (ax.get_xlabel(), ax.get_ylabel()) == (r"$-y\rho^3 l^2 d^3$",
                                                  r"$P(-y_\mathrm{trap}>-y)$")
    assert inset.get_xlabel() == r"$-y/d$"
    drawn = 0
    for (l, r), recs in records.items():
        fall = [rec["fall"] for rec in recs]
        trapped = [rec["trapped"] for rec in recs]
        gid = f"survival l={l:g} rho_l2={r:g}"
        if sum(trapped) < MIN_TRAPS:
            assert not [ln for ln in ax.get_lines() if ln.get_gid() == gid]
            continue
        drawn += 1
        curve = trap_survival(fall, trapped)
        keep = curve.distance > 0
        line = line_by_gid(ax, gid)
        x, y = xy(line)
        np.testing.assert_allclose(x, scaled_fall_distance(curve.distance[keep], r / l**2, l))
        np.testing.assert_allclose(y, curve.survival[keep])
        assert line.get_drawstyle() == "steps-post"
        assert line.get_color() == style.color_for_l(l)  # colours denote l/d
        x, y = xy(line_by_gid(inset, f"survival_raw l={l:g} rho_l2={r:g}"))
        np.testing.assert_allclose(x, curve.distance[keep])
    assert drawn >= 2


def test_fig5b_mean_trap_distance_scaled_and_unscaled_with_slope_minus_three(campaign,
                                                                              summary):
    _, axes = fig5_trapping.draw({}, summary)
    ax, inset = axes[1], axes[1].child_axes[0]
    for a in (ax, inset):
        assert a.get_xscale() == a.get_yscale() == "log"
    assert (ax.get_xlabel(), ax.get_ylabel()) == (r"$\rho d^2$",
                                                  r"$-\langle y_\mathrm{trap}\rangle l^2/d^3$")
    assert inset.get_ylabel() == r"$-\langle y_\mathrm{trap}\rangle/d$"
    for l in LS:
        rows, rho = _rows(summary, l, "y_trap_mean")
        assert len(rows) > 0
        mean = -rows["y_trap_mean"].to_numpy()
        x, y = xy(line_by_gid(ax, f"trap l={l:g}"))
        np.testing.assert_allclose(x, rho_d2(rho))
        np.testing.assert_allclose(y, scaled_trap_distance(mean, l))
        _, y = xy(line_by_gid(inset, f"trap_raw l={l:g}"))
        np.testing.assert_allclose(y, mean)
    (guide,) = guides(ax)
    assert round(style.line_slope(guide), 12) == PAPER_SLOPES["trap_distance"] == -3.0
    assert guide.get_linestyle() == "-"
