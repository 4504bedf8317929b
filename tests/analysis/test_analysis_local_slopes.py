"""Local log-log slopes against power laws, analytic log-derivatives and a Monte Carlo."""

import math

import numpy as np
import pytest

from rodfall.analysis import local_slopes


@pytest.mark.parametrize("exponent", [-3.0, -0.5, 0.5, 1.0, 5 / 3])
def test_power_laws_give_their_exponent_at_every_midpoint(exponent):
    x = np.geomspace(0.05, 500, 25)
    x_mid, slope, slope_se = local_slopes(x, -2.7 * x**exponent)  # sign ignored
    np.testing.assert_allclose(slope, exponent, rtol=0, atol=1e-12)
    np.testing.assert_allclose(x_mid, np.sqrt(x[:-1] * x[1:]), rtol=1e-15)
    assert x_mid.shape == slope.shape == slope_se.shape == (24,)
    assert np.all(np.isnan(slope_se))


def test_decreasing_x_gives_the_same_slopes():
    x = np.geomspace(0.05, 500, 9)
    y = x / (1 + x) ** 1.5
    up, down = local_slopes(x, y), local_slopes(x[::-1], y[::-1])
    np.testing.assert_allclose(down.slope, up.slope[::-1], rtol=1e-12)
    np.testing.assert_allclose(down.x_mid, up.x_mid[::-1], rtol=1e-15)


def _speed_like(x):
    """Rises as x (slope 1) then falls as x^-1/2: the two branches of the paper's Fig. 3."""
    return x / (1 + x) ** 1.5, 1 - 1.5 * x / (1 + x)  # value, d ln y / d ln x


@pytest.mark.parametrize("points", [13, 25, 49])
def test_curved_function_matches_its_log_derivative_to_second_order(points):
    # the secant in u = ln x is the tangent at the midpoint up to h^2 f'''/24
    x = np.geomspace(0.01, 100, points)
    x_mid, slope, _ = local_slopes(x, _speed_like(x)[0])
    h = math.log(x[1] / x[0])
    err = np.abs(slope - _speed_like(x_mid)[1])
    # f = ln y as a function of u has |f'''| <= 1.5 * max |d^2/du^2 (x/(1+x))| < 0.2
    assert err.max() < 0.2 * h**2 / 24 * 1.01
    assert err.max() > 0.0  # it is curved: the bound is not met by an exact identity


def test_error_of_curved_function_falls_as_step_squared():
    errs = []
    for points in (13, 25, 49, 97):  # the log-step halves each time
        x = np.geomspace(0.01, 100, points)
        x_mid, slope, _ = local_slopes(x, _speed_like(x)[0])
        errs.append(np.abs(slope - _speed_like(x_mid)[1]).max())
    ratios = np.array(errs[:-1]) / np.array(errs[1:])
    np.testing.assert_allclose(ratios, 4.0, rtol=0.05)


def test_cubic_log_curve_secant_error_is_exactly_h2_over_4():
    # ln y = u^3: secant (u_i^2 + u_i u_j + u_j^2) = 3 m^2 + h^2/4 at the midpoint m
    u = np.linspace(-2, 2, 11)
    x_mid, slope, _ = local_slopes(np.exp(u), np.exp(u**3))
    h = u[1] - u[0]
    np.testing.assert_allclose(slope - 3 * np.log(x_mid) ** 2, h**2 / 4, atol=1e-9)


def test_error_propagation_formula_and_monte_carlo():
    rng = np.random.default_rng(43)
    x = np.array([0.5, 1.0, 3.0, 4.0, 20.0])  # uneven steps
    y = 3.0 * x**0.8
    se = np.array([0.01, 0.03, 0.02, 0.05, 0.01]) * y
    _, slope, slope_se = local_slopes(x, y, se)
    lx = np.log(x)
    hand = np.hypot(se[:-1] / y[:-1], se[1:] / y[1:]) / np.diff(lx)
    np.testing.assert_allclose(slope_se, hand, rtol=1e-14)
    draws = y + se * rng.standard_normal((40000, x.size))
    mc = np.array([local_slopes(x, d).slope for d in draws])
    # the first-order error matches the scatter to its second-order term (~(se/y)^2)
    # and the Monte Carlo's own error, sqrt(1/(2 N)) = 0.35% of the spread
    np.testing.assert_allclose(mc.std(axis=0), slope_se, rtol=0.03)
    # and the mean is the slope less the second-order bias of ln: E ln(y + e) = ln y - rel^2/2
    rel2 = (se / y) ** 2
    expected = slope - np.diff(rel2) / 2 / np.diff(lx)
    assert np.all(np.abs(mc.mean(axis=0) - expected) < 5 * mc.std(axis=0) / math.sqrt(len(mc)))


def test_nan_points_make_only_their_two_slopes_nan():
    x = np.geomspace(1, 100, 6)
    y = x**2.0
    y[2] = np.nan
    se = 0.1 * x**2.0
    se[4] = np.nan
    _, slope, slope_se = local_slopes(x, y, se)
    assert np.isnan(slope[[1, 2]]).all()
    np.testing.assert_allclose(slope[[0, 3, 4]], 2.0)
    assert np.isnan(slope_se[[1, 2, 3, 4]]).all()
    assert np.isfinite(slope_se[0])


@pytest.mark.parametrize(("x", "y", "se", "match"), [
    ([1.0, 2.0], [1.0, 2.0, 3.0], None, "one shape"),
    ([[1.0, 2.0]], [[1.0, 2.0]], None, "1-d"),
    ([1.0], [1.0], None, "at least two"),
    ([0.0, 2.0], [1.0, 2.0], None, "x must be finite and > 0"),
    ([1.0, np.nan], [1.0, 2.0], None, "x must be finite"),
    ([1.0, 3.0, 2.0], [1.0, 2.0, 3.0], None, "x must be strictly monotonic"),
    ([1.0, 1.0], [1.0, 2.0], None, "x must be strictly monotonic"),
    ([1.0, 2.0], [0.0, 2.0], None, "y must be non-zero"),
    ([1.0, 2.0], [np.inf, 2.0], None, "y must be non-zero and finite"),
    ([1.0, 2.0], [1.0, 2.0], [0.1], "y_se must have the shape"),
    ([1.0, 2.0], [1.0, 2.0], [-0.1, 0.1], "y_se must be >= 0"),
])
def test_bad_input_is_refused_naming_the_argument(x, y, se, match):
    with pytest.raises(ValueError, match=match):
        local_slopes(x, y, se)
