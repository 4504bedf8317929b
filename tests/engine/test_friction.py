"""Cundall-Strack friction (End Matter): slopes, impacts, energy, mu = 0."""

import math

import numpy as np
import pytest

import rodfall

from .scenes import assert_same_samples, center, kinetic_energy, obstacles, rod_point


def _on_slope(alpha, mu, T=1.0, method="exact", l=30.0):
    """Rod resting across two obstacles below it (at a quarter length from its center),
    its axis tilted by alpha."""
    p = rodfall.Params(l=l, rho_l2=0.01, mu=mu)
    x, y = center(p)
    below = -(0.5 * p.d + 1e-7)
    xy = obstacles(rod_point(x, y, alpha, -l / 4, below), rod_point(x, y, alpha, l / 4, below))
    traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, alpha, 0, 0, 0),
                            T=T, sample_dt=1e-3, method=method)
    along = -(traj.vx * math.cos(alpha) + traj.vy * math.sin(alpha))
    return p, traj, along


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_rod_on_a_slope_sticks_when_mu_exceeds_tan_alpha(method):
    alpha = math.radians(20)  # tan = 0.364
    _, traj, along = _on_slope(alpha, mu=0.5, T=1.0, method=method)
    assert traj.trapped
    assert traj.t_trap == pytest.approx(0.5, abs=0.02)  # the rule holds from the landing on
    assert np.max(np.abs(along[traj.t > 0.02])) < 1e-6  # after the landing transient
    # axial creep after landing: below 1e-9 d per time unit
    late = traj.t > 0.05
    axial = traj.x[late] * math.cos(alpha) + traj.y[late] * math.sin(alpha)
    creep = abs(axial[-1] - axial[0]) / (traj.t[late][-1] - traj.t[late][0])
    assert creep < 1e-9
    if method == "fast":  # in sustained implicit steps, not at dt
        assert traj.stats["steps_coarse_covered"] > 0.5 * traj.t_trap / 1e-6


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_a_long_rod_at_rest_on_a_slope_stays_at_rest_and_is_trapped(method):
    # l/d = 10000: a lag of the axis behind theta by 1e-14 rad moves the contact points by
    # a twentieth of the ~1e-9 d overlaps; exact 1 let the axis lag (rotation increments
    # below its rounding were lost) and snapped it every 4096 steps, kicking the rod to
    # 1.2-1.5x the trapping speed ~1% of the time, so that it was never trapped
    alpha = math.radians(27)
    p, traj, _ = _on_slope(alpha, mu=1.0, T=1.0, method=method, l=10000.0)
    assert traj.trapped
    assert traj.t_trap == pytest.approx(0.5, abs=0.02)
    arm = 0.5 * (p.l + p.d)
    speed = np.sqrt(traj.vx ** 2 + traj.vy ** 2 + (arm * traj.omega) ** 2)
    assert np.max(speed[traj.t > 0.05]) < 1e-7  # a hundredth of the threshold


@pytest.mark.parametrize("method", ["exact", "fast"])
@pytest.mark.parametrize(("factor", "slides"), [(0.95, True), (1.05, False)])
def test_rod_on_a_slope_switches_at_mu_equal_tan_alpha(method, factor, slides):
    alpha = math.radians(25)
    p, traj, along = _on_slope(alpha, mu=factor * math.tan(alpha), T=1.0, method=method)
    assert traj.trapped is not slides
    if slides:
        late = traj.t > 0.05
        slope = np.polyfit(traj.t[late], along[late], 1)[0]
        expected = p.g * (math.sin(alpha) - p.mu * math.cos(alpha))
        assert slope == pytest.approx(expected, rel=5e-3)
    else:
        assert np.max(np.abs(along[traj.t > 0.05])) < 1e-6


@pytest.mark.parametrize("method", ["exact", "fast"])
@pytest.mark.parametrize("mu", [0.0, 0.1, 0.3])
def test_rod_on_a_slope_slides_at_g_sin_minus_mu_cos(mu, method):
    """Fast: backward-Euler sustained steps, with friction the Cundall-Strack ones."""
    alpha = math.radians(30)  # tan = 0.577
    p, traj, along = _on_slope(alpha, mu=mu, T=1.0, method=method)
    assert not traj.trapped
    if method == "fast":
        assert traj.stats["steps_coarse_covered"] > 0.5 * 1_000_000
    late = traj.t > 0.05
    slope = np.polyfit(traj.t[late], along[late], 1)[0]
    expected = p.g * (math.sin(alpha) - mu * math.cos(alpha))
    assert slope == pytest.approx(expected, rel=2e-3)


def _oblique_impact(mu, method="exact"):
    p = rodfall.Params(l=10.0, rho_l2=0.01, mu=mu, g=0.0)
    x, y = center(p)
    xy = obstacles((x, y - 0.5 - 1e-3))
    state = rodfall.State(x, y, 0.0, 1.0, -1.0, 0.0)
    traj = rodfall.simulate(p, obstacles=xy, state=state, T=0.01, sample_dt=1e-5,
                            method=method)
    return p, traj


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_tangential_impulse_never_exceeds_mu_times_the_normal_one(method):
    for mu in (0.05, 0.2, 1.0):
        p, traj = _oblique_impact(mu, method)
        vx, vy = traj.final_state[3], traj.final_state[4]
        j_t, j_n = p.m * (vx - 1.0), p.m * (vy + 1.0)
        assert j_n > 0
        assert abs(j_t) <= mu * j_n * (1 + 1e-9)
    _, sliding = _oblique_impact(0.05)  # small mu: slides all through, |J_t| = mu J_n
    vx, vy = sliding.final_state[3:5]
    assert abs(vx - 1.0) == pytest.approx(0.05 * (vy + 1.0), rel=1e-3)


def test_large_mu_sticks_the_contact_point():
    _, traj = _oblique_impact(10.0)
    vx, omega = traj.final_state[3], traj.final_state[5]
    # contact point velocity along x: v_x + omega * (d/2) (lever arm below the axis)
    slip = vx + omega * 0.5
    assert abs(slip) < 0.2 * 1.0  # the tangential spring stops (or reverses) the slip
    assert vx < 1.0


@pytest.mark.parametrize("method", ["exact", "fast"])
def test_friction_never_creates_energy(method):
    p = rodfall.Params(l=10.0, rho_l2=5.0, g=0.0, eps=1.0, mu=0.5, box_factor=5.0,
                       allow_dense=True)
    traj = rodfall.simulate(p, seed=3, T=8.0, sample_dt=1e-3, vx_std=3.0, omega_std=0.5,
                            method=method)
    free = traj.n_contacts == 0
    energy = kinetic_energy(traj, p)[free]
    assert traj.stats["contact_episodes"] >= 3
    assert np.all(np.diff(energy) <= 1e-6 * energy[0])
    assert energy[-1] < energy[0]


def test_mu_zero_is_the_frictionless_law_and_methods_agree_with_friction():
    base = rodfall.Params(l=30.0, rho_l2=5.0)
    a = rodfall.simulate(base, seed=3, T=6.0)
    b = rodfall.simulate(rodfall.Params(l=30.0, rho_l2=5.0, mu=0.0), seed=3, T=6.0)
    np.testing.assert_array_equal(a.y, b.y)
    fr = rodfall.Params(l=30.0, rho_l2=5.0, mu=0.3)
    exact = rodfall.simulate(fr, seed=3, T=6.0, method="exact")
    verlet = rodfall.simulate(fr, seed=3, T=6.0, method="verlet")
    assert exact.stats["contact_episodes"] >= 1
    assert_same_samples(exact, verlet)
