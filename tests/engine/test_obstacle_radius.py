"""Obstacles of radius ``a`` (fixed disks): the contact distance is ``d/2 + a``, nothing else
changes (Moreno & Kob, J. Chem. Phys. 121, 380 (2004) study a rod among fixed disks)."""

import math

import numpy as np
import pytest

import rodfall
from rodfall._kernels.workspace import kernel_params
from rodfall.params import ParameterError, clamped_restitution
from rodfall.start import draw_start

from .scenes import center, obstacles


def test_default_is_point_obstacles_and_the_dict_form_is_unchanged():
    p = rodfall.Params(l=30.0, rho_l2=5.0)
    assert p.obstacle_radius == 0.0
    assert p.contact_radius == 0.5
    assert p.excluded_width == 1.0
    assert "obstacle_radius" not in p.to_dict()  # run ids hash this dict: they stay
    assert kernel_params(p, 10, "exact", 1).radius == 0.5 * p.d
    q = rodfall.Params(l=30.0, rho_l2=5.0, obstacle_radius=0.25)
    assert q.to_dict()["obstacle_radius"] == 0.25
    assert rodfall.Params.from_dict(q.to_dict()) == q
    assert kernel_params(q, 10, "exact", 1).radius == 0.75


@pytest.mark.parametrize("value", [-0.1, math.nan, math.inf, "big", True, 1e308])
def test_bad_radius_is_refused_naming_the_field(value):
    with pytest.raises(ParameterError, match=r"^obstacle_radius "):
        rodfall.Params(l=30.0, rho_l2=5.0, obstacle_radius=value)


def test_the_cut_counts_the_excluded_width_d_plus_2a():
    rodfall.Params(l=100.0, rho_l2=90.0)  # rho d l = 0.9
    with pytest.raises(ParameterError, match=r"rho \(d \+ 2a\) l <= 1.*rho_l2 <= 83.3"):
        rodfall.Params(l=100.0, rho_l2=90.0, obstacle_radius=0.1)  # rho (d + 2a) l = 1.08
    assert rodfall.Params(l=100.0, rho_l2=90.0, obstacle_radius=0.1, allow_dense=True)
    with pytest.raises(ParameterError, match=r"rho d l <= 1"):  # a = 0: the paper's message
        rodfall.Params(l=100.0, rho_l2=101.0)


@pytest.mark.parametrize("a", [0.0, 0.3, 2.0])
def test_rod_resting_flat_on_one_disk_sits_at_d_half_plus_a(a):
    p = rodfall.Params(l=10.0, rho_l2=0.01, obstacle_radius=a)
    x, y = center(p)
    xy = obstacles((x, y - p.contact_radius - 1e-3))
    traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, 0.0, 0.0, 0.0, 0.0),
                            T=2.0, sample_dt=1e-3)
    assert traj.trapped
    sag = p.m * p.g / p.k  # equilibrium overlap of the spring
    height = traj.final_state[1] - xy[0, 1]
    assert height == pytest.approx(0.5 * p.d + a - sag, abs=1e-3 * sag)
    assert traj.n_contacts.max() == 1


@pytest.mark.parametrize("a", [0.5, 3.0])
def test_restitution_is_the_same_against_a_disk(a):
    def drop(radius):
        p = rodfall.Params(l=30.0, rho_l2=0.01, g=0.0, obstacle_radius=radius)
        x, y = center(p)
        xy = obstacles((x, y - p.contact_radius - 1e-3))
        traj = rodfall.simulate(p, obstacles=xy, state=rodfall.State(x, y, 0.0, 0.0, -1.0, 0.0),
                                T=0.01, sample_dt=1e-4)
        return p, traj.final_state[4]

    p, vy_disk = drop(a)
    _, vy_point = drop(0.0)
    assert vy_disk == pytest.approx(vy_point, abs=1e-9)
    assert vy_disk == pytest.approx(clamped_restitution(p.k, p.m, p.eta),
                                    abs=0.5 * p.eta * p.dt / p.m)


# The free-flight bound with the contact distance d/2 + a: tests/engine/test_flight.py
# (test_no_obstacle_is_reached_within_the_allowed_steps, r = 0.75 and 2.5).


def test_random_start_keeps_every_disk_off_the_rod():
    p = rodfall.Params(l=30.0, rho_l2=10.0, obstacle_radius=0.4)
    field, state, _ = draw_start(p, seed=3)
    xy = field.xy
    s_q = rodfall.obstacles.closest_points(state.x, state.y, state.theta, 0.5 * p.l,
                                           xy - np.floor((xy - state.x + 0.5 * p.box) / p.box)
                                           * p.box)
    assert np.min(s_q[1]) > p.contact_radius
    traj = rodfall.simulate(p, seed=3, T=5.0)
    assert traj.stats["contact_episodes"] > 0


def test_disks_slow_a_falling_rod_like_denser_points():
    """Same field, larger disks: more contacts on the same fall."""
    runs = [rodfall.simulate(rodfall.Params(l=30.0, rho_l2=5.0, obstacle_radius=a), seed=2,
                             T=20.0) for a in (0.0, 1.0)]
    assert runs[1].stats["contact_episodes"] > runs[0].stats["contact_episodes"]
