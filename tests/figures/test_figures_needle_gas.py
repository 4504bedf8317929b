"""The needle-gas figure (D_cm, D_rot vs rho l^2) and Fig. 1 with obstacles of radius a."""

from __future__ import annotations

import math

import matplotlib

matplotlib.use("Agg")

import numpy as np
import pytest
from click.testing import CliRunner
from legibility import talk_problems
from matplotlib.collections import PatchCollection

from rodfall import Params, Trajectory
from rodfall.analysis import ensemble_diffusion, thermal_speed
from rodfall.cli import main
from rodfall.figures import MissingDataError, fig1_model, needle_gas, render

L, T, DT = 1000.0, 2000.0, 1.0


def _gas_run(rho_l2: float, k: int) -> Trajectory:
    """A made-up g = 0 run: Brownian centre and angle, D falling with density."""
    rng = np.random.default_rng([int(rho_l2), k])
    t = np.arange(0.0, T + 0.5 * DT, DT)
    d_cm, d_rot = 50.0 / (1 + rho_l2), 1e-3 / (1 + rho_l2) ** 2
    x = 1e4 + np.cumsum(rng.normal(0, math.sqrt(2 * d_cm * DT), t.size))
    y = 1e4 + np.cumsum(rng.normal(0, math.sqrt(2 * d_cm * DT), t.size))
    theta = np.cumsum(rng.normal(0, math.sqrt(2 * d_rot * DT), t.size))
    v = np.full_like(t, 0.5 + 0.1 * k)
    return Trajectory(t=t, x=x, y=y, theta=theta, vx=v, vy=0 * v, omega=0 * v,
                      n_contacts=np.zeros(t.size, np.int32), trapped=False, t_trap=math.nan,
                      y_trap=math.nan, params=Params(l=L, rho_l2=rho_l2, g=0.0, eps=1.0, T=T),
                      seed=k, sample_dt=DT, t_end=T)


class GasCampaign:
    def __init__(self, rhos=(1.0, 10.0, 100.0), n=4):
        self.runs = {(L, r, 0.0): [_gas_run(r, k) for k in range(n)] for r in rhos}

    def conditions(self):
        return list(self.runs)

    def trajectories(self, l, rho_l2, mu=0.0, n=None):
        return self.runs[(l, rho_l2, mu)][:n]


def test_table_is_the_analysis_of_the_stored_trajectories():
    camp = GasCampaign()
    table = needle_gas.diffusion_table(camp)
    assert list(table.columns) == list(needle_gas.COLUMNS)
    assert len(table) == 3
    trajs = camp.trajectories(L, 10.0)
    p = trajs[0].params
    expected = ensemble_diffusion(
        [np.column_stack((tr.x, tr.y)) for tr in trajs], [tr.theta for tr in trajs], DT,
        0.05 * T, 0.25 * T, speeds=[thermal_speed(tr.vx, tr.vy, tr.omega, p.m, p.inertia)
                                    for tr in trajs], length=L)
    row = table[table["rho_l2"] == 10.0].iloc[0]
    assert row["D_cm"] == pytest.approx(expected.D_cm)
    assert row["D_rot_se"] == pytest.approx(expected.D_rot_se)
    assert row["n"] == 4


def test_draw_has_both_panels_with_data_and_the_published_guides():
    camp = GasCampaign(rhos=(1.0, 10.0, 100.0, 300.0, 1000.0))
    _, (ax_cm, ax_rot) = needle_gas.draw(needle_gas.diffusion_table(camp))
    for ax, key in ((ax_cm, "D_cm"), (ax_rot, "D_rot")):
        assert ax.get_xscale() == ax.get_yscale() == "log"
        gids = [a.get_gid() for a in ax.get_children()]
        assert any(g == f"{key} l=1000" for g in gids), gids
        guides = [line for line in ax.get_lines() if line.get_gid() == "guide"]
        slopes = sorted(math.log(y[-1] / y[0]) / math.log(x[-1] / x[0])
                        for x, y in (g.get_data() for g in guides))
        assert slopes == pytest.approx(sorted(s for s, _, _ in needle_gas.GUIDES[key]))
    # each guide's exponent written beside it (in rho l^2), every text at least 8 pt
    assert talk_problems(ax_cm.figure) == []
    assert sorted(t.get_text() for t in ax_cm.texts) == [
        r"$\propto (\rho l^2)^{-1}$", r"$\propto (\rho l^2)^{0.8}$"]


def test_render_by_name_and_a_campaign_without_trajectories():
    _, notes = render("needle-gas", GasCampaign())
    assert notes == [] or all("needle-gas" in n for n in notes)
    with pytest.raises(MissingDataError, match="needle-gas"):
        render("needle-gas", GasCampaign(rhos=(), n=0))
    with pytest.raises(ValueError, match="needle-gas"):
        render("needle", GasCampaign())


def test_cli_refuses_an_unknown_figure_name():
    result = CliRunner().invoke(main, ["figure", "needle", "."])
    assert result.exit_code == 2
    assert "1-6 or needle-gas" in result.output


def test_fig1_draws_obstacles_of_radius_a_as_disks_to_scale():
    obs = np.array([[10.0, 11.0], [14.0, 9.0]])
    config = fig1_model.Configuration(10.0, 1.0, 10.0, 10.0, 0.0, obs, 1.0, 5.0,
                                      obstacle_radius=0.5)
    _, ax = fig1_model.draw(config)
    (disks,) = [a for a in ax.get_children() if a.get_gid() == "obstacles"]
    assert isinstance(disks, PatchCollection)
    assert len(disks.get_paths()) == 2
    assert "a/d=0.5" in ax.get_title()
    _, ax = fig1_model.draw(fig1_model.Configuration(10.0, 1.0, 10.0, 10.0, 0.0, obs))
    (points,) = [a for a in ax.get_children() if a.get_gid() == "obstacles"]
    assert not isinstance(points, PatchCollection)  # points stay markers
