"""The normal contact law between the rod and one fixed point obstacle (paper Eq. 3).

Sign conventions: ``u_n`` is the unit vector from the rod's center line toward the
obstacle, ``delta = d/2 - q`` the overlap, ``v_n`` the velocity of the center-line
point at ``s`` along ``u_n`` (positive when approaching). The normal force on the rod
is ``-F_n u_n`` with ``F_n = max(0, k delta + eta v_n)``.
"""

import math

from . import jit
from .geometry import closest_point

#: An overlap beyond half the contact distance (q < (d/2 + a)/2, d/4 for points) means the
#: contact is not resolved (dt too large or an impact too fast); physical overlaps stay
#: below ~v sqrt(m/k), about 1e-4 d.
PENETRATION_Q2 = 0.25


@jit
def normal_force_magnitude(delta, v_n, k, eta):
    """Clamped spring-dashpot ``F_n = max(0, k delta + eta v_n)`` (paper Eq. 3)."""
    f = k * delta + eta * v_n
    return f if f > 0.0 else 0.0


@jit
def pair_normal_force(s, nx, ny, q2, ux, uy, vx, vy, om, radius, k, eta):
    """Normal force of one overlapping obstacle.

    ``(s, nx, ny, q2)`` is its closest point (:func:`~.geometry.closest_point`),
    ``v_n = (v + omega e_z x (s u)) . u_n``. Returns
    ``(f_n, unx, uny, q, v_n, fx, fy, torque)`` with ``torque = (s u x F)_z``.
    """
    q = math.sqrt(q2)
    unx = nx / q
    uny = ny / q
    v_n = (vx - om * s * uy) * unx + (vy + om * s * ux) * uny
    f_n = normal_force_magnitude(radius - q, v_n, k, eta)
    return f_n, unx, uny, q, v_n, -f_n * unx, -f_n * uny, -f_n * s * (ux * uny - uy * unx)


@jit
def exit_contact(rod, p, lists):
    """``(overlap, v_n)`` of the deepest contact past the guard (``q^2 <
    PENETRATION_Q2 r^2``) in the state record ``rod``, among its ``rod.n_near`` near
    obstacles (:class:`~.records.NeighbourLists`); ``(0, 0)`` if none. Taken from the
    state a run stopped in (``STATUS_PENETRATED``), the same whichever kernel took its
    last step."""
    r = p.radius
    overlap = v_n = 0.0
    for j in range(rod.n_near):
        s, nx, ny, q2 = closest_point(lists.near_x[j] - rod.x, lists.near_y[j] - rod.y,
                                      rod.ux, rod.uy, p.half_length)
        if q2 < PENETRATION_Q2 * (r * r) and r - math.sqrt(q2) > overlap:
            q, v = pair_normal_force(
                s, nx, ny, q2, rod.ux, rod.uy, rod.vx, rod.vy, rod.omega, r, p.k, p.eta)[3:5]
            overlap, v_n = r - q, v
    return overlap, v_n
