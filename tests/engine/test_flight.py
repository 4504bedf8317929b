"""The free-flight bound: no candidate is reached within the steps it allows."""

import math

import numpy as np
import pytest

from rodfall._kernels.flight import free_flight_steps, safe_free_steps


def _min_distance_along_flight(state, xy, K, dt, h, g, n_checks=3000):
    x, y, th, vx, vy, om = state
    t = np.unique(np.r_[np.linspace(0, K, n_checks).round(), K]) * dt
    cx = x + vx * t
    cy = y + vy * t - 0.5 * g * t**2
    ux, uy = np.cos(th + om * t), np.sin(th + om * t)
    best = np.inf
    for px, py in xy:
        dx, dy = px - cx, py - cy
        s = np.clip(dx * ux + dy * uy, -h, h)
        best = min(best, np.min(np.hypot(dx - s * ux, dy - s * uy)))
    return best


@pytest.mark.parametrize("r", [0.5, 0.75, 2.5])  # the contact distance d/2 + a
def test_no_obstacle_is_reached_within_the_allowed_steps(r):
    """Point obstacles (r = d/2) and disks of radius a = 0.25, 2 (r = d/2 + a)."""
    rng = np.random.default_rng(0)
    dt, g = 1e-6, 1.0
    allowed = []
    for _ in range(300):
        h = rng.choice([5.0, 15.0, 150.0])
        state = (0.0, 0.0, rng.uniform(0, 2 * math.pi), *rng.normal(0, 3, 2),
                 rng.normal(0, 3 / h))
        # obstacles near the rod: beside it, beyond its ends, at small and large gaps
        s = rng.uniform(-1.3 * h, 1.3 * h, 6)
        off = np.sign(rng.normal(size=6)) * (r + rng.exponential(0.05, 6))
        ux, uy = math.cos(state[2]), math.sin(state[2])
        xy = np.c_[s * ux - off * uy, s * uy + off * ux]
        xy = xy[[_min_distance_along_flight(state, [p], 0, dt, h, g) > r for p in xy]]
        K = free_flight_steps((*state[:2], ux, uy, *state[3:]), xy[:, 0].copy(),
                              xy[:, 1].copy(), len(xy), h, r, g, dt, 5.0)
        if K > 0:
            assert _min_distance_along_flight(state, xy, K, dt, h, g) > r
        allowed.append(K)
    assert np.mean(np.array(allowed) > 0) > 0.8


def test_the_line_bound_lets_a_rod_slide_along_its_axis_past_close_obstacles():
    """Tube regime: moving along the axis barely changes the distance to side obstacles."""
    dt, g, r, h = 1e-6, 0.0, 0.5, 150.0
    xy = np.array([[0.0, r + 1e-3], [40.0, -(r + 1e-3)]])
    K = free_flight_steps((0.0, 0.0, 1.0, 0.0, 10.0, 0.0, 0.0), xy[:, 0].copy(),
                          xy[:, 1].copy(), 2, h, r, g, dt, 5.0)
    generic = safe_free_steps(1e-3, 10.0, 0.0, h, g, dt)
    assert generic == 100  # a gap of 1e-3 closed at speed 10: 1e-4 time units
    assert 1000 * generic < K  # limited by the 5.0 margin instead: 5 / 10 = 0.5 time units
    assert _min_distance_along_flight((0, 0, 0, 10.0, 0, 0), xy, K, dt, h, g) > r
