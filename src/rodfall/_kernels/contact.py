"""Contact forces between the rod and one fixed point obstacle.

Sign conventions: ``u_n`` is the unit vector from the rod's center line toward the
obstacle, ``delta = d/2 - q`` the overlap, ``v_n`` the velocity of the center-line
point at ``s`` along ``u_n`` (positive when approaching). The normal force on the rod
is ``-F_n u_n`` with ``F_n = max(0, k delta + eta v_n)``.
"""

from . import jit


@jit
def normal_force_magnitude(delta, v_n, k, eta):
    """Clamped spring-dashpot ``F_n = max(0, k delta + eta v_n)`` (paper Eq. 3)."""
    f = k * delta + eta * v_n
    return f if f > 0.0 else 0.0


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
