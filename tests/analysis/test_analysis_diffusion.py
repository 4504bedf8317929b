"""Diffusion observables against synthetic series with known answers.

References: ballistic motion ``MSD = v^2 t^2``; Brownian motion in 2D ``MSD = 4 D t`` with
Gaussian displacements (``alpha_2 = 0``); the persistent random walk (velocity an
Ornstein-Uhlenbeck process of relaxation time ``tau``, per component
``<v^2> = s^2``), for which ``Z(t) = 2 s^2 exp(-t/tau)`` and
``MSD(t) = 4 s^2 tau [t - tau (1 - exp(-t/tau))]`` (Uhlenbeck & Ornstein 1930), so
``D = s^2 tau``.
"""

import math

import numpy as np
import pytest

import rodfall.analysis.diffusion as analysis_diffusion
from rodfall.analysis import (
    diffusion_coefficient,
    frame_square_displacement,
    mean_square_displacement,
    non_gaussian_parameter,
    rotational_square_displacement,
    velocity_autocorrelation,
)


def _direct_msd(r, j):
    return np.mean(np.sum((r[j:] - r[:-j]) ** 2, axis=1))


def _brownian(rng, n, D, dt, realizations=None):
    shape = (n, 2) if realizations is None else (realizations, n, 2)
    steps = rng.normal(0.0, math.sqrt(2 * D * dt), size=shape)
    return np.cumsum(steps, axis=-2)


def _persistent_walk(rng, n, s, tau, dt):
    """Exact discretisation of the OU velocity; positions by the trapezoidal rule."""
    a = math.exp(-dt / tau)
    v = np.empty((n, 2))
    v[0] = rng.normal(0.0, s, 2)
    kicks = rng.normal(0.0, s * math.sqrt(1 - a * a), size=(n, 2))
    for i in range(1, n):
        v[i] = a * v[i - 1] + kicks[i]
    xy = np.concatenate([[[0.0, 0.0]], np.cumsum(0.5 * (v[1:] + v[:-1]) * dt, axis=0)])
    return xy, v


def test_msd_of_ballistic_motion_is_v2_t2_at_every_lag():
    dt, v = 0.01, np.array([0.6, -0.8])
    t = np.arange(5000) * dt
    xy = 1e4 + t[:, None] * v  # far from the origin: the FFT must keep the precision
    lags, msd = mean_square_displacement(xy, dt, 20.0)
    assert lags[0] == pytest.approx(dt)
    assert lags[-1] == pytest.approx(20.0)
    np.testing.assert_allclose(msd, lags**2, rtol=1e-8)


def test_msd_by_fft_equals_the_direct_average_over_origins():
    rng = np.random.default_rng(1)
    xy = _brownian(rng, 3000, 0.5, 0.1)
    lags, msd = mean_square_displacement(xy, 0.1, None, per_decade=None)
    assert lags.size == 2999
    for j in (1, 7, 100, 1500, 2999):
        assert msd[j - 1] == pytest.approx(_direct_msd(xy, j), rel=1e-10)


def test_brownian_msd_gives_D_within_its_standard_error_across_realizations():
    rng = np.random.default_rng(2)
    D_true, dt = 0.25, 0.1
    runs = _brownian(rng, 4000, D_true, dt, realizations=32)
    curves = [mean_square_displacement(r, dt, 40.0) for r in runs]
    lags = curves[0][0]
    D, se = diffusion_coefficient(lags, np.array([m for _, m in curves]), fit_from=1.0)
    assert 0 < se < 0.05 * D_true
    assert abs(D - D_true) < 4 * se
    lags1, msd1 = mean_square_displacement(_brownian(rng, 100_000, D_true, dt), dt, 40.0)
    D1, se1 = diffusion_coefficient(lags1, msd1, fit_from=1.0)  # one long curve
    assert pytest.approx(D_true, rel=0.2) == D1
    assert se1 > 0


def test_persistent_walk_msd_and_velocity_autocorrelation_match_ornstein_uhlenbeck():
    rng = np.random.default_rng(3)
    s, tau, dt = 1.0, 2.0, 0.05
    xy, v = _persistent_walk(rng, 200_000, s, tau, dt)
    lags, z = velocity_autocorrelation(v, dt, 10.0)
    assert lags[0] == 0.0
    np.testing.assert_allclose(z, 2 * s**2 * np.exp(-lags / tau), atol=0.05)
    lags, msd = mean_square_displacement(xy, dt, 200.0)
    exact = 4 * s**2 * tau * (lags - tau * (1 - np.exp(-lags / tau)))
    np.testing.assert_allclose(msd[lags < 50], exact[lags < 50], rtol=0.1)
    # the intercept absorbs the ballistic start: the slope gives D = s^2 tau, not less
    D, _ = diffusion_coefficient(lags, msd, fit_from=10 * tau, fit_to=100.0)
    assert pytest.approx(s**2 * tau, rel=0.1) == D


def test_frame_parts_add_up_and_follow_the_rod_axis():
    dt, n = 0.1, 2000
    t = np.arange(n) * dt
    theta = 0.3 + 0.0 * t
    u = np.array([math.cos(0.3), math.sin(0.3)])
    normal = np.array([-u[1], u[0]])
    rng = np.random.default_rng(4)
    # fast motion along the axis, slow across it
    along = np.cumsum(rng.normal(0, 1.0, n))
    across = np.cumsum(rng.normal(0, 0.1, n))
    xy = along[:, None] * u + across[:, None] * normal + 500.0
    lags, par, perp = frame_square_displacement(xy, theta, dt, 50.0)
    _, total = mean_square_displacement(xy, dt, 50.0)
    np.testing.assert_allclose(par + perp, total, rtol=1e-9)
    for j in (1, 10, 100):
        k = int(np.flatnonzero(np.isclose(lags, j * dt))[0])
        d = xy[j:] - xy[:-j]
        assert par[k] == pytest.approx(np.mean((d @ u) ** 2), rel=1e-8)
        assert perp[k] == pytest.approx(np.mean((d @ normal) ** 2), rel=1e-6)
    # head-tail symmetry: theta + pi describes the same rod
    _, par_flip, _ = frame_square_displacement(xy, theta + math.pi, dt, 50.0)
    np.testing.assert_allclose(par_flip, par, rtol=1e-9)


def test_rotational_msd_and_D_rot():
    dt = 0.01
    t = np.arange(1000) * dt
    lags, msd = rotational_square_displacement(0.1 + 2.0 * t, dt)  # free rotation
    np.testing.assert_allclose(msd, (2.0 * lags) ** 2, rtol=1e-9)
    rng = np.random.default_rng(5)
    D_rot = 0.05
    curves = [rotational_square_displacement(np.cumsum(rng.normal(0, math.sqrt(2 * D_rot * dt),
                                                                 5000)), dt, 10.0)
              for _ in range(16)]
    D, se = diffusion_coefficient(curves[0][0], np.array([m for _, m in curves]),
                                  fit_from=0.1, dim=1)
    assert abs(D - D_rot) < 4 * se
    assert se < 0.1 * D_rot


def test_non_gaussian_parameter_vanishes_for_brownian_and_is_minus_half_ballistic():
    rng = np.random.default_rng(6)
    _, a2 = non_gaussian_parameter(_brownian(rng, 20_000, 1.0, 0.1), 0.1, 10.0)
    assert np.all(np.abs(a2) < 0.1)
    t = np.arange(1000) * 0.1
    _, a2_ballistic = non_gaussian_parameter(np.column_stack([t, 2 * t]), 0.1, 10.0)
    np.testing.assert_allclose(a2_ballistic, -0.5, atol=1e-12)


def test_fit_window_and_errors():
    lags = np.arange(1, 11, dtype=float)
    D, se = diffusion_coefficient(lags, 4 * 0.3 * lags + 2.0, fit_from=3.0)
    assert pytest.approx(0.3) == D
    assert se == pytest.approx(0.0, abs=1e-12)
    assert all(math.isnan(x) for x in diffusion_coefficient(lags, lags, fit_from=10.0))
    with pytest.raises(ValueError, match="msd"):
        diffusion_coefficient(lags, np.ones(3), fit_from=1.0)
    with pytest.raises(ValueError, match="xy"):
        mean_square_displacement(np.ones((5, 3)), 0.1, 1.0)
    with pytest.raises(ValueError, match="sample_dt"):
        mean_square_displacement(np.ones((5, 2)), 0.0, 1.0)
    lags, msd = mean_square_displacement(np.ones((1, 2)), 0.1, 1.0)
    assert lags.size == msd.size == 0


def test_ensemble_diffusion_removes_the_speed_of_each_realization():
    """Runs that differ only in speed v (D_cm = D0 l v, D_rot = R0 v / l) give D0, R0."""
    rng = np.random.default_rng(7)
    D0, R0, l, dt = 0.2, 0.01, 10.0, 0.1
    speeds = rng.uniform(0.5, 2.0, 12)
    xy = [_brownian(rng, 20_000, D0 * l * v, dt) for v in speeds]
    theta = [np.cumsum(rng.normal(0, math.sqrt(2 * R0 * v / l * dt), 20_000)) for v in speeds]
    est = analysis_diffusion.ensemble_diffusion(xy, theta, dt, 1.0, 100.0, speeds=speeds,
                                                length=l)
    assert est.n == 12
    assert abs(est.D_cm - D0) < 4 * est.D_cm_se
    assert est.D_cm_se < 0.1 * D0
    assert abs(est.D_rot - R0) < 4 * est.D_rot_se
    assert est.D_rot_se < 0.1 * R0
    assert est.D_cm_early == pytest.approx(D0, rel=0.15)


def test_thermal_speed_is_equipartition_over_three_degrees_of_freedom():
    m, inertia = 2.0, 50.0
    vx, vy = np.array([1.0, 0.0]), np.array([0.0, 1.0])
    omega = np.array([0.2, 0.2])  # E = m/2 + I omega^2/2 = 1 + 1 = 2 at each sample
    assert analysis_diffusion.thermal_speed(vx, vy, omega, m, inertia) == pytest.approx(
        math.sqrt(2 * 2.0 / (3 * m)))
