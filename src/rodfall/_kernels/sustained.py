"""The fast method's bookkeeping of sustained contacts: when, and how long, a step may be.

A contact counts as *sustained* once every overlapping obstacle's normal velocity has
stayed below ``GENTLE_SPEED`` (in ``sqrt(g d)``) for ``GENTLE_STEPS`` consecutive steps:
an impact's compression passes through ``v_n = 0`` far quicker than that, so impacts,
and any contact that starts faster, stay at ``dt``. It stays sustained until an
obstacle not touched before is hit faster than that. Sustained contacts take
backward-Euler steps (:mod:`.implicit`, with friction :mod:`.implicit_friction`) of up
to ``IMPLICIT_MAX_STEPS`` dt; when more than ``MAX_CONTACTS`` touch, velocity-Verlet
steps of up to ``FAST_MAX_STEPS`` dt with ``omega_max * step <= FAST_OMEGA_STEP``.
Either moves no rod point farther than ``FAST_MOVE * d`` and cannot reach an obstacle
not yet touched, so a new contact is met within a single dt.
"""

import math

from . import jit
from .flight import safe_free_steps
from .geometry import closest_point
from .implicit import implicit_contact_kick
from .implicit_friction import implicit_friction_kick

GENTLE_SPEED = 1e-3
GENTLE_STEPS = 300
IMPLICIT_MAX_STEPS = 1024
FAST_MOVE = 0.005
FAST_MAX_STEPS = 64
#: velocity Verlet is stable below 2
FAST_OMEGA_STEP = 1.0
#: Most contacts one implicit step handles (more: the caller steps at dt).
MAX_CONTACTS = 8


@jit
def sustained_step_length(implicit, stiffness, dt, n_left, vx, vy, om, half_length, g, r,
                          min_q2, near_left):
    """Number of dt in the next step of a sustained contact (1 when none is safe).

    A backward-Euler step (``implicit``) is stable at any length; a velocity-Verlet
    one needs ``omega_max * step <= FAST_OMEGA_STEP``, with ``stiffness`` bounding
    ``omega_max^2``. Either moves no point of the rod farther than ``FAST_MOVE * d``
    and must stay clear of every obstacle not yet touched (``min_q2``: the nearest one's
    squared distance; ``near_left``: the near list's remaining margin).
    """
    if implicit:
        n_sub = IMPLICIT_MAX_STEPS
    else:
        n_sub = FAST_MAX_STEPS
        if stiffness > 0.0:
            n_sub = min(n_sub, int(FAST_OMEGA_STEP / (math.sqrt(stiffness) * dt)))
    speed = abs(vx) + abs(vy) + half_length * abs(om)
    if speed * n_sub * dt > FAST_MOVE * 2.0 * r:
        n_sub = int(FAST_MOVE * 2.0 * r / (speed * dt))
    gap = min(math.sqrt(min_q2) - r, near_left)
    # half the free-flight bound: contact forces act during the step too
    n_free = safe_free_steps(0.5 * gap, abs(vx) + abs(vy), abs(om), half_length, g, dt)
    n_sub = min(n_sub, n_left, n_free)
    return max(n_sub, 1)


@jit
def nearest_untouched_q2(x, y, ux, uy, half_length, r2, near_x, near_y, n_near):
    """Smallest ``q^2`` of the near obstacles not touching the rod (``inf`` if none)."""
    best = math.inf
    for j in range(n_near):
        q2 = closest_point(near_x[j] - x, near_y[j] - y, ux, uy, half_length)[3]
        if r2 <= q2 < best:
            best = q2
    return best


@jit(inline="always")
def sustained_step(p, implicit, con, n_con, fx, fy, tau, vx, vy, om, stiffness, n_left,
                   min_q2, near_left):
    """Length (in dt) of the next sustained step, whether it is implicit, and then its
    backward-Euler kick ``(dv_x, dv_y, dv_theta, lag_x, lag_y, lag_theta)``; a frictional
    step whose stick/slip states do not settle falls back to one step at dt."""
    n_sub = sustained_step_length(implicit, stiffness, p.dt, n_left, vx, vy, om,
                                  p.half_length, p.g, p.radius, min_q2, near_left)
    kick = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if implicit and p.mu == 0.0:
        kick = implicit_contact_kick(con, n_con, fx, fy, tau, vx, vy, om, p.m, p.inertia,
                                     p.g, p.k, p.eta, n_sub * p.dt)
    elif implicit:
        ok, dvx, dvy, dom, lag_x, lag_y, lag_t = implicit_friction_kick(
            con, n_con, vx, vy, om, p.m, p.inertia, p.g, p.k, p.eta, p.k_t, p.eta_t, p.mu,
            n_sub * p.dt)
        if ok:
            kick = (dvx, dvy, dom, lag_x, lag_y, lag_t)
        else:  # no consistent stick/slip state: one velocity-Verlet step at dt
            n_sub = 1
            implicit = False
    return n_sub, implicit, kick
