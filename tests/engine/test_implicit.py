"""The backward-Euler contact step of the fast method, checked on single contacts."""

import itertools
import math

import numpy as np
import pytest

import rodfall
from rodfall._kernels.geometry import closest_point
from rodfall._kernels.implicit import implicit_contact_kick, overlap_curvature
from rodfall._kernels.records import CONTACT
from rodfall._kernels.sustained import MAX_CONTACTS

P = rodfall.Params(l=30.0, rho_l2=1.0)
M, INERTIA, G, K, ETA = P.m, P.inertia, P.g, P.k, P.eta


def _rows(*contacts):
    con = np.zeros(MAX_CONTACTS, dtype=CONTACT)
    for i, row in enumerate(contacts):  # the frictionless columns; the rest stay zero
        for name, value in zip(("gx", "gy", "gtheta", "f_n", "kappa"), row, strict=True):
            con[i][name] = value
    return con, len(contacts)


def _kick(con, n, v, h):
    fx = -sum(con[i]["f_n"] * con[i]["gx"] for i in range(n))
    fy = -sum(con[i]["f_n"] * con[i]["gy"] for i in range(n))
    tau = -sum(con[i]["f_n"] * con[i]["gtheta"] for i in range(n))
    return np.array(implicit_contact_kick(con, n, (fx, fy, tau), tuple(v), M, INERTIA, G, K,
                                          ETA, h))


@pytest.mark.parametrize("h", [1e-6, 1e-4, 1e-2])
def test_a_rod_resting_on_a_slope_accelerates_along_it_exactly(h):
    """Normal force m g cos(a) balances the normal pull: no normal velocity change, and
    the free direction moves as in velocity Verlet (exact under the constant force)."""
    a = math.radians(25)
    normal = (-math.sin(a), -math.cos(a))  # from the rod to the obstacle below it
    con, n = _rows((*normal, 0.0, M * G * math.cos(a), 0.0))
    v = np.array([0.3 * math.cos(a), -0.3 * math.sin(a), 0.0])  # sliding down the slope
    dv = _kick(con, n, v, h)
    along = np.array([math.cos(a), -math.sin(a), 0.0])
    assert dv[:3] @ along == pytest.approx(G * math.sin(a) * h, rel=1e-12)
    assert abs(dv[:2] @ np.array(normal)) < 1e-12 * G * h
    # position change h (v' - lag): exact uniform acceleration along the slope
    shift = h * (v + dv[:3] - dv[3:])
    assert shift @ along == pytest.approx(0.3 * h + 0.5 * G * math.sin(a) * h**2, rel=1e-12)
    assert abs(shift[:2] @ np.array(normal)) < 1e-12 * h


def test_a_stiff_contact_relaxes_without_ringing_at_any_step():
    """L-stability: with omega h = 450 an overlap three times the static one relaxes to
    the static force by ~1e3 per step, without ringing."""
    h = 1e-2
    normal = np.array([0.0, -1.0])
    delta, v = 3 * M * G / K, np.zeros(3)
    errors = []
    for _ in range(6):
        v_n = normal @ v[:2]
        f = K * delta + ETA * v_n
        con, n = _rows((*normal, 0.0, f, 0.0))
        dv = _kick(con, n, v, h)
        v = v + dv[:3]
        delta += h * (normal @ (v[:2] - dv[3:5]))
        errors.append(K * delta + ETA * (normal @ v[:2]) - M * G)
    assert abs(errors[0]) < 1e-4 * M * G
    assert abs(errors[2]) < 1e-6 * M * G
    assert abs(errors[-1]) < 1e-12 * M * G
    assert all(abs(b) <= abs(a) for a, b in itertools.pairwise(errors))


def test_a_contact_that_would_pull_is_released_to_free_fall():
    """Moving away faster than the spring can follow: the contact opens, gravity only."""
    h = 1e-3
    con, n = _rows((0.0, -1.0, 0.0, 0.5 * M * G, 0.0))
    v = np.array([0.1, 0.2, 0.01])  # upward, away from the obstacle below
    dv = _kick(con, n, v, h)
    np.testing.assert_allclose(dv[:3], [0.0, -G * h, 0.0], atol=1e-15)
    np.testing.assert_allclose(dv[3:], 0.5 * dv[:3], atol=1e-15)  # free: VV positions


def test_overlap_curvature_is_the_second_derivative_along_free_motion():
    rng = np.random.default_rng(3)
    h = 15.0
    for trial in range(40):
        th = rng.uniform(0, 2 * math.pi)
        vx, vy = rng.normal(0, 3, 2)
        om = rng.normal(0, 0.3)
        s0 = (h + 0.3) * rng.choice([-1, 1]) if trial % 2 else rng.uniform(-0.9 * h, 0.9 * h)
        ux, uy = math.cos(th), math.sin(th)
        side = 0.49 * rng.choice([-1, 1])
        ox, oy = s0 * ux - side * uy, s0 * uy + side * ux

        def q(t, ox=ox, oy=oy, vx=vx, vy=vy, th=th, om=om):
            return math.sqrt(closest_point(ox - vx * t, oy - vy * t, math.cos(th + om * t),
                                           math.sin(th + om * t), h)[3])

        e = 1e-4
        fd = -(q(e) - 2 * q(0) + q(-e)) / e**2
        s, nx, ny, q2 = closest_point(ox, oy, ux, uy, h)
        qq = math.sqrt(q2)
        unx, uny = nx / qq, ny / qq
        kappa = overlap_curvature(s, unx, uny, qq, ux * uny - uy * unx, ux, uy, vx, vy, om, h)
        assert kappa == pytest.approx(fd, rel=1e-4, abs=1e-5)
