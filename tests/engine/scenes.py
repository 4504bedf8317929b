"""Shared scenes and checks of the engine tests: a rod and obstacles placed by hand."""

import math

import numpy as np

import rodfall
from rodfall.trajectory import COLUMNS


def rod_point(x, y, theta, s, offset):
    """Point at axial coordinate ``s`` and perpendicular offset ``offset`` (left of u)."""
    ux, uy = math.cos(theta), math.sin(theta)
    return (x + s * ux - offset * uy, y + s * uy + offset * ux)


def kinetic_energy(traj, params):
    return 0.5 * params.m * (traj.vx**2 + traj.vy**2) + 0.5 * params.inertia * traj.omega**2


def center(params):
    c = 0.5 * params.box
    return c, c


def obstacles(*points):
    return np.array(points, dtype=float).reshape(-1, 2)


def assert_same_samples(exact, verlet, rtol=1e-9, columns=COLUMNS):
    """Same length, outcome and contact counts; columns within ``rtol`` of their scale."""
    assert len(exact) == len(verlet)
    assert exact.trapped == verlet.trapped
    np.testing.assert_array_equal(exact.n_contacts, verlet.n_contacts)
    for name in columns:
        a, b = getattr(exact, name), getattr(verlet, name)
        scale = max(np.max(np.abs(b)), 1.0)
        np.testing.assert_allclose(a, b, rtol=0, atol=rtol * scale, err_msg=name)


def cradle(theta=0.4, l=10.0):
    """A tilted rod just above two side obstacles and one at its lower end."""
    p = rodfall.Params(l=l, rho_l2=0.01)
    x, y = center(p)
    gap = 1e-6
    below = -(0.5 * p.d + gap)
    xy = obstacles(rod_point(x, y, theta, -l / 4, below), rod_point(x, y, theta, l / 4, below),
                   rod_point(x, y, theta, -l / 2 - 0.5 * p.d - gap, 0.0))
    return p, xy, rodfall.State(x, y, theta, 0.0, 0.0, 0.0)
