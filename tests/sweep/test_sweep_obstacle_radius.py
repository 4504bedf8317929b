"""Campaigns with obstacles of radius a, and the needle-gas preset."""

import math

from rodfall.params import moment_of_inertia
from rodfall.sweep import load_spec, parse_spec


def _spec(**extra):
    return parse_spec({"sweep": {"l": [100], "rho_l2": [50, 90], "realizations": 1,
                                 "seed": 1, "T": 1, **extra}})


def test_obstacle_radius_is_a_campaign_key_and_the_cut_counts_d_plus_2a():
    points = _spec()
    assert len(points.conditions()) == 2
    assert not points.cut()
    disks = _spec(obstacle_radius=0.1)  # rho (d + 2a) l = 0.6 and 1.08
    assert [c.rho_l2 for c in disks.cut()] == [90.0]
    p = disks.params(disks.conditions()[0])
    assert p.obstacle_radius == 0.1
    assert p.contact_radius == 0.6
    assert _spec(obstacle_radius=0.1, allow_dense=True).cut() == []


def test_needle_gas_preset_is_elastic_without_gravity_up_to_the_cut():
    spec = load_spec("needle-gas")
    p = spec.params(spec.conditions()[-1])
    assert p.g == 0.0
    assert p.eps == 1.0
    assert p.l == 1000.0
    assert math.isclose(p.rho * p.d * p.l, 1.0)
    assert not spec.cut()
    assert spec.conditions()[0].rho_l2 == 1.0
    assert math.isclose(spec.omega_std, math.sqrt(1.0 / moment_of_inertia(1000.0, 1.0, 1.0)))
    assert spec.store_dt * 100 == spec.T / 4  # MSD lags up to T/4 on stored samples
