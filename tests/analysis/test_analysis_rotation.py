"""Orientational correlation and tau_rot against analytic and brute-force references."""

import math

import numpy as np
import pytest

from rodfall.analysis import (
    ensemble_orientation_correlation,
    lag_indices,
    lag_window,
    orientation_correlation,
    tau_rot,
)


def _random_walk(rng, n, dt, D_r):
    """Rotational diffusion: <cos 2 dtheta(t)> = exp(-4 D_r t) exactly."""
    return np.cumsum(rng.normal(0.0, math.sqrt(2 * D_r * dt), n)) + rng.uniform(0, math.pi)


def test_constant_omega_gives_cos_2_omega_t():
    dt, omega = 0.01, 0.3
    theta = 0.4 + omega * np.arange(20000) * dt
    lags, c = orientation_correlation(theta, dt, max_lag=100.0)
    np.testing.assert_allclose(c, np.cos(2 * omega * lags), atol=1e-10)
    assert lags[0] == dt
    assert lags[-1] == pytest.approx(100.0)


def test_estimator_equals_brute_force_all_pairs_average():
    rng = np.random.default_rng(1)
    theta = np.cumsum(rng.normal(0, 0.7, 60))
    lags, c = orientation_correlation(theta, 0.5, max_lag=59 * 0.5)
    assert round(lags[-1] / 0.5) == theta.size - 1  # the longest lag has a single origin
    for lag, value in zip(lags, c, strict=True):
        j = round(lag / 0.5)
        pairs = [math.cos(2 * (theta[i + j] - theta[i])) for i in range(theta.size - j)]
        assert value == pytest.approx(np.mean(pairs), abs=1e-12)
    default_lags, default_c = orientation_correlation(theta, 0.5)
    np.testing.assert_array_equal(default_lags, lags[:-1])  # canonical grid only
    np.testing.assert_allclose(default_c, c[:-1], atol=1e-14)


def test_lag_grid_is_canonical_so_short_runs_give_a_prefix():
    long = lag_indices(10**6, max_index=250000)
    short = lag_indices(300, max_index=250000)
    assert long[-1] == 250000
    assert np.all(np.diff(long) > 0)
    np.testing.assert_array_equal(short, long[: short.size])
    assert short[-1] <= 299
    assert 40 <= long.size <= 70
    assert lag_window(300.0) == 2500.0
    assert lag_window(10000.0) == 5000.0


def test_rotational_random_walk_recovers_exp_decay_and_tau():
    D_r, dt, n = 0.25, 0.02, 50000  # tau_rot = 1 / (4 D_r) = 1
    rng = np.random.default_rng(7)
    ens = ensemble_orientation_correlation(
        [orientation_correlation(_random_walk(rng, n, dt, D_r), dt, 50.0) for _ in range(32)]
    )
    assert np.all(ens.n == 32)
    early = ens.lags <= 3.0
    z = (ens.C[early] - np.exp(-4 * D_r * ens.lags[early])) / ens.se[early]
    assert np.all(np.abs(z) < 4.0)
    tr = tau_rot(ens.lags, ens.C, ens.se)
    assert tr.reason == ""
    assert 0 < tr.err < 0.02
    assert abs(tr.tau - 1.0) < 3 * tr.err


def test_tau_rot_error_matches_scatter_over_independent_ensembles():
    D_r, dt, n = 0.25, 0.05, 20000
    rng = np.random.default_rng(11)
    z = []
    for _ in range(10):
        runs = [_random_walk(rng, n, dt, D_r) for _ in range(16)]
        ens = ensemble_orientation_correlation([orientation_correlation(r, dt, 20.0) for r in runs])
        tr = tau_rot(ens.lags, ens.C, ens.se)
        z.append((tr.tau - 1.0) / tr.err)
    assert np.all(np.abs(z) < 3.5)
    assert 0.5 < np.std(z) < 1.6


def test_tau_rot_interpolation_is_exact_for_an_exponential():
    lags = lag_indices(10**5, 10**5) * 0.01
    tr = tau_rot(lags, np.exp(-lags / 3.7))
    assert tr.tau == pytest.approx(3.7, rel=1e-12)
    assert math.isnan(tr.err)
    assert tr.reason == ""


def test_tau_rot_error_is_se_over_slope_and_first_lag_bracket_uses_c0_1():
    lags, c, se = np.array([1.0, 2.0, 3.0]), np.array([0.9, 0.5, 0.1]), np.full(3, 0.02)
    tr = tau_rot(lags, c, se)  # ln C is linear between (2, 0.5) and (3, 0.1)
    frac = math.log(0.5 * math.e) / math.log(5.0)
    assert tr.tau == pytest.approx(2 + frac)
    assert tr.err == pytest.approx(0.02 / 0.4)
    early = tau_rot([1.0, 2.0], [0.1, 0.05])
    assert early.tau == pytest.approx(1.0 / math.log(10.0))


def test_no_crossing_within_the_window_gives_nan_and_a_reason():
    lags = lag_indices(10**4, 10**4) * 1.0
    tr = tau_rot(lags, np.exp(-lags / 5000.0), max_lag=2500.0)
    assert math.isnan(tr.tau)
    assert math.isnan(tr.err)
    assert "above 1/e" in tr.reason
    assert "window 2500" in tr.reason
    assert tau_rot(lags, np.exp(-lags / 50.0), max_lag=2500.0).tau == pytest.approx(50.0)
    empty = tau_rot([1.0, 2.0], [np.nan, np.nan])
    assert math.isnan(empty.tau)
    assert empty.reason


def test_ensemble_averages_each_lag_over_the_realizations_that_reach_it():
    a = (np.array([0.1, 0.2, 0.3]), np.array([0.9, 0.8, 0.7]))
    b = (np.array([0.1, 0.2]), np.array([0.7, 0.6]))
    ens = ensemble_orientation_correlation([a, b])
    np.testing.assert_allclose(ens.lags, [0.1, 0.2, 0.3])
    np.testing.assert_allclose(ens.C, [0.8, 0.7, 0.7])
    assert list(ens.n) == [2, 2, 1]
    np.testing.assert_allclose(ens.se[:2], 0.1)
    assert math.isnan(ens.se[2])


def test_half_a_million_samples_give_every_lag_up_to_the_window():
    """(Its speed is measured in benchmarks/bench_analysis.py, not asserted here.)"""
    theta = np.cumsum(np.random.default_rng(0).normal(0, 0.01, 500_000))
    lags, c = orientation_correlation(theta, 0.01, 2500.0)
    assert lags[-1] == pytest.approx(2500.0)
    assert np.all(np.abs(c) <= 1 + 1e-12)
