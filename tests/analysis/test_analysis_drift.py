"""Descent speed and the 70% plateau rule against hand-made trajectories."""

import math

import numpy as np
import pytest

from rodfall.analysis import (
    cumulative_descent_speed,
    ensemble_descent_speed,
    plateau_speed,
    required_untrapped,
)


def test_constant_velocity_gives_exact_vbar():
    t = np.arange(101) * 0.1
    vbar = cumulative_descent_speed(t, 7.0 - 0.3 * t)
    assert math.isnan(vbar[0])
    np.testing.assert_allclose(vbar[1:], -0.3, rtol=1e-12)


def test_uniform_acceleration_gives_v0_minus_half_gt():
    t = np.arange(1, 2001) * 0.5
    t = np.concatenate([[0.0], t])
    v0, g = np.array([[0.2], [-1.0]]), 1.0
    y = 3.0 + v0 * t - 0.5 * g * t**2
    vbar = cumulative_descent_speed(t, y)
    np.testing.assert_allclose(vbar[:, 1:], v0 - 0.5 * g * t[1:], rtol=1e-12, atol=1e-12)


def _three_runs():
    t = np.arange(0, 11.0)
    v = np.array([-1.0, -2.0, -3.0])
    y = 10.0 + v[:, None] * t[None, :]
    y[2, t > 5] = np.nan  # run 2 traps at t = 5 and its samples end there
    return t, y, np.array([np.nan, np.nan, 5.0])


def test_trapped_run_leaves_untrap_average_and_is_held_in_all_average():
    t, y, t_trap = _three_runs()
    ens = ensemble_descent_speed(t, y, t_trap)
    before, after = (t > 0) & (t < 5), t > 5
    np.testing.assert_allclose(ens.mean_untrap[before], -2.0)
    np.testing.assert_allclose(ens.mean_untrap[t >= 5], -1.5)
    assert list(ens.n_untrap) == [0, 3, 3, 3, 3, 2, 2, 2, 2, 2, 2]
    np.testing.assert_allclose(ens.se_untrap[before], 1.0 / math.sqrt(3))
    # "all": v_y = 0 after trapping, so run 2 contributes y_trap / t = -15 / t
    np.testing.assert_allclose(ens.mean_all[after], (-1 - 2 - 15 / t[after]) / 3)
    np.testing.assert_allclose(ens.mean_all[t == 5], -2.0)
    assert np.all(ens.n_all[1:] == 3)
    explicit = ensemble_descent_speed(t, y, t_trap, y_trap=[np.nan, np.nan, -15.0])
    np.testing.assert_allclose(explicit.mean_all[1:], ens.mean_all[1:])


def test_untrapped_run_without_data_is_left_out_of_both_averages():
    t, y, t_trap = _three_runs()
    y[0, t > 8] = np.nan
    ens = ensemble_descent_speed(t, y, t_trap)
    assert ens.n_untrap[-1] == 1
    assert ens.n_all[-1] == 2
    assert math.isnan(ens.se_untrap[-1])
    assert math.isnan(ens.mean_untrap[0])
    assert ens.n_all[0] == 0


def test_required_untrapped_is_23_of_32_without_rounding_slips():
    assert required_untrapped(32) == 23
    assert required_untrapped(33) == 24
    assert required_untrapped(10) == 7
    assert required_untrapped(32, 1.0) == 32
    with pytest.raises(ValueError, match=r"fraction must be in \(0, 1\]"):
        required_untrapped(32, 0.0)


def _ensemble(t_trap, t_end=6000.0):
    rng = np.random.default_rng(3)
    t = np.arange(0, t_end + 1)
    v = -rng.uniform(0.5, 1.5, t_trap.size)
    y = v[:, None] * t[None, :]
    for r in np.flatnonzero(np.isfinite(t_trap)):
        y[r, t > t_trap[r]] = np.nan
    return t, y, v


def test_plateau_never_trapped_uses_t_max():
    t_trap = np.full(32, np.nan)
    t, y, v = _ensemble(t_trap)
    p = plateau_speed(t, y, t_trap)
    assert (p.t, p.n) == (5000.0, 32)
    assert p.speed == pytest.approx(-v.mean(), rel=1e-12)
    assert p.se == pytest.approx(v.std(ddof=1) / math.sqrt(32), rel=1e-10)


def test_plateau_ten_of_32_trapped_early_stops_before_the_tenth_trap():
    t_trap = np.full(32, np.nan)
    t_trap[:10] = 100.5 + 10.0 * np.arange(10)  # 10th trap at 190.5
    t, y, v = _ensemble(t_trap)
    p = plateau_speed(t, y, t_trap)
    assert (p.t, p.n) == (190.0, 23)  # 9 trapped by then, 23 untrapped
    assert p.speed == pytest.approx(-v[9:].mean(), rel=1e-12)
    t_trap[9] = 190.0  # a trap exactly on the grid: the rod is trapped at t = 190
    assert plateau_speed(t, y, t_trap).t == 189.0
    t_trap[9] = np.nan  # only 9 traps: 23 remain untrapped to the end
    t, y, _ = _ensemble(t_trap)
    assert plateau_speed(t, y, t_trap)[2:] == (5000.0, 23)
    y[9, t > 4000] = np.nan  # an untrapped run without data there still counts as untrapped
    assert plateau_speed(t, y, t_trap)[2:] == (5000.0, 22)


def test_plateau_fewer_than_70_percent_from_the_start_gives_nan():
    t_trap = np.full(32, np.nan)
    t_trap[:10] = 0.5  # trapped before the first positive sample time
    t, y, _ = _ensemble(t_trap, t_end=100.0)
    p = plateau_speed(t, y, t_trap)
    assert math.isnan(p.speed)
    assert math.isnan(p.se)
    assert math.isnan(p.t)
    assert p.n == 0


def test_plateau_of_accelerating_runs_is_vbar_at_the_chosen_time():
    t = np.arange(0, 301) * 0.5
    t_trap = np.full(32, np.nan)
    t_trap[:12] = np.linspace(20.2, 40.2, 12)  # 10th trap at ~36.56
    y = -0.5 * 0.1 * t[None, :] ** 2 * np.ones((32, 1))
    p = plateau_speed(t, y, t_trap, t_max=100.0)
    assert p.t == 36.5
    assert p.n == 23
    assert p.speed == pytest.approx(0.05 * 36.5, rel=1e-12)
    assert p.se == pytest.approx(0.0, abs=1e-12)
