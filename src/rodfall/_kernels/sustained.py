"""The fast method's bookkeeping of sustained contacts: when, and how long, a step may be.

A contact counts as *sustained* once every overlapping obstacle's normal velocity has
stayed below ``GENTLE_SPEED`` (in ``sqrt(g d)``) for ``GENTLE_STEPS`` consecutive steps:
an impact's compression passes through ``v_n = 0`` far quicker than that, so impacts,
and any contact that starts faster, stay at ``dt``. It stays sustained until an
obstacle not touched before is hit faster than that. Sustained contacts take
backward-Euler steps (:mod:`.implicit`, with friction :mod:`.implicit_friction`) of up
to ``IMPLICIT_MAX_STEPS`` dt; when more than ``MAX_CONTACTS`` touch, velocity-Verlet
steps of up to ``FAST_MAX_STEPS`` dt with ``omega_max * step <= FAST_OMEGA_STEP``.

No step may reach an obstacle not yet touched, so a new contact always starts within a
step at ``dt``: a backward-Euler step moves the rod along a straight path, which is
checked after the kick (the free-flight bounds without gravity). Beyond that, a
backward-Euler step is as long as each contact's geometry stays what the step assumes
(its overlap to second order along the path, :func:`.implicit.overlap_curvature`):

- beside the rod the overlap is exactly linear in a slide along the axis, so the
  contact point may slide up to the end of the straight side (and onto the cap by
  ``sqrt(2 q OVERLAP_TOL)``, where the cap's curvature, which the step does not see,
  costs ``OVERLAP_TOL``);
- at an end cap the contact point may cross the cap by ``FAST_MOVE * d`` (the circle's
  next term is ``(FAST_MOVE d)^4 / (8 q^3) < 1e-9 d``);
- rotation turns the normals by at most ``ANGLE_STEP`` per step, and the overlaps' third
  order term, ``(|omega|^3 l/2 + 3 omega^2 |v|) h^3 / 6``, stays below ``OVERLAP_TOL``.

Velocity-Verlet steps keep moving no rod point farther than ``FAST_MOVE * d``, and so do
backward-Euler steps while an obstacle touches without pushing (it has no row, so the
step cannot see it come back), in at most ``FAST_MAX_STEPS`` dt and within the pushing
contacts' geometric bounds.
"""

import math

from . import jit
from .flight import free_flight_steps, safe_free_steps
from .geometry import closest_point
from .implicit import implicit_contact_kick, step_rows
from .implicit_friction import implicit_friction_kick

GENTLE_SPEED = 1e-3
GENTLE_STEPS = 300
IMPLICIT_MAX_STEPS = 4096
FAST_MOVE = 0.005
#: Largest rotation (rad) of one backward-Euler step, and its largest third-order
#: overlap error (in d; the overlaps themselves are ``m g / k ~ 2e-9`` d).
ANGLE_STEP = 5e-4
OVERLAP_TOL = 1e-10
FAST_MAX_STEPS = 64
#: velocity Verlet is stable below 2
FAST_OMEGA_STEP = 1.0
#: Most contacts one implicit step handles (more: the caller steps at dt).
MAX_CONTACTS = 8
#: Shortenings of one backward-Euler step whose path would reach an obstacle, each
#: shorter step's path checked anew; a path that still reaches one is stepped at dt.
PATH_TRIES = 4


@jit
def sustained_step_length(implicit, con, n_con, n_touch, stiffness, dt, n_left, motion,
                          body, room):
    """Number of dt in the next step of a sustained contact before its path is checked
    (at least 1), for the rod's ``motion = (vx, vy, om, ux, uy)``, ``body = (half_length,
    g, r)`` and ``room = (min_q2, near_left)``.

    A backward-Euler step (``implicit``) is stable at any length and limited by the
    contacts' geometry (module docstring; ``con``: the ``n_con`` pushing contacts of the
    ``n_touch`` touching); the caller then checks its straight path against the obstacles
    not touched (:func:`sustained_step`). A velocity-Verlet one needs ``omega_max * step
    <= FAST_OMEGA_STEP`` (``stiffness`` bounds ``omega_max^2``), moves no rod point
    farther than ``FAST_MOVE * d`` and stays within half the free-flight bound of every
    obstacle not yet touched (``min_q2``: the nearest one's squared distance;
    ``near_left``: the near list's remaining margin).
    """
    vx, vy, om, ux, uy = motion
    half_length, g, r = body
    min_q2, near_left = room
    move = FAST_MOVE * 2.0 * r
    speed = abs(vx) + abs(vy) + half_length * abs(om)
    if implicit:
        # an obstacle touching without pushing has no row: short steps, and the move cap
        most = IMPLICIT_MAX_STEPS if n_touch == n_con else FAST_MAX_STEPS
        span = geometric_step_time(con, n_con, vx, vy, om, ux, uy, half_length, r, most * dt)
        n_sub = max(int(span / dt), 1)
        if n_touch == n_con:
            return max(min(n_sub, n_left), 1)
    else:
        n_sub = FAST_MAX_STEPS
        if stiffness > 0.0:
            n_sub = min(n_sub, int(FAST_OMEGA_STEP / (math.sqrt(stiffness) * dt)))
    if speed * n_sub * dt > move:
        n_sub = int(move / (speed * dt))
    gap = math.sqrt(min_q2) - r
    # half the free-flight bound: contact forces act during the step too
    n_free = safe_free_steps(0.5 * min(gap, near_left), abs(vx) + abs(vy), abs(om),
                             half_length, g, dt)
    return max(min(n_sub, n_left, n_free), 1)


@jit
def geometric_step_time(con, n_con, vx, vy, om, ux, uy, half_length, r, longest):
    """Longest backward-Euler step (time, at most ``longest``) over which the pushing
    contacts ``con[:n_con]`` keep the geometry the step assumes (module docstring)."""
    span = longest
    move = FAST_MOVE * 2.0 * r
    om_abs = abs(om)
    if om_abs > 0.0:
        span = min(span, ANGLE_STEP / om_abs)
        third = om_abs * om_abs * (om_abs * half_length + 3.0 * (abs(vx) + abs(vy)))
        span = min(span, (6.0 * OVERLAP_TOL * 2.0 * r / third) ** (1.0 / 3.0))
    v_axial = abs(vx * ux + vy * uy)
    for i in range(n_con):
        s = con[i].s
        if abs(s) < half_length:  # beside the rod: slides along the axis
            rate = v_axial + om_abs * r
            room = half_length - abs(s) + math.sqrt(2.0 * con[i].q * OVERLAP_TOL * 2.0 * r)
        else:  # across the end cap: the end point's velocity along the cap
            px = vx - om * s * uy
            py = vy + om * s * ux
            p_n = px * con[i].nx + py * con[i].ny  # the step's rows (G) are not written yet
            rate = math.sqrt(max(px * px + py * py - p_n * p_n, 0.0))
            room = move
        if rate * span > room:
            span = room / rate
    return span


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
def sustained_step(rod, p, con, lists, motion, n_left, min_q2, near_left):
    """Length (in dt) of the next sustained step, whether it is implicit, whether the near
    list cut it short (a new list would allow a longer step), and its backward-Euler kick
    ``(dv_x, dv_y, dv_theta, lag_x, lag_y, lag_theta)``.

    ``rod``: the state record (``n_con, n_touch, stiffness``, the near list's
    ``n_near``); ``con``: the ``CONTACT`` rows; ``lists``: the
    :class:`~.records.NeighbourLists`; ``motion = (x, y, ux, uy, vx, vy, omega)``;
    ``n_left`` steps to the limit; ``min_q2`` the nearest untouched obstacle's ``q^2``;
    ``near_left`` the near list's margin left.
    Implicit when no more than ``MAX_CONTACTS`` push.

    A backward-Euler step moves the rod along a straight path, at ``v' - lag``, so after
    the kick that path is checked against every near obstacle not touched now (the
    free-flight bounds with ``g = 0``, :func:`.flight.free_flight_steps`) and the near
    list's margin; a path that would reach one is taken at half the safe length instead.
    A frictional step whose stick/slip states do not settle falls back to one step at dt.
    """
    _, _, ux, uy, vx, vy, om = motion
    n_con, near_x, near_y, n_near = rod.n_con, lists.near_x, lists.near_y, rod.n_near
    implicit = n_con <= MAX_CONTACTS
    n_sub = sustained_step_length(implicit, con, n_con, rod.n_touch, rod.stiffness, p.dt,
                                  n_left, (vx, vy, om, ux, uy), (p.half_length, p.g, p.radius),
                                  (min_q2, near_left))
    list_short = False
    kick = (True, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
    if implicit:
        reach = min(math.sqrt(min_q2) - p.radius, near_left)
        n_sub, list_short, kick = _path_checked_kick(p, con, n_con, motion, n_sub, near_x,
                                                     near_y, n_near, reach, near_left)
        if not kick[0]:  # no consistent stick/slip state: one velocity-Verlet step at dt
            n_sub = 1
            implicit = False
    return n_sub, implicit, list_short, (kick[1], kick[2], kick[3], kick[4], kick[5], kick[6])


@jit
def _path_checked_kick(p, con, n_con, motion, n_sub, near_x, near_y, n_near, reach,
                       near_left):
    """``(n_sub, list_short, kick)``: the backward-Euler kick (``motion = (x, y, ux, uy, vx,
    vy, omega)``) of a step of at most ``n_sub`` dt whose straight path reaches no near
    obstacle not touched now (``reach``: a lower bound on their distance and the list's
    margin), shortened at most ``PATH_TRIES`` times; ``kick[0]`` is False when that fails
    or no stick/slip state settles."""
    x, y, ux, uy, vx, vy, om = motion
    list_short = False
    kick = _sustained_kick(p, con, n_con, vx, vy, om, ux, uy, n_sub)
    for attempt in range(PATH_TRIES + 1):  # each shorter step's kick, so path, differs
        if not kick[0] or n_sub == 1:
            return n_sub, list_short, kick
        wx, wy, wom = vx + kick[1] - kick[4], vy + kick[2] - kick[5], om + kick[3] - kick[6]
        w_speed = math.sqrt(wx * wx + wy * wy)
        if safe_free_steps(reach, w_speed, abs(wom), p.half_length, 0.0, p.dt) >= n_sub:
            return n_sub, list_short, kick
        n_safe = free_flight_steps((x, y, ux, uy, wx, wy, wom), near_x, near_y, n_near,
                                   p.half_length, p.radius, 0.0, p.dt, near_left, True)
        if n_safe >= n_sub:
            return n_sub, list_short, kick
        if attempt == PATH_TRIES:  # still reaching an obstacle: step at dt
            return n_sub, list_short, (False, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
        list_short = safe_free_steps(near_left, w_speed, abs(wom), p.half_length, 0.0,
                                     p.dt) <= n_safe
        n_sub = max(n_safe // 2, 1)
        kick = _sustained_kick(p, con, n_con, vx, vy, om, ux, uy, n_sub)
    return n_sub, list_short, kick  # not reached (the last attempt returns): for typing


@jit(inline="always")
def _sustained_kick(p, con, n_con, vx, vy, om, ux, uy, n_sub):
    """``(ok, dv_x, dv_y, dv_theta, lag_x, lag_y, lag_theta)`` of one backward-Euler step
    of ``n_sub`` dt from velocity ``v``: a predictor-corrector, the second solve with the
    rows' curvature and mid-step ``G`` at the step's mean velocity (an error ``dkappa``
    moves the overlap by ``h^2 dkappa / 2``, in a long step more than the overlap)."""
    kick = _kick_along(p, con, n_con, vx, vy, om, ux, uy, vx, vy, om, n_sub)
    if kick[0]:
        kick = _kick_along(p, con, n_con, vx, vy, om, ux, uy, vx + 0.5 * kick[1],
                           vy + 0.5 * kick[2], om + 0.5 * kick[3], n_sub)
    return kick


@jit(inline="always")
def _kick_along(p, con, n_con, vx, vy, om, ux, uy, vx_path, vy_path, om_path, n_sub):
    """One backward-Euler solve from velocity ``v``, the rows' geometry taken along a path
    at ``v_path``."""
    step = n_sub * p.dt
    fx, fy, tau = step_rows(con, n_con, vx_path, vy_path, om_path, ux, uy, p.half_length,
                            p.radius, p.k, step)
    if p.mu == 0.0:
        dvx, dvy, dom, lag_x, lag_y, lag_t = implicit_contact_kick(
            con, n_con, (fx, fy, tau), (vx, vy, om), p.m, p.inertia, p.g, p.k, p.eta, step)
        return True, dvx, dvy, dom, lag_x, lag_y, lag_t
    return implicit_friction_kick(con, n_con, (vx, vy, om), p.m, p.inertia, p.g,
                                  (p.k, p.eta, p.k_t, p.eta_t, p.mu), step)
