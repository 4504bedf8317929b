"""Stepping near obstacles: velocity Verlet at dt, exact force-free multi-dt steps, and
(fast method) sustained-contact steps, until a step limit, an event, or the near list
expires. Free flight far from obstacles is the driver's (:mod:`.driver`, :mod:`.flight`).
"""

import math

from . import jit
from .contact import PENETRATION_Q2, pair_normal_force
from .flight import flight_is_safe, free_flight_steps
from .friction import drop_separated, history_slot, pair_friction_force
from .geometry import closest_point
from .records import (
    MODE_FAST,
    MODE_VERLET,
    R_CONTACT,
    R_FREE,
    R_LIMIT,
    R_NEAR_LIST,
    R_STOP,
    STATUS_HISTORY_FULL,
    STATUS_PENETRATED,
    STATUS_RUNNING,
    STATUS_TRAPPED,
)
from .sustained import (
    GENTLE_SPEED,
    GENTLE_STEPS,
    MAX_CONTACTS,
    nearest_untouched_q2,
    sustained_step,
)
from .trapping import trap_count_after
from .verlet import advance_axis, compensated_add, drift, half_kick


@jit
def integrate_steps(state, counters, p, n_limit, near_x, near_y, near_id, near_touch, n_near,
                    hist_id, hist_xi, hist_seen, con, con_id, before, stop_at_contact=False):
    """Advance ``state[0]`` step by step until ``n_limit``, an event, or the list expires.

    Each step is chosen first: a force-free step near obstacles may span many dt (exact
    and fast methods: the free-flight bound proves it contact-free); in the fast method
    a sustained contact takes a backward-Euler step of many dt (:mod:`.sustained`; a
    velocity-Verlet one when more than ``MAX_CONTACTS`` touch); everything else is one
    velocity-Verlet step at dt. Then: first half kick (or the implicit kick), drift,
    forces at the new positions, second half kick, contact and trapping bookkeeping.
    ``con`` and ``con_id`` carry the pushing contacts and the touching obstacles' ids
    from one call to the next (counts ``n_con``, ``n_touch`` in the state); ``before``
    (as long as ``con_id``) is scratch space for the ids touching before each step.
    ``near_touch`` says which near obstacles touched at the last step (kept up to date):
    the state's ``max_vn`` takes a contact's ``v_n`` at its first step, ``min_contact_q2``
    every contact's ``q^2``.

    Returns one of ``R_LIMIT, R_NEAR_LIST, R_FREE`` (exact and fast methods: free flight
    is safe for ``K_EXIT`` steps) or ``R_STOP`` (``state[0].status``: trapped or broken);
    with ``stop_at_contact``, ``R_CONTACT`` before a velocity-Verlet step in contact (the
    state as it was: the lanes of :mod:`.lanes` take such steps, several runs at once).
    """
    rod = state[0]
    jumps_free = p.mode != MODE_VERLET  # exact and fast: force-free steps may span many dt
    fast = p.mode == MODE_FAST
    # the constants as locals: loads LLVM can keep in registers through the loop
    h, r, g, k, eta, mu, dt = p.half_length, p.radius, p.g, p.k, p.eta, p.mu, p.dt
    margin_near, trap_steps, trap_speed2 = p.margin_near, p.trap_steps, p.trap_speed2
    inv_m = 1.0 / p.m
    inv_i = 1.0 / p.inertia
    hdt = 0.5 * dt
    arm2 = p.speed_arm ** 2
    r2 = r * r
    gentle2 = (GENTLE_SPEED * math.sqrt(g * 2.0 * r) if g > 0.0 else GENTLE_SPEED) ** 2

    x, y, th, cx, cy, cth = rod.x, rod.y, rod.theta, rod.comp_x, rod.comp_y, rod.comp_theta
    vx, vy, om, cvy, ux, uy = rod.vx, rod.vy, rod.omega, rod.comp_vy, rod.ux, rod.uy
    ux_ref, uy_ref, turned = rod.ux_ref, rod.uy_ref, rod.axis_turned
    fx, fy, tau = rod.fx, rod.fy, rod.torque
    disp_far, disp_near, stiffness = rod.disp_far, rod.disp_near, rod.stiffness
    n, trap_count, n_overlap, n_hist = rod.step, rod.trap_count, rod.n_overlap, rod.n_hist
    gentle, n_con, n_touch = rod.gentle, rod.n_con, rod.n_touch
    min_contact_q2, max_vn = rod.min_contact_q2, rod.max_vn
    status = STATUS_RUNNING
    n_start = n
    episodes = contact_steps = coarse_steps = coarse_covered = 0
    contact_at_dt = sustained_at_dt = free_jumps = free_jumped = 0
    reason = R_LIMIT
    # the near list may be new: sustained steps need the nearest untouched obstacle
    min_q2 = 0.0
    if fast and n_overlap > 0 and gentle >= GENTLE_STEPS:
        min_q2 = nearest_untouched_q2(x, y, ux, uy, h, r2, near_x, near_y, n_near)

    while n < n_limit:
        if disp_near >= margin_near:
            reason = R_NEAR_LIST
            break
        # -- the step: its length and kind ----------------------------------------------
        n_sub = 1
        implicit = False
        if n_overlap == 0:
            if jumps_free:
                n_sub = free_flight_steps(x, y, ux, uy, vx, vy, om, near_x, near_y, n_near,
                                          h, r, g, dt, margin_near - disp_near)
                n_sub = max(1, min(n_sub, n_limit - n))
                if n_sub > 1:
                    free_jumps += 1
                    free_jumped += n_sub
        elif fast and gentle >= GENTLE_STEPS:
            n_sub, implicit, list_short, (dvx, dvy, dom, lag_x, lag_y, lag_th) = \
                sustained_step(p, n_con <= MAX_CONTACTS, con, n_con, n_touch, x, y, vx, vy,
                               om, ux, uy, stiffness, n_limit - n, near_x, near_y, n_near,
                               min_q2, margin_near - disp_near)
            if list_short and disp_near > 0.25 * margin_near:
                # a new near list allows a longer step: end here and let the driver
                # build it (a conservative displacement marks the list as used up)
                disp_near = margin_near
                reason = R_NEAR_LIST
                break
            if n_sub > 1:
                coarse_steps += 1
                coarse_covered += n_sub
            else:
                sustained_at_dt += 1
        else:
            if stop_at_contact:
                reason = R_CONTACT
                break
            contact_at_dt += 1
        step = dt if n_sub == 1 else n_sub * dt
        hstep = hdt if n_sub == 1 else 0.5 * step
        # -- kick and drift -------------------------------------------------------------
        if implicit:
            vx += dvx
            vy, cvy = compensated_add(vy, cvy, dvy)
            om += dom
            x, cx, y, cy, th, cth, dth = drift(x, cx, y, cy, th, cth, vx - lag_x, vy - lag_y,
                                               om - lag_th, step)
            moved = step * (abs(vx - lag_x) + abs(vy - lag_y) + h * abs(om - lag_th))
        else:
            vx, vy, cvy, om = half_kick(vx, vy, cvy, om, fx, fy, tau, hstep, inv_m, inv_i, g)
            x, cx, y, cy, th, cth, dth = drift(x, cx, y, cy, th, cth, vx, vy, om, step)
            moved = step * (abs(vx) + abs(vy) + h * abs(om))
        n += n_sub
        ux, uy, ux_ref, uy_ref, turned = advance_axis(ux_ref, uy_ref, turned, dth, th, n,
                                                      n_sub)
        disp_far += moved
        disp_near += moved
        was_overlapping = n_overlap > 0
        # -- forces at the new positions, second half kick --------------------------------
        fx = fy = tau = stiffness = vn2_max = 0.0
        n_overlap = 0
        min_q2 = math.inf
        n_before = 0
        overflowed = False
        if fast:
            n_before = min(n_touch, MAX_CONTACTS)
            overflowed = n_touch > MAX_CONTACTS  # the ids of some touching are unknown
            for i in range(n_before):
                before[i] = con_id[i]
            n_con = n_touch = 0
        # the sum over the near obstacles: the contact law, the fast method's contact
        # rows and the friction springs
        for j in range(n_near):
            s, nx, ny, q2 = closest_point(near_x[j] - x, near_y[j] - y, ux, uy, h)
            if q2 >= r2:
                min_q2 = min(min_q2, q2)
                near_touch[j] = False
                continue
            n_overlap += 1
            min_contact_q2 = min(min_contact_q2, q2)
            f_n, unx, uny, q, v_n, dfx, dfy, dtau = pair_normal_force(
                s, nx, ny, q2, ux, uy, vx, vy, om, r, k, eta)
            if not near_touch[j]:  # the contact's first step
                near_touch[j] = True
                max_vn = max(max_vn, v_n)
            if q2 < PENETRATION_Q2 * r2:  # the run leaves the contact law's domain
                status = STATUS_PENETRATED
                continue
            fx += dfx
            fy += dfy
            tau += dtau
            if fast:
                stiffness += inv_m + s * s * inv_i
                # after a sustained step only an obstacle not touched before can bring an
                # impact: the others' v_n reflects the step's first-order geometry
                new = (not implicit or overflowed
                       or not _contains(before, n_before, near_id[j]))
                if new:
                    vn2_max = max(vn2_max, v_n * v_n)
                if n_touch < MAX_CONTACTS:
                    con_id[n_touch] = near_id[j]
                n_touch += 1
                if f_n > 0.0:
                    if n_con < MAX_CONTACTS:
                        row = con[n_con]
                        row.s, row.q, row.nx, row.ny, row.f0 = s, q, unx, uny, f_n
                    n_con += 1
            if mu > 0.0:
                slot = history_slot(hist_id, n_hist, near_id[j])
                if slot == n_hist and n_hist < hist_id.shape[0]:  # a new spring
                    hist_id[slot] = near_id[j]
                    hist_xi[slot] = 0.0
                    n_hist += 1
                if slot < n_hist:
                    dfx, dfy, dtau, f_t, xi = pair_friction_force(
                        hist_xi[slot], s, unx, uny, q, f_n, ux, uy, vx, vy, om, p.k_t,
                        p.eta_t, mu, step)
                    hist_xi[slot] = xi
                    hist_seen[slot] = n
                    fx += dfx
                    fy += dfy
                    tau += dtau
                else:
                    status = STATUS_HISTORY_FULL
                    f_t = xi = 0.0
                if fast and f_n > 0.0 and n_con <= MAX_CONTACTS:
                    # the row written above for this contact (n_con counted it already)
                    row = con[n_con - 1]
                    row.tx, row.ty, row.ttheta = -uny, unx, s * (ux * unx + uy * uny) + q
                    row.xi, row.f_t = xi, f_t
        if mu > 0.0 and n_hist > 0:
            n_hist = drop_separated(hist_id, hist_xi, hist_seen, n_hist, n)
        if not implicit:
            vx, vy, cvy, om = half_kick(vx, vy, cvy, om, fx, fy, tau, hstep, inv_m, inv_i, g)
        # omega_max^2 <= trace(M^-1 K) = sum_i k (1/m + s_i^2/I) (+ the tangential springs)
        if fast:
            stiffness *= (k + p.k_t) if mu > 0.0 else k
        if status != STATUS_RUNNING:
            reason = R_STOP
            break
        # -- contact bookkeeping: episodes, gentleness, trapping, handing back to flight --
        if n_overlap > 0:
            contact_steps += n_sub
            if not was_overlapping:
                episodes += 1
            if fast:
                gentle = gentle + n_sub if vn2_max < gentle2 else 0
            trap_count = trap_count_after(trap_count, n_sub, vx, vy, om, arm2, trap_speed2)
            if trap_count >= trap_steps:
                status = STATUS_TRAPPED
                reason = R_STOP
                break
        else:
            trap_count = 0
            if jumps_free and flight_is_safe(vx, vy, om, h, r, g, dt,
                                             margin_near - disp_near, min_q2):
                reason = R_FREE
                break

    rod.x, rod.y, rod.theta, rod.comp_x, rod.comp_y, rod.comp_theta = x, y, th, cx, cy, cth
    rod.vx, rod.vy, rod.omega, rod.comp_vy = vx, vy, om, cvy
    rod.fx, rod.fy, rod.torque, rod.ux, rod.uy = fx, fy, tau, ux, uy
    rod.ux_ref, rod.uy_ref, rod.axis_turned = ux_ref, uy_ref, turned
    rod.disp_far, rod.disp_near, rod.stiffness = disp_far, disp_near, stiffness
    rod.min_contact_q2, rod.max_vn = min_contact_q2, max_vn
    rod.step, rod.trap_count, rod.n_overlap, rod.n_hist = n, trap_count, n_overlap, n_hist
    rod.status, rod.gentle, rod.n_con, rod.n_touch = status, gentle, n_con, n_touch
    _count(counters[0], n - n_start, episodes, contact_steps, coarse_steps, coarse_covered,
           contact_at_dt, sustained_at_dt, free_jumps, free_jumped)
    return reason


@jit
def _contains(ids, n, value):
    """Whether ``value`` is among ``ids[:n]``."""
    for i in range(n):
        if ids[i] == value:
            return True
    return False


@jit(inline="always")
def _count(ctr, n_steps, episodes, contact_steps, coarse_steps, coarse_covered,
           contact_at_dt, sustained_at_dt, free_jumps, free_jumped):
    """Add one call's counts to the counters record ``ctr``."""
    ctr.steps_integrated += n_steps - coarse_covered + coarse_steps - free_jumped
    ctr.steps_jumped += free_jumped
    ctr.n_jumps += free_jumps
    ctr.coarse_steps += coarse_steps
    ctr.steps_coarse_covered += coarse_covered
    ctr.contact_episodes += episodes
    ctr.contact_steps += contact_steps
    ctr.contact_steps_at_dt += contact_at_dt
    ctr.sustained_steps_at_dt += sustained_at_dt
