"""Params: defaults, derived quantities against independent formulas, validation."""

import math

import numpy as np
import pytest

import rodfall
from rodfall.params import clamped_restitution, dashpot_coefficient, moment_of_inertia


def test_defaults_follow_the_paper():
    p = rodfall.Params(l=300.0, rho_l2=5.0)
    assert (p.d, p.m, p.g, p.k, p.eps, p.dt, p.mu) == (1.0, 1.0, 1.0, 5e8, 0.7, 1e-6, 0.0)
    assert p.box == 30000.0
    assert p.rho == pytest.approx(5.0 / 300.0**2)
    assert p.n_obstacles == round(p.rho * p.box**2) == 50000
    assert p.run_time == 5000.0
    assert rodfall.Params(l=10000.0, rho_l2=5.0).run_time == 10000.0
    assert rodfall.Params(l=30.0, rho_l2=5.0, T=600).run_time == 600.0
    assert p.k_t == pytest.approx(2 * p.k / 7)
    assert p.eta_t == pytest.approx(2 * p.eta / 7)


@pytest.mark.parametrize("l", [0.0, 1.0, 10.0, 300.0])
def test_moment_of_inertia_matches_area_integral(l):
    """I = m <r^2> over the uniform stadium, integrated numerically on a fine grid."""
    d = 1.0
    half = l / 2 + d / 2
    n = 2001
    xs = np.linspace(-half, half, n)
    ys = np.linspace(-d / 2, d / 2, 801)
    X, Y = np.meshgrid(xs, ys)
    inside = np.hypot(np.clip(np.abs(X) - l / 2, 0, None), Y) <= d / 2
    r2 = (X**2 + Y**2)[inside].mean()
    assert moment_of_inertia(l, d, 1.0) == pytest.approx(r2, rel=2e-3)


def test_params_inertia_is_the_capsule_integral_for_its_mass():
    """``Params.inertia`` against the area integral of a capsule, here of mass 2 and
    length 30 (independent of :func:`moment_of_inertia`)."""
    p = rodfall.Params(l=30.0, rho_l2=1.0, m=2.0)
    l, d = 30.0, 1.0
    # rectangle l x d plus a disk of diameter d split over the two ends (parallel axis)
    area = l * d + math.pi * d**2 / 4
    rect = l * d * (l**2 + d**2) / 12
    caps_disk = math.pi * d**2 / 4
    half_disk_com = 2 * d / (3 * math.pi)  # centroid of a half disk from its flat side
    caps = (caps_disk * (d**2 / 8) - caps_disk * half_disk_com**2
            + caps_disk * (l / 2 + half_disk_com) ** 2)
    assert p.inertia == pytest.approx(2.0 * (rect + caps) / area, rel=1e-12)


def test_moment_of_inertia_thin_rod_limit():
    assert moment_of_inertia(1e4, 1.0, 1.0) == pytest.approx(1e8 / 12, rel=1e-3)


def test_eta_gives_eps_for_the_unclamped_oscillator():
    """Unclamped damped oscillator: e = exp(-beta pi / w) with beta = eta/2m."""
    for eps in (0.1, 0.5, 0.7, 0.95):
        eta = dashpot_coefficient(eps, 5e8, 1.0)
        beta, w = eta / 2, math.sqrt(5e8 - (eta / 2) ** 2)
        assert math.exp(-beta * math.pi / w) == pytest.approx(eps, rel=1e-12)
    assert dashpot_coefficient(1.0, 5e8, 1.0) == 0.0


def test_clamped_restitution_value_of_the_paper():
    p = rodfall.Params(l=30.0, rho_l2=1.0)
    assert clamped_restitution(p.k, p.m, p.eta) == pytest.approx(0.7182, abs=1e-4)


@pytest.mark.parametrize(
    ("kwargs", "field"),
    [
        ({"l": -1.0}, "l"),
        ({"l": 0.0}, "l"),
        ({"rho_l2": 0.0}, "rho_l2"),
        ({"d": -1.0}, "d"),
        ({"g": -1.0}, "g"),
        ({"eps": 0.0}, "eps"),
        ({"eps": 1.5}, "eps"),
        ({"dt": 1e-4}, "dt"),
        ({"mu": -0.1}, "mu"),
        ({"rho_l2": 50.0}, "rho_l2"),
        ({"l": float("nan")}, "l"),
        ({"T": -5.0}, "T"),
        ({"k": 0.0}, "k"),
        ({"box_factor": 1.0}, "box_factor"),
    ],
)
def test_bad_parameters_are_refused_naming_the_field(kwargs, field):
    args = {"l": 30.0, "rho_l2": 5.0} | kwargs
    with pytest.raises(rodfall.ParameterError, match=rf"^{field} "):
        rodfall.Params(**args)


def test_overrides_and_zero_gravity_are_accepted():
    assert rodfall.Params(l=30.0, rho_l2=50.0, allow_dense=True).rho_l2 == 50.0
    assert rodfall.Params(l=30.0, rho_l2=5.0, dt=1e-4, force_dt=True).dt == 1e-4
    assert rodfall.Params(l=30.0, rho_l2=5.0, g=0.0).g == 0.0


def test_params_round_trip_through_dict():
    p = rodfall.Params(l=30.0, rho_l2=5.0, mu=0.3, T=10.0)
    assert rodfall.Params.from_dict(p.to_dict()) == p
    with pytest.raises(rodfall.ParameterError, match="unknown"):
        rodfall.Params.from_dict(p.to_dict() | {"bogus": 1})
