"""Fig. 2 (trajectories, cumulative descent speeds) and Fig. 1 (the model)."""

from __future__ import annotations

import math

import numpy as np
import pytest
from figure_helpers import line_by_gid, xy
from synthetic import LS, RHOS

from rodfall import ObstacleField, Params, simulate
from rodfall.analysis import condition_descent_speed
from rodfall.figures import fig1_model, fig2_dynamics, style


@pytest.fixture(scope="module")
def fig2(campaign):
    fig, notes = fig2_dynamics.from_campaign(campaign)
    return fig, notes


def test_fig2_needs_nothing_more_from_a_complete_campaign(fig2):
    _, notes = fig2
    assert notes == []


def test_fig2_trajectories_start_at_zero_and_are_only_shifted_sideways(campaign, fig2):
    fig, _ = fig2
    for j, l in enumerate(LS):
        ax = fig.axes[j]
        assert (ax.get_xlabel(), ax.get_ylabel()) == (r"$x/d$", r"$y/d$")
        offsets = []
        for r in RHOS:
            tr = campaign.trajectories(l, r, n=1)[0]
            keep = tr.t <= fig2_dynamics.T_MAX
            x, y = xy(line_by_gid(ax, f"trajectory rho_l2={r:g}"))
            np.testing.assert_allclose(y, tr.y[keep] - tr.y[0])
            shift = x - (tr.x[keep] - tr.x[0])
            np.testing.assert_allclose(shift, shift[0], atol=1e-9)
            sx, sy = xy(line_by_gid(ax, f"start rho_l2={r:g}"))
            assert (sx[0], sy[0]) == pytest.approx((shift[0], 0.0))
            assert line_by_gid(ax, f"start rho_l2={r:g}").get_marker() == "s"
            traps = [ln for ln in ax.get_lines() if ln.get_gid() == f"trap rho_l2={r:g}"]
            if tr.trapped:
                (trap,) = traps
                assert trap.get_marker() == "o"
                assert xy(trap)[1][0] == pytest.approx(tr.y[keep][-1] - tr.y[0])
            else:
                assert traps == []
            offsets.append(shift[0])
        assert offsets == sorted(offsets)  # displaced horizontally, left to right


def test_fig2_speeds_are_single_untrapped_and_all_averages(campaign, fig2):
    fig, _ = fig2
    for j, l in enumerate(LS):
        ax = fig.axes[len(LS) + j]
        assert ax.get_xscale() == ax.get_yscale() == "log"
        assert (ax.get_xlabel(), ax.get_ylabel()) == (r"$t\sqrt{g/d}$", r"$-\bar v_y/\sqrt{gd}$")
        for r in RHOS:
            recs = campaign.records(l, r)
            for i in range(5):
                x, y = xy(line_by_gid(ax, f"single rho_l2={r:g} i={i}"))
                ex, ey = style.positive(recs[i]["t_coarse"], -recs[i]["vbar_y"])
                np.testing.assert_allclose(x, ex)
                np.testing.assert_allclose(y, ey)
            assert not [ln for ln in ax.get_lines() if ln.get_gid() == f"single rho_l2={r:g} i=5"]
            ens = condition_descent_speed(recs)
            thick = line_by_gid(ax, f"untrap rho_l2={r:g}")
            dashed = line_by_gid(ax, f"all rho_l2={r:g}")
            for line, mean in ((thick, ens.mean_untrap), (dashed, ens.mean_all)):
                ex, ey = style.positive(ens.t, -mean)
                np.testing.assert_allclose(xy(line)[0], ex)
                np.testing.assert_allclose(xy(line)[1], ey)
            assert thick.get_linewidth() > 3 * line_by_gid(ax, f"single rho_l2={r:g} i=0"
                                                           ).get_linewidth()
            assert dashed.get_linestyle() == "--"
            assert thick.get_linestyle() == "-"
            assert thick.get_color() == dashed.get_color() == style.color_for_rho(r, RHOS)


def test_fig2_draws_what_exists_and_says_what_is_missing():
    from synthetic import FakeCampaign

    partial = FakeCampaign([(30.0, 0.1, 0.0), (300.0, 5.0, 0.0)])
    fig, notes = fig2_dynamics.from_campaign(partial)
    assert len(notes) == 1
    assert "missing 6 of the 8" in notes[0]
    assert "'fig2'" in notes[0]
    assert "l/d=30 at rho l^2 = 0.7, 5, 30" in notes[0]
    line_by_gid(fig.axes[0], "trajectory rho_l2=0.1")
    line_by_gid(fig.axes[1], "trajectory rho_l2=5")


@pytest.fixture(scope="module")
def real_run():
    params = Params(l=10.0, rho_l2=5.0)
    return simulate(params, seed=11, T=20.0, sample_dt=0.1)


def test_fig1_draws_the_rod_and_its_real_neighbours(real_run):
    config = fig1_model.configuration(real_run)
    touching = np.flatnonzero(real_run.n_contacts > 0)
    index = int(touching[0]) if touching.size else 0
    assert config.t == pytest.approx(real_run.t[index])
    field = ObstacleField(fig1_model.obstacles_of(real_run), real_run.params.box)
    expected, _ = field.near_segment(config.x, config.y, config.theta, 5.0, 0.85 * 10 + 2)
    assert len(expected) > 0
    _, ax = fig1_model.draw(config)
    (dots,) = [c for c in ax.collections if c.get_gid() == "obstacles"]
    np.testing.assert_allclose(dots.get_offsets(), expected)
    (rod,) = [p for p in ax.patches if p.get_gid() == "rod"]
    outline = rod.get_xy()[:-1]  # a closed path repeats its first point
    assert outline.mean(axis=0) == pytest.approx([config.x, config.y], abs=1e-9)
    length = np.ptp(outline @ [math.cos(config.theta), math.sin(config.theta)])
    assert length == pytest.approx(10.0 + 1.0, rel=1e-3)  # l + d end to end
    cx, cy = xy(line_by_gid(ax, "contact"))
    gaps = np.hypot(expected[:, 0] - cx[0], expected[:, 1] - cy[0])
    assert gaps.min() == 0.0  # the annotated obstacle is one of the field's
    texts = {t.get_text() for t in ax.texts}
    assert {r"$s$", r"$\mathbf{u}_n$", r"$g$", r"$l$", r"$d$"} <= texts
