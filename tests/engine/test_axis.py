"""The rod's axis between resyncs: it follows theta to rounding, however slowly it turns."""

import math

import pytest

from rodfall._kernels.verlet import AXIS_RESYNC, advance_axis, compensated_add, rotate_axis


@pytest.mark.parametrize("omega", [1e-12, 1e-9, 1e-3, 0.2])
def test_the_axis_follows_theta_between_resyncs_at_any_rate(omega):
    # steps of dt = 1e-6 at a constant omega, theta summed as the engine sums it; a resync
    # is due at step AXIS_RESYNC, so the last step before it shows the accumulated error
    dt, theta0 = 1e-6, 0.4743
    theta, comp = theta0, 0.0
    ux_ref, uy_ref, turned = math.cos(theta0), math.sin(theta0), 0.0
    for n in range(1, AXIS_RESYNC):
        d_theta = omega * dt
        theta, comp = compensated_add(theta, comp, d_theta)
        ux, uy, ux_ref, uy_ref, turned = advance_axis.py_func(
            ux_ref, uy_ref, turned, d_theta, theta, n, 1)
    exact = theta0 + omega * dt * (AXIS_RESYNC - 1)
    # the angle the axis points at, against theta: within a few roundings of u
    assert abs(math.atan2(uy, ux) - exact) < 4e-16
    assert abs(math.hypot(ux, uy) - 1.0) < 4e-16


def test_rotating_the_axis_step_by_step_loses_slow_turns():
    # exact 1's way: u rotated by each omega dt; at omega = 1e-11 every increment (1e-17 rad)
    # is below u's rounding and the axis does not move at all, while theta turns by 4e-14:
    # at a contact 3000 d from the center that is 1.2e-10 d, a tenth of an overlap
    dt, theta0, omega = 1e-6, 0.4743, 1e-11
    ux, uy = math.cos(theta0), math.sin(theta0)
    for _ in range(1, AXIS_RESYNC):
        ux, uy = rotate_axis.py_func(ux, uy, omega * dt)
    assert (ux, uy) == (math.cos(theta0), math.sin(theta0))
    assert omega * dt * (AXIS_RESYNC - 1) * 3000 > 1e-10


def test_a_resync_or_a_long_turn_sets_the_axis_from_theta():
    theta = 1.0
    for n, n_sub, turned in ((AXIS_RESYNC, 1, 0.0), (7, 5, 0.0), (7, 1, 2e-3)):
        ux, uy, ux_ref, uy_ref, left = advance_axis.py_func(0.0, 1.0, turned, 0.0, theta, n,
                                                            n_sub)
        assert (ux, uy) == (ux_ref, uy_ref) == (math.cos(theta), math.sin(theta))
        assert left == 0.0
