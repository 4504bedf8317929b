"""Contact force and torque on the rod from one obstacle (the sum over obstacles is in
:func:`rodfall._kernels.stepping.integrate_steps`)."""

import math

from . import jit
from .contact import normal_force_magnitude, tangential_force

#: Status codes shared by the kernels.
STATUS_RUNNING = 0
STATUS_TRAPPED = 1
STATUS_NONFINITE = 2
STATUS_PENETRATED = 3
STATUS_HISTORY_FULL = 4
#: An overlap beyond d/4 (q < d/4) means the contact is not resolved (dt too large or
#: an impact too fast); physical overlaps stay below ~v sqrt(m/k), about 1e-4 d.
PENETRATION_Q2 = 0.25


@jit
def pair_geometry(dx, dy, ux, uy, half_length):
    """Closest center-line point to an obstacle at ``(dx, dy)`` from the rod center.

    Returns ``(s, nx, ny, q2)``: axial coordinate, the vector from that point to the
    obstacle (``q u_n``), and its squared length ``q^2``.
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
def pair_normal_force(s, nx, ny, q2, ux, uy, vx, vy, om, radius, k, eta):
    """Normal force of one overlapping obstacle (paper Eq. 3).

    ``F = -max(0, k delta + eta v_n) u_n`` with ``delta = d/2 - q`` and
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
def _history_slot(hist_id, n_hist, obstacle):
    for i in range(n_hist):
        if hist_id[i] == obstacle:
            return i
    return -1


@jit
def pair_friction_force(obstacle, s, unx, uny, q, f_n, ux, uy, vx, vy, om,
                        k_t, eta_t, mu, dt, hist_id, hist_xi, hist_seen, n_hist, stamp):
    """Cundall-Strack tangential force of one overlapping obstacle (End Matter).

    The spring ``xi`` is a scalar along ``u_t = e_z x u_n``: in 2D the tangent is
    one-dimensional, so this is the magnitude-preserving re-projection onto the
    current tangent. ``xi`` grows by ``v_t dt`` each step, where ``v_t`` is the
    tangential velocity of the rod's material point at the obstacle (lever arm
    ``s u + q u_n``, which also gives the force its torque). Histories are keyed by
    obstacle id in ``hist_*``; a new contact starts from ``xi = 0``.

    Returns ``(fx, fy, torque, n_hist, ok)``; ``ok`` is False when the history is full.
    """
    slot = _history_slot(hist_id, n_hist, obstacle)
    if slot < 0:
        if n_hist == hist_id.shape[0]:
            return 0.0, 0.0, 0.0, n_hist, False
        slot = n_hist
        hist_id[slot] = obstacle
        hist_xi[slot] = 0.0
        n_hist += 1
    v_t = -(vx - om * s * uy) * uny + (vy + om * s * ux) * unx + om * q
    f_t, xi = tangential_force(hist_xi[slot] + v_t * dt, v_t, f_n, k_t, eta_t, mu)
    hist_xi[slot] = xi
    hist_seen[slot] = stamp
    return -f_t * uny, f_t * unx, f_t * (s * (ux * unx + uy * uny) + q), n_hist, True


@jit
def drop_separated(hist_id, hist_xi, hist_seen, n_hist, stamp):
    """Forget the springs of obstacles not touched at step ``stamp``; returns the new count."""
    kept = 0
    for i in range(n_hist):
        if hist_seen[i] == stamp:
            hist_id[kept] = hist_id[i]
            hist_xi[kept] = hist_xi[i]
            hist_seen[kept] = stamp
            kept += 1
    return kept
