"""Single collisions against the clamped linear spring-dashpot, and energy conservation."""

import math

import numpy as np
import pytest

import rodfall
from rodfall.params import clamped_restitution

from .scenes import center, kinetic_energy, obstacles


def _drop_on_obstacle(s, dt=1e-6, l=30.0, eps=0.7, speed=1.0):
    """Horizontal rod moving down at ``speed`` (g = 0) onto an obstacle at axial ``s``."""
    p = rodfall.Params(l=l, rho_l2=0.01, g=0.0, eps=eps, dt=dt)
    x, y = center(p)
    gap = 1e-3
    xy = obstacles((x + s, y - 0.5 * p.d - gap))
    state = rodfall.State(x, y, 0.0, 0.0, -speed, 0.0)
    traj = rodfall.simulate(p, obstacles=xy, state=state, T=0.01, sample_dt=dt * 100)
    return p, traj


def test_head_on_restitution_matches_clamped_dashpot():
    p, traj = _drop_on_obstacle(0.0)
    vx, vy, omega = traj.final_state[3:]
    expected = clamped_restitution(p.k, p.m, p.eta)
    assert expected == pytest.approx(0.7182, abs=1e-4)
    # velocity Verlet with a velocity-dependent force is first order in eta dt / m
    assert vy == pytest.approx(expected, abs=0.5 * p.eta * p.dt / p.m)
    assert abs(vx) < 1e-12
    assert abs(omega) < 1e-12
    assert traj.stats["contact_episodes"] == 1


def test_restitution_converges_as_dt_shrinks():
    p, _ = _drop_on_obstacle(0.0)
    expected = clamped_restitution(p.k, p.m, p.eta)
    errors = []
    for dt in (2e-6, 1e-6, 5e-7, 2.5e-7):
        _, traj = _drop_on_obstacle(0.0, dt=dt)
        errors.append(abs(traj.final_state[4] - expected))
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    np.testing.assert_allclose(ratios, 2.0, rtol=0.1)  # first order in dt
    assert errors[-1] < 1e-3


def test_off_center_hit_uses_the_effective_mass():
    s = 7.5
    p, traj = _drop_on_obstacle(s)
    _vx, vy, omega = traj.final_state[3:]
    m_eff = 1.0 / (1.0 / p.m + s**2 / p.inertia)
    e = clamped_restitution(p.k, m_eff, p.eta)
    # normal velocity of the contact point, rebounding: vy + omega s (initially -1)
    assert vy + omega * s == pytest.approx(e, abs=0.5 * p.eta * p.dt / m_eff)
    # one impulse J along y: m dvy = J and I domega = s J (the rod turns slightly meanwhile)
    assert p.inertia * omega == pytest.approx(s * p.m * (vy + 1.0), rel=1e-6)
    assert e < clamped_restitution(p.k, p.m, p.eta)  # eta is tuned for m: m_eff < m damps more


def _elastic_gas(dt):
    p = rodfall.Params(l=10.0, rho_l2=5.0, g=0.0, eps=1.0, dt=dt, box_factor=5.0,
                       allow_dense=True)
    traj = rodfall.simulate(p, seed=3, T=8.0, sample_dt=1e-3, vx_std=3.0, omega_std=0.5)
    free = traj.n_contacts == 0
    energy = kinetic_energy(traj, p)[free]
    return traj, np.max(np.abs(energy / energy[0] - 1.0))


def test_elastic_collisions_conserve_energy_within_a_dt_bound():
    traj, err = _elastic_gas(1e-6)
    assert traj.stats["contact_episodes"] >= 10
    assert err < 5e-4  # measured 1.8e-4 over 11 collisions
    _, err_fine = _elastic_gas(2.5e-7)
    assert err_fine < err / 4  # measured 8e-6: the bound shrinks faster than dt


def test_dissipation_never_gains_energy():
    p = rodfall.Params(l=10.0, rho_l2=5.0, g=0.0, box_factor=5.0, allow_dense=True)
    traj = rodfall.simulate(p, seed=4, T=8.0, sample_dt=1e-3, vx_std=3.0, omega_std=0.5)
    free = traj.n_contacts == 0
    energy = kinetic_energy(traj, p)[free]
    assert traj.stats["contact_episodes"] >= 3
    assert np.all(np.diff(energy) <= 1e-12 * energy[0])
    assert energy[-1] < 0.9 * energy[0]


def test_free_fall_is_exact():
    p = rodfall.Params(l=30.0, rho_l2=1e-6)
    x, y = center(p)
    state = rodfall.State(x, y, 0.3, 0.5, 0.0, 0.01)
    for method in ("exact", "verlet"):
        traj = rodfall.simulate(p, obstacles=np.empty((0, 2)), state=state, T=2.0,
                                sample_dt=0.01, method=method)
        t = traj.t
        np.testing.assert_allclose(traj.y, y - 0.5 * t**2, rtol=0, atol=1e-11)
        np.testing.assert_allclose(traj.x, x + 0.5 * t, rtol=0, atol=1e-11)
        np.testing.assert_allclose(traj.theta, 0.3 + 0.01 * t, rtol=0, atol=1e-13)
        np.testing.assert_allclose(traj.vy, -t, rtol=0, atol=1e-12)
    assert traj.stats["steps_integrated"] == 2_000_000
    assert math.isnan(traj.t_trap)
