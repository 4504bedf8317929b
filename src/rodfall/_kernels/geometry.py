"""Rod geometry: the closest point of the center line to an obstacle."""

from . import jit


@jit
def closest_point(dx, dy, ux, uy, half_length):
    """Closest center-line point to an obstacle at ``(dx, dy)`` from the rod center.

    ``(ux, uy)`` is the unit axis. Returns ``(s, nx, ny, q2)``: the axial coordinate
    ``s`` in ``[-l/2, l/2]``, the vector from that point to the obstacle (``q u_n``),
    and its squared length ``q^2``.
    """
    s = dx * ux + dy * uy
    if s > half_length:
        s = half_length
    elif s < -half_length:
        s = -half_length
    nx = dx - s * ux
    ny = dy - s * uy
    return s, nx, ny, nx * nx + ny * ny


@jit
def segment_distance_sq(dx, dy, ux, uy, half_length):
    """Squared distance ``q^2`` from ``(dx, dy)`` (relative to the center) to the center line."""
    return closest_point(dx, dy, ux, uy, half_length)[3]
