"""Stepping near obstacles: velocity Verlet at dt, exact force-free multi-dt steps, and
(fast method) sustained-contact steps, until a step limit, an event, or the near list
expires. Free flight far from obstacles is the driver's (:mod:`.driver`, :mod:`.flight`).

A step is four named phases over the packed state: :func:`choose_step` (its length and
kind), :func:`kick_and_drift`, :func:`contact_forces` (the sum over the near obstacles
at the new positions, then the second half kick) and :func:`book_keeping` (episodes,
gentleness, trapping, handing back to free flight). The rod's motion travels between
them as four tuples, ``pos = (x, comp_x, y, comp_y, theta, comp_theta)``, ``vel = (vx,
vy, comp_vy, omega)``, ``axis = (ux, uy, ux_ref, uy_ref, axis_turned)`` and ``force =
(fx, fy, torque)``, which the compiler keeps in registers (the phases are inlined);
everything else a step reads or changes lives in the state record, the counters record
and the arrays of :class:`~.records.RunArrays`, so a call leaves nothing behind in
locals.

What a helper costs: every kernel is compiled with ``_nrt=False`` (see the package
docstring), so passing arrays (or a NamedTuple of them) to a helper costs no reference
counts any more; the phases are ``inline="always"`` so that the motion tuples stay in
registers across them. ``benchmarks/helper_cost.py`` measures what a helper taking
arrays costs, inlined or called, with and without reference counting: nothing measurable
where LLVM inlines the called kernel (it did in every variant;
``validation/performance.md``), where the old loop's reference counts (before
``_nrt=False``) cost 110-145 ns a step instead of 13-16.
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

#: The kick of a step that is not implicit.
NO_KICK = (0.0, 0.0, 0.0, 0.0, 0.0, 0.0)
#: What :func:`choose_step` chose: a force-free step of dt or a multi-dt one (free flight
#: near obstacles), a sustained step (fast method) of many dt or of one, a velocity-Verlet
#: step at dt in contact; or no step: a new near list first (``LIST_SHORT``), the lanes
#: take it (``TO_LANES``).
FREE_STEP, FREE_JUMP, COARSE_STEP, SUSTAINED_AT_DT, CONTACT_AT_DT, LIST_SHORT, TO_LANES = \
    range(7)
#: The counts one call keeps (added to the counters at its end): steps jumped free and
#: those jumps, coarse steps and the dt they cover, contact steps at dt, sustained steps
#: at dt, contact episodes, contact steps (the steps integrated follow from them).
NO_COUNTS = (0, 0, 0, 0, 0, 0, 0, 0)


@jit
def integrate_steps(state, counters, p, n_limit, lists, friction, contacts,
                    stop_at_contact=False):
    """Advance ``state[0]`` step by step until ``n_limit``, an event, or the list expires.

    Each step is chosen first: a force-free step near obstacles may span many dt (exact
    and fast methods: the free-flight bound proves it contact-free); in the fast method
    a sustained contact takes a backward-Euler step of many dt (:mod:`.sustained`; a
    velocity-Verlet one when more than ``MAX_CONTACTS`` touch); everything else is one
    velocity-Verlet step at dt. Then: first half kick (or the implicit kick), drift,
    forces at the new positions, second half kick, contact and trapping bookkeeping.

    ``lists`` (:class:`~.records.NeighbourLists`): the near list's ``rod.n_near``
    obstacles and which touched at the last step (kept up to date); ``friction``
    (:class:`~.records.FrictionHistory`) the springs; ``contacts``
    (:class:`~.records.FastContacts`) the pushing contacts and touching ids the fast
    method carries from one call to the next (counts ``n_con``, ``n_touch`` in the
    state). What a step changes every time (the motion, the lists' displacement bounds,
    the overlapping count, the trapping and gentleness counts, the counters) is held in
    locals and written back when the call returns.

    Returns one of ``R_LIMIT, R_NEAR_LIST, R_FREE`` (exact and fast methods: free flight
    is safe for ``K_EXIT`` steps) or ``R_STOP`` (``state[0].status``: trapped or broken);
    with ``stop_at_contact``, ``R_CONTACT`` before a velocity-Verlet step in contact (the
    state as it was: the lanes of :mod:`.lanes` take such steps, several runs at once).
    """
    rod = state[0]
    c = derived_constants(p)
    pos, vel, axis, force = load_motion(rod)
    n, disp_far, disp_near = rod.step, rod.disp_far, rod.disp_near
    n_overlap, hold = rod.n_overlap, (rod.trap_count, rod.gentle)
    n_start, n_near, seen = n, rod.n_near, (rod.min_contact_q2, rod.max_vn)
    tally = NO_COUNTS
    status = STATUS_RUNNING
    # the near list may be new: sustained steps need the nearest untouched obstacle
    min_q2 = 0.0
    if p.mode == MODE_FAST and n_overlap > 0 and hold[1] >= GENTLE_STEPS:
        min_q2 = nearest_untouched_q2(pos[0], pos[2], axis[0], axis[1], p.half_length,
                                      c[4], lists.near_x, lists.near_y, rod.n_near)
    reason = R_LIMIT
    while n < n_limit:
        if disp_near >= p.margin_near:
            reason = R_NEAR_LIST
            break
        n_sub, implicit, kick, kind = choose_step(
            rod, p, lists, contacts, motion_of(pos, vel, axis), n_overlap, hold[1],
            n_limit - n, min_q2, disp_near, stop_at_contact)
        if kind == LIST_SHORT:  # a conservative displacement marks the list as used up
            disp_near = p.margin_near
            reason = R_NEAR_LIST
            break
        if kind == TO_LANES:
            reason = R_CONTACT
            break
        tally = count_step(tally, kind, n_sub)
        step = p.dt if n_sub == 1 else n_sub * p.dt
        n += n_sub
        stride = (n, n_sub, step, c[2] if n_sub == 1 else 0.5 * step)
        pos, vel, axis, moved = kick_and_drift(p, c, pos, vel, axis, force, stride, implicit,
                                               kick)
        disp_far += moved
        disp_near += moved
        was_overlapping = n_overlap > 0
        force, n_overlap, min_q2, vn2_max, status, seen = contact_forces(
            rod, p, c, lists, friction, contacts, motion_of(pos, vel, axis), stride,
            implicit, n_near, seen)
        if not implicit:
            vx, vy, cvy, om = vel
            vel = half_kick(vx, vy, cvy, om, force[0], force[1], force[2], stride[3], c[0],
                            c[1], p.g)
        if status != STATUS_RUNNING:
            reason = R_STOP
            break
        reason, hold, tally = book_keeping(p, c, vel, n_sub, n_overlap, was_overlapping,
                                           hold, vn2_max, min_q2, p.margin_near - disp_near,
                                           tally)
        if reason == R_STOP:
            status = STATUS_TRAPPED
        if reason != R_LIMIT:
            break
    store_motion(rod, pos, vel, axis, force)
    rod.step, rod.disp_far, rod.disp_near, rod.n_overlap = n, disp_far, disp_near, n_overlap
    rod.trap_count, rod.gentle, rod.status = hold[0], hold[1], status
    rod.min_contact_q2, rod.max_vn = seen
    add_counts(counters[0], n - n_start, tally)
    return reason


@jit(inline="always")
def derived_constants(p):
    """``(1/m, 1/I, dt/2, arm^2, r^2, gentle^2)``: the constants the loop derives once
    (``arm = (l + d)/2`` of the trapping speed, ``gentle`` the fast method's
    ``GENTLE_SPEED`` in units of ``sqrt(g d)``)."""
    r = p.radius
    g = p.g
    gentle = GENTLE_SPEED * math.sqrt(g * 2.0 * r) if g > 0.0 else GENTLE_SPEED
    return (1.0 / p.m, 1.0 / p.inertia, 0.5 * p.dt, p.speed_arm ** 2, r * r, gentle ** 2)


@jit(inline="always")
def load_motion(rod):
    """The motion tuples ``(pos, vel, axis, force)`` of the state record ``rod``."""
    return ((rod.x, rod.comp_x, rod.y, rod.comp_y, rod.theta, rod.comp_theta),
            (rod.vx, rod.vy, rod.comp_vy, rod.omega),
            (rod.ux, rod.uy, rod.ux_ref, rod.uy_ref, rod.axis_turned),
            (rod.fx, rod.fy, rod.torque))


@jit(inline="always")
def store_motion(rod, pos, vel, axis, force):
    """Write the motion tuples back into the state record ``rod``."""
    rod.x, rod.comp_x, rod.y, rod.comp_y, rod.theta, rod.comp_theta = pos
    rod.vx, rod.vy, rod.comp_vy, rod.omega = vel
    rod.ux, rod.uy, rod.ux_ref, rod.uy_ref, rod.axis_turned = axis
    rod.fx, rod.fy, rod.torque = force


@jit(inline="always")
def motion_of(pos, vel, axis):
    """``(x, y, ux, uy, vx, vy, omega)``: what the contact geometry needs of the motion."""
    return pos[0], pos[2], axis[0], axis[1], vel[0], vel[1], vel[3]


@jit(inline="always")
def choose_step(rod, p, lists, contacts, motion, n_overlap, gentle, n_left, min_q2,
                disp_near, stop_at_contact):
    """The next step: ``(n_sub, implicit, kick, kind)``, its length in dt, whether it is
    a backward-Euler step and its kick, and what :data:`FREE_STEP` ... :data:`TO_LANES`
    it is (``disp_near``: the near list's displacement bound; ``TO_LANES`` only with
    ``stop_at_contact``)."""
    near_left = p.margin_near - disp_near
    if n_overlap == 0:
        n_sub = 1
        if p.mode != MODE_VERLET:  # exact and fast: force-free steps may span many dt
            n_sub = free_flight_steps(motion, lists.near_x, lists.near_y, rod.n_near,
                                      p.half_length, p.radius, p.g, p.dt, near_left)
            n_sub = max(1, min(n_sub, n_left))
        return n_sub, False, NO_KICK, FREE_JUMP if n_sub > 1 else FREE_STEP
    if p.mode == MODE_FAST and gentle >= GENTLE_STEPS:
        n_sub, implicit, list_short, kick = sustained_step(rod, p, contacts.rows, lists,
                                                           motion, n_left, min_q2,
                                                           near_left)
        if list_short and disp_near > 0.25 * p.margin_near:
            # a new near list allows a longer step: end here and let the driver build it
            return n_sub, implicit, kick, LIST_SHORT
        return n_sub, implicit, kick, COARSE_STEP if n_sub > 1 else SUSTAINED_AT_DT
    return 1, False, NO_KICK, TO_LANES if stop_at_contact else CONTACT_AT_DT


@jit(inline="always")
def count_step(tally, kind, n_sub):
    """``tally`` (:data:`NO_COUNTS`) after a step of ``kind`` over ``n_sub`` dt."""
    jumped, jumps, coarse, covered, at_dt, sustained, episodes, contact = tally
    if kind == FREE_JUMP:
        jumped += n_sub
        jumps += 1
    elif kind == COARSE_STEP:
        coarse += 1
        covered += n_sub
    elif kind == SUSTAINED_AT_DT:
        sustained += 1
    elif kind == CONTACT_AT_DT:
        at_dt += 1
    return jumped, jumps, coarse, covered, at_dt, sustained, episodes, contact


@jit(inline="always")
def add_counts(ctr, n_steps, tally):
    """Add one call's counts (over ``n_steps`` dt) to the counters record ``ctr``: a step
    is integrated unless it jumped free, a coarse step counting once."""
    jumped, jumps, coarse, covered, at_dt, sustained, episodes, contact = tally
    ctr.steps_integrated += n_steps - covered + coarse - jumped
    ctr.steps_jumped += jumped
    ctr.n_jumps += jumps
    ctr.coarse_steps += coarse
    ctr.steps_coarse_covered += covered
    ctr.contact_steps_at_dt += at_dt
    ctr.sustained_steps_at_dt += sustained
    ctr.contact_episodes += episodes
    ctr.contact_steps += contact


@jit(inline="always")
def kick_and_drift(p, c, pos, vel, axis, force, stride, implicit, kick):
    """The first half kick (or the implicit ``kick = (dv_x, dv_y, dv_theta, lag_x, lag_y,
    lag_theta)``: the velocity jumps, the path lags behind it), the drift and the axis
    over the step ``stride = (n, n_sub, step, hstep)`` that ends at step ``n``. Returns
    ``(pos, vel, axis, moved)``, ``moved`` the bound on any center-line point's
    displacement (for the lists)."""
    x, cx, y, cy, th, cth = pos
    vx, vy, cvy, om = vel
    n, n_sub, step, hstep = stride
    h = p.half_length
    if implicit:
        dvx, dvy, dom, lag_x, lag_y, lag_th = kick
        vx += dvx
        vy, cvy = compensated_add(vy, cvy, dvy)
        om += dom
        x, cx, y, cy, th, cth, dth = drift(x, cx, y, cy, th, cth, vx - lag_x, vy - lag_y,
                                           om - lag_th, step)
        moved = step * (abs(vx - lag_x) + abs(vy - lag_y) + h * abs(om - lag_th))
    else:
        vx, vy, cvy, om = half_kick(vx, vy, cvy, om, force[0], force[1], force[2], hstep,
                                    c[0], c[1], p.g)
        x, cx, y, cy, th, cth, dth = drift(x, cx, y, cy, th, cth, vx, vy, om, step)
        moved = step * (abs(vx) + abs(vy) + h * abs(om))
    axis = advance_axis(axis[2], axis[3], axis[4], dth, th, n, n_sub)
    return (x, cx, y, cy, th, cth), (vx, vy, cvy, om), axis, moved


@jit(inline="always")
def contact_forces(rod, p, c, lists, friction, contacts, motion, stride, implicit, n_near,
                   seen):
    """The force sum over the ``n_near`` near obstacles at the new positions (``motion``,
    as :func:`motion_of` gives it): the contact law, the fast method's contact rows and
    touching ids (``n_con, n_touch`` in the state), the friction springs (``n_hist``), and
    what is seen of contacts (``near_touch``; ``seen = (min_contact_q2, max_vn)``, the
    latter at a contact's first step). Returns ``(force, n_overlap, min_q2, vn2_max,
    status, seen)``: the overlapping obstacles, the nearest one not touching (``q^2``),
    the largest ``v_n^2`` of an obstacle that may bring an impact (fast method), and
    ``STATUS_PENETRATED`` past the guard or ``STATUS_HISTORY_FULL`` (else
    ``STATUS_RUNNING``)."""
    x, y, ux, uy, vx, vy, om = motion
    n, step = stride[0], stride[2]
    fast = p.mode == MODE_FAST
    h, r, r2 = p.half_length, p.radius, c[4]
    near_x, near_y, near_id, near_touch = lists.near_x, lists.near_y, lists.near_id, \
        lists.near_touch
    rows, ids, before = contacts.rows, contacts.ids, contacts.before
    fx = fy = tau = stiffness = vn2_max = 0.0
    min_q2 = math.inf
    min_contact_q2, max_vn = seen
    n_overlap = n_before = n_con = n_touch = n_hist = 0
    status = STATUS_RUNNING
    overflowed = False
    if p.mu > 0.0:
        n_hist = rod.n_hist
    if fast:
        n_touch = rod.n_touch
        n_before = min(n_touch, MAX_CONTACTS)
        overflowed = n_touch > MAX_CONTACTS  # the ids of some touching are unknown
        for i in range(n_before):
            before[i] = ids[i]
        n_con = n_touch = 0
    for j in range(n_near):
        s, nx, ny, q2 = closest_point(near_x[j] - x, near_y[j] - y, ux, uy, h)
        if q2 >= r2:
            min_q2 = min(min_q2, q2)
            near_touch[j] = False
            continue
        n_overlap += 1
        min_contact_q2 = min(min_contact_q2, q2)
        f_n, unx, uny, q, v_n, dfx, dfy, dtau = pair_normal_force(
            s, nx, ny, q2, ux, uy, vx, vy, om, r, p.k, p.eta)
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
            stiffness += c[0] + s * s * c[1]
            # after a sustained step only an obstacle not touched before can bring an
            # impact: the others' v_n reflects the step's first-order geometry
            if not implicit or overflowed or not _contains(before, n_before, near_id[j]):
                vn2_max = max(vn2_max, v_n * v_n)
            if n_touch < MAX_CONTACTS:
                ids[n_touch] = near_id[j]
            n_touch += 1
            if f_n > 0.0:
                if n_con < MAX_CONTACTS:
                    row = rows[n_con]
                    row.s, row.q, row.nx, row.ny, row.f0 = s, q, unx, uny, f_n
                n_con += 1
        if p.mu > 0.0:
            geometry = (s, unx, uny, q, f_n)
            dfx, dfy, dtau, f_t, xi, n_hist, held = spring_force(
                p, friction, n_hist, near_id[j], geometry, (ux, uy, vx, vy, om), step, n)
            if held:
                fx += dfx
                fy += dfy
                tau += dtau
            else:
                status = STATUS_HISTORY_FULL
            if fast and f_n > 0.0 and n_con <= MAX_CONTACTS:
                # the row written above for this contact (n_con counted it already)
                row = rows[n_con - 1]
                row.tx, row.ty, row.ttheta = -uny, unx, s * (ux * unx + uy * uny) + q
                row.xi, row.f_t = xi, f_t
    if p.mu > 0.0 and n_hist > 0:
        n_hist = drop_separated(friction.hist_id, friction.hist_xi, friction.hist_seen,
                                n_hist, n)
    # omega_max^2 <= trace(M^-1 K) = sum_i k (1/m + s_i^2/I) (+ the tangential springs)
    if fast:
        stiffness *= (p.k + p.k_t) if p.mu > 0.0 else p.k
    if fast:
        rod.stiffness, rod.n_con, rod.n_touch = stiffness, n_con, n_touch
    if p.mu > 0.0:
        rod.n_hist = n_hist
    return (fx, fy, tau), n_overlap, min_q2, vn2_max, status, (min_contact_q2, max_vn)


@jit(inline="always")
def spring_force(p, friction, n_hist, obstacle, geometry, motion, step, stamp):
    """The Cundall-Strack spring of a touching ``obstacle`` (a new one starts at ``xi =
    0``) over a step of length ``step`` ending at step ``stamp``: ``(fx, fy, torque, f_t,
    xi, n_hist, held)``, all zero and ``held`` False when the history is full."""
    hist_id, hist_xi = friction.hist_id, friction.hist_xi
    slot = history_slot(hist_id, n_hist, obstacle)
    if slot == n_hist and n_hist < hist_id.shape[0]:  # a new spring
        hist_id[slot] = obstacle
        hist_xi[slot] = 0.0
        n_hist += 1
    if slot < n_hist:
        dfx, dfy, dtau, f_t, xi = pair_friction_force(hist_xi[slot], geometry, motion, p,
                                                      step)
        hist_xi[slot] = xi
        friction.hist_seen[slot] = stamp
        return dfx, dfy, dtau, f_t, xi, n_hist, True
    return 0.0, 0.0, 0.0, 0.0, 0.0, n_hist, False


@jit(inline="always")
def book_keeping(p, c, vel, n_sub, n_overlap, was_overlapping, hold, vn2_max, min_q2,
                 near_left, tally):
    """After a step: the contact episodes and steps (in ``tally``), the fast method's
    gentleness and the trapping rule (``hold = (trap_count, gentle)``), and whether free
    flight is safe (``near_left``: the near list's margin left). Returns ``(reason, hold,
    tally)``, ``reason`` ``R_LIMIT`` (go on), ``R_STOP`` (trapped) or ``R_FREE``."""
    vx, vy, om = vel[0], vel[1], vel[3]
    trap_count, gentle = hold
    if n_overlap > 0:
        jumped, jumps, coarse, covered, at_dt, sustained, episodes, contact = tally
        contact += n_sub
        if not was_overlapping:
            episodes += 1
        tally = jumped, jumps, coarse, covered, at_dt, sustained, episodes, contact
        if p.mode == MODE_FAST:
            gentle = gentle + n_sub if vn2_max < c[5] else 0
        trap_count = trap_count_after(trap_count, n_sub, vx, vy, om, c[3], p.trap_speed2)
        reason = R_STOP if trap_count >= p.trap_steps else R_LIMIT
        return reason, (trap_count, gentle), tally
    if p.mode != MODE_VERLET and flight_is_safe(vx, vy, om, p.half_length, p.radius, p.g,
                                                p.dt, near_left, min_q2):
        return R_FREE, (0, gentle), tally
    return R_LIMIT, (0, gentle), tally


@jit
def _contains(ids, n, value):
    """Whether ``value`` is among ``ids[:n]``."""
    for i in range(n):
        if ids[i] == value:
            return True
    return False
