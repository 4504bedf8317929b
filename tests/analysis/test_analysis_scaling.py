"""Power-law slopes and the paper's scaled variables against hand computation."""

import math

import numpy as np
import pytest
import scipy.stats

from rodfall.analysis import (
    PAPER_SLOPES,
    power_law_slope,
    rho_d2,
    rho_d13_l53,
    rho_l2,
    scaled_fall_distance,
    scaled_speed_dense,
    scaled_speed_dilute,
    scaled_tau_rot,
    scaled_tau_rot_d,
    scaled_trap_distance,
)


@pytest.mark.parametrize("exponent", [-3.0, -0.5, 0.5, 1.0, 5 / 3])
def test_exact_power_laws_come_back_exact(exponent):
    x = np.geomspace(0.05, 500, 25)
    slope, se = power_law_slope(x, 2.7 * x**exponent)
    assert slope == pytest.approx(exponent, abs=1e-12)
    assert se < 1e-12
    weighted = power_law_slope(x, 2.7 * x**exponent, y_se=0.1 * 2.7 * x**exponent)
    assert weighted.slope == pytest.approx(exponent, abs=1e-12)
    # errors of 10% in y are 0.1 in ln y: se = 0.1 / sqrt(sum (ln x - mean ln x)^2)
    lx = np.log(x)
    assert weighted.se == pytest.approx(0.1 / math.sqrt(np.sum((lx - lx.mean()) ** 2)))


def test_range_selects_the_branch_and_nans_are_dropped():
    x = np.geomspace(0.05, 500, 25)
    y = np.where(x < 1, x**-0.5, x**1.0)  # the two branches of Fig. 3(b)
    y[3] = np.nan
    assert power_law_slope(x, y, x_range=(0.05, 1.0)).slope == pytest.approx(-0.5)
    assert power_law_slope(x, y, x_range=(1.0, 500)).slope == pytest.approx(1.0)
    with pytest.raises(ValueError, match="y > 0"):
        power_law_slope(x, -y)


def test_unweighted_se_matches_linregress_on_noisy_data():
    rng = np.random.default_rng(0)
    x = np.geomspace(1, 100, 12)
    y = x**1.3 * np.exp(rng.normal(0, 0.1, x.size))
    ref = scipy.stats.linregress(np.log(x), np.log(y))
    fit = power_law_slope(x, y)
    assert fit.slope == pytest.approx(ref.slope)
    assert fit.se == pytest.approx(ref.stderr)


def test_scaled_variables_match_hand_computation():
    v, l, d, g, rho, tau = 0.3, 300.0, 2.0, 4.0, 1e-4, 50.0
    assert rho_l2(rho, l) == pytest.approx(9.0)
    assert rho_d2(rho, d) == pytest.approx(4e-4)
    assert rho_d13_l53(rho, l, d) == pytest.approx(1e-4 * 2 ** (1 / 3) * 300 ** (5 / 3))
    assert scaled_speed_dilute(v, l, g) == pytest.approx(0.3 / math.sqrt(1200.0))
    assert scaled_speed_dense(v, l, d, g) == pytest.approx(
        0.3 * 2 ** (1 / 3) / (2.0 * 300 ** (5 / 6))
    )
    assert scaled_tau_rot(tau, l, g) == pytest.approx(50.0 * math.sqrt(4 / 300))
    assert scaled_tau_rot_d(tau, d, g) == pytest.approx(50.0 * math.sqrt(2.0))
    assert scaled_fall_distance(1e3, rho, l, d) == pytest.approx(1e3 * 1e-12 * 9e4 * 8.0)
    assert scaled_trap_distance(1e3, l, d) == pytest.approx(1e3 * 9e4 / 8.0)
    np.testing.assert_allclose(rho_l2([1e-4, 2e-4], l), [9.0, 18.0])


def test_paper_scaling_laws_collapse_in_the_scaled_variables():
    # v ~ sqrt(g / (rho l)) is a function of rho l^2 alone once divided by sqrt(g l)
    l = np.array([10.0, 100.0, 1000.0])[:, None]
    rl2 = np.geomspace(0.05, 0.5, 5)[None, :]
    rho = rl2 / l**2
    collapsed = scaled_speed_dilute(np.sqrt(1.0 / (rho * l)), l)
    np.testing.assert_allclose(collapsed, np.broadcast_to(rl2**-0.5, collapsed.shape))
    assert power_law_slope(rl2[0], collapsed[0]).slope == pytest.approx(
        PAPER_SLOPES["speed_dilute"]
    )
    # -<y_trap> ~ (rho^3 d^3 l^2)^-1: scaled by l^2 / d^3 it is (rho d^2)^-3
    trap = 1.0 / (rho**3 * l**2)
    np.testing.assert_allclose(scaled_trap_distance(trap, l), rho_d2(rho) ** -3.0)
