"""Rod geometry: the closest point of the center line to an obstacle."""

import math

from . import jit


@jit
def closest_axial_coordinate(dx, dy, ux, uy, half_length):
    """Axial coordinate ``s`` in ``[-l/2, l/2]`` of the center-line point nearest to ``(dx, dy)``.

    ``(dx, dy)`` is the obstacle relative to the rod center, ``(ux, uy)`` the unit axis.
    """
    s = dx * ux + dy * uy
    if s > half_length:
        return half_length
    if s < -half_length:
        return -half_length
    return s


@jit
def segment_distance_sq(dx, dy, ux, uy, half_length):
    """Squared distance ``q^2`` from ``(dx, dy)`` (relative to the center) to the center line."""
    s = closest_axial_coordinate(dx, dy, ux, uy, half_length)
    nx = dx - s * ux
    ny = dy - s * uy
    return nx * nx + ny * ny


@jit
def safe_free_steps(gap, speed, omega_abs, half_length, g, dt):
    """Largest number of steps ``K`` during which free flight cannot close ``gap``.

    No point of the center line moves farther than
    ``D(t) = (|v| + (l/2)|omega|) t + g t^2 / 2`` in time ``t``, so no contact can
    start while ``D(K dt) < gap`` (conservative advancement).
    """
    if gap <= 0.0:
        return 0
    a = speed + half_length * omega_abs
    denominator = a + math.sqrt(a * a + 2.0 * g * gap)
    if denominator * 4e18 * dt <= 2.0 * gap:
        return 4_000_000_000_000_000_000
    return math.floor(2.0 * gap / denominator / dt)
