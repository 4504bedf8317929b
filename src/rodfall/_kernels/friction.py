"""Cundall-Strack friction (End Matter): the tangential spring of each touching obstacle.

Each obstacle in contact has a spring elongation ``xi`` along ``u_t = e_z x u_n``, kept
in a small history keyed by obstacle id (``hist_id, hist_xi, hist_seen``); a new contact
starts from ``xi = 0`` and a spring is forgotten when its obstacle no longer touches.
"""

from . import jit


@jit
def tangential_force(xi, v_t, f_n, k_t, eta_t, mu):
    """Cundall-Strack tangential force with a Coulomb cap.

    Parameters
    ----------
    xi : float
        Tangential spring elongation along ``u_t`` after this step's increment.
    v_t : float
        Tangential velocity of the rod's material point at the obstacle, along ``u_t``.
    f_n : float
        Normal force magnitude (>= 0).

    Returns
    -------
    (f_t, xi) : the force along ``u_t`` and the spring, reset on sliding so that
        ``-k_t xi - eta_t v_t`` equals the capped force (the usual Cundall-Strack
        practice: the spring holds what the Coulomb cap lets it hold).
    """
    f_t = -k_t * xi - eta_t * v_t
    cap = mu * f_n
    if f_t > cap:
        f_t = cap
        xi = -(f_t + eta_t * v_t) / k_t
    elif f_t < -cap:
        f_t = -cap
        xi = -(f_t + eta_t * v_t) / k_t
    return f_t, xi


@jit
def history_slot(hist_id, n_hist, obstacle):
    """The slot of ``obstacle``'s spring in ``hist_id[:n_hist]``, or ``n_hist`` if none."""
    slot = 0
    while slot < n_hist and hist_id[slot] != obstacle:
        slot += 1
    return slot


@jit(inline="always")
def pair_friction_force(xi, geometry, motion, p, dt):
    """Tangential force of one overlapping obstacle over a step of length ``dt``.

    ``geometry = (s, unx, uny, q, f_n)``: the contact's axial coordinate, normal,
    distance and normal force; ``motion = (ux, uy, vx, vy, omega)``; ``p`` the
    run's constants (``k_t, eta_t, mu``).

    The spring ``xi`` (before the step) is a scalar along ``u_t``: in 2D the tangent is
    one-dimensional, so this is the magnitude-preserving re-projection onto the current
    tangent. ``xi`` grows by ``v_t dt``, where ``v_t`` is the tangential velocity of the
    rod's material point at the obstacle (lever arm ``s u + q u_n``, which also gives
    the force its torque).

    Returns ``(fx, fy, torque, f_t, xi)``: the force on the rod, its torque, the force
    along ``u_t`` and the spring after the step.
    """
    s, unx, uny, q, f_n = geometry
    ux, uy, vx, vy, om = motion
    v_t = -(vx - om * s * uy) * uny + (vy + om * s * ux) * unx + om * q
    f_t, xi = tangential_force(xi + v_t * dt, v_t, f_n, p.k_t, p.eta_t, p.mu)
    return -f_t * uny, f_t * unx, f_t * (s * (ux * unx + uy * uny) + q), f_t, xi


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
