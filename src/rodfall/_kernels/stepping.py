"""A stretch of velocity-Verlet steps at ``dt`` (coarse steps in the fast mode)."""

import math

import numpy as np

from . import jit
from .flight import free_flight_steps
from .forces import (
    PENETRATION_Q2,
    STATUS_HISTORY_FULL,
    STATUS_PENETRATED,
    STATUS_RUNNING,
    STATUS_TRAPPED,
    drop_separated,
    pair_friction_force,
    pair_geometry,
    pair_normal_force,
)
from .geometry import safe_free_steps
from .implicit import MAX_CONTACTS, implicit_contact_kick, overlap_curvature
from .layout import (
    AXIS_RESYNC,
    F_CTH,
    F_CVY,
    F_CX,
    F_CY,
    F_DISP_FAR,
    F_DISP_NEAR,
    F_FX,
    F_FY,
    F_OM,
    F_STIFFNESS,
    F_TAU,
    F_TH,
    F_UX,
    F_UY,
    F_VX,
    F_VY,
    F_X,
    F_Y,
    FAST_MAX_STEPS,
    FAST_MOVE,
    FAST_OMEGA_STEP,
    GENTLE_SPEED,
    GENTLE_STEPS,
    I_GENTLE,
    I_N_CON,
    I_N_HIST,
    I_N_OVERLAP,
    I_N_TOUCH,
    I_STATUS,
    I_STEP,
    I_TRAP_COUNT,
    IMPLICIT_MAX_STEPS,
    K_EXIT,
    MODE_FAST,
    MODE_VERLET,
    P_DT,
    P_ETA,
    P_ETAT,
    P_G,
    P_HALF_LENGTH,
    P_INERTIA,
    P_K,
    P_KT,
    P_M,
    P_MARGIN_NEAR,
    P_MU,
    P_RADIUS,
    P_SPEED_ARM,
    P_TRAP_SPEED2,
    R_FREE,
    R_LIMIT,
    R_NEAR_LIST,
    R_STOP,
    S_COARSE_COVERED,
    S_COARSE_STEPS,
    S_CONTACT_AT_DT,
    S_CONTACT_STEPS,
    S_EPISODES,
    S_INTEGRATED,
    S_JUMPED,
    S_JUMPS,
    S_SUSTAINED_AT_DT,
)


@jit
def compensated_add(value, compensation, increment):
    """Kahan summation: ``value + increment`` carrying the lost low-order bits."""
    y = increment - compensation
    t = value + y
    return t, (t - value) - y


@jit
def rotate_axis(ux, uy, angle):
    """Rotate the unit vector ``(ux, uy)`` by a small ``angle`` (Taylor to double precision)."""
    if abs(angle) > 1e-3:
        c = math.cos(angle)
        s = math.sin(angle)
    else:
        a2 = angle * angle
        c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0))
        s = angle * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)))
    return ux * c - uy * s, ux * s + uy * c


@jit
def coarse_substeps(implicit, stiffness, dt, n_left, vx, vy, om, h, g, r, min_q2, near_left):
    """Number of dt in the next coarse step of a sustained contact (1 when none is safe).

    A backward-Euler step (``implicit``) is stable at any length; a velocity-Verlet
    one needs ``omega_max * step <= FAST_OMEGA_STEP``, with ``stiffness`` bounding
    ``omega_max^2``. Either moves no point of the rod farther than ``FAST_MOVE * d``
    and must stay clear of every obstacle not yet touched: none can be reached within it.
    """
    if implicit:
        n_sub = IMPLICIT_MAX_STEPS
    else:
        n_sub = FAST_MAX_STEPS
        if stiffness > 0.0:
            n_sub = min(n_sub, int(FAST_OMEGA_STEP / (math.sqrt(stiffness) * dt)))
    speed = abs(vx) + abs(vy) + h * abs(om)
    if speed * n_sub * dt > FAST_MOVE * 2.0 * r:
        n_sub = int(FAST_MOVE * 2.0 * r / (speed * dt))
    gap = min(math.sqrt(min_q2) - r, near_left)
    # half the free-flight bound: contact forces act during the step too
    n_sub = min(n_sub, n_left, safe_free_steps(0.5 * gap, abs(vx) + abs(vy), abs(om), h, g, dt))
    return max(n_sub, 1)


@jit
def nearest_untouched_q2(x, y, ux, uy, h, r2, near_x, near_y, n_near):
    """Smallest ``q^2`` of the near obstacles not touching the rod (``inf`` if none)."""
    best = math.inf
    for j in range(n_near):
        q2 = pair_geometry(near_x[j] - x, near_y[j] - y, ux, uy, h)[3]
        if r2 <= q2 < best:
            best = q2
    return best


@jit
def integrate_steps(fst, ist, stats, par, n_limit, mode, trap_steps,
                    near_x, near_y, near_id, n_near, hist_id, hist_xi, hist_seen,
                    con, con_id):
    """Velocity-Verlet steps at ``dt`` until ``n_limit``, an event, or the near list expires.

    In ``MODE_FAST``, a contact counts as sustained once every overlapping obstacle's
    normal velocity stayed below ``GENTLE_SPEED`` for ``GENTLE_STEPS`` steps (no impact
    in progress) and stays so until an obstacle not touched before is hit faster than
    that. Sustained frictionless contacts are integrated with backward-Euler steps
    (:func:`rodfall._kernels.implicit.implicit_contact_kick`) of up to
    ``IMPLICIT_MAX_STEPS`` dt; with friction, with velocity-Verlet steps of up to
    ``FAST_MAX_STEPS`` dt and ``omega_max * step <= FAST_OMEGA_STEP``. Either kind moves
    no rod point farther than ``FAST_MOVE * d`` and cannot reach an obstacle not yet
    touched (a new contact is met within a single dt). ``con`` and ``con_id`` carry
    the pushing contacts ``(G, f_n)`` and the ids of the touching obstacles from one
    call to the next (counts in ``ist[I_N_CON]``, ``ist[I_N_TOUCH]``).

    Each velocity-Verlet step is the LAMMPS order: half kick with the current force,
    drift, forces from the new positions and half-step velocities, half kick. Positions,
    ``theta`` and ``v_y`` (which gravity changes every step) are summed with Kahan
    compensation: the increments per step are ~1e-6 of the values, and plain summation
    would drift from the exact free-flight solution by ~1e-10 per time unit, which
    contacts amplify.

    Returns one of ``R_LIMIT, R_NEAR_LIST, R_FREE`` (exact and fast modes: free flight
    is safe for ``K_EXIT`` steps) or ``R_STOP`` (``ist[I_STATUS]`` says trapped or broken).
    """
    exact = mode != MODE_VERLET
    fast = mode == MODE_FAST
    h = par[P_HALF_LENGTH]
    r = par[P_RADIUS]
    m = par[P_M]
    inertia = par[P_INERTIA]
    inv_m = 1.0 / m
    inv_i = 1.0 / inertia
    g = par[P_G]
    k = par[P_K]
    eta = par[P_ETA]
    k_t = par[P_KT]
    eta_t = par[P_ETAT]
    mu = par[P_MU]
    dt = par[P_DT]
    margin_near = par[P_MARGIN_NEAR]
    trap_speed2 = par[P_TRAP_SPEED2]
    arm2 = par[P_SPEED_ARM] ** 2
    r2 = r * r
    hdt = 0.5 * dt
    t_exit = K_EXIT * dt
    exit_gravity = 0.5 * g * t_exit * t_exit

    x, y, th = fst[F_X], fst[F_Y], fst[F_TH]
    cx, cy, cth = fst[F_CX], fst[F_CY], fst[F_CTH]
    vx, vy, om = fst[F_VX], fst[F_VY], fst[F_OM]
    cvy = fst[F_CVY]
    fx, fy, tau = fst[F_FX], fst[F_FY], fst[F_TAU]
    ux, uy = fst[F_UX], fst[F_UY]
    disp_far, disp_near = fst[F_DISP_FAR], fst[F_DISP_NEAR]
    n = ist[I_STEP]
    trap_count = ist[I_TRAP_COUNT]
    n_overlap = ist[I_N_OVERLAP]
    n_hist = ist[I_N_HIST]
    gentle = ist[I_GENTLE]
    n_con = ist[I_N_CON]
    n_touch = ist[I_N_TOUCH]
    gentle2 = (GENTLE_SPEED * math.sqrt(g * 2.0 * r) if g > 0.0 else GENTLE_SPEED) ** 2
    status = STATUS_RUNNING
    n_start = n
    episodes = 0
    contact_steps = 0
    coarse_steps = 0
    coarse_covered = 0
    contact_at_dt = 0
    sustained_at_dt = 0
    free_jumps = 0
    free_jumped = 0
    reason = R_LIMIT
    stiffness = fst[F_STIFFNESS]
    implicit_ok = fast and mu == 0.0
    touched_before = np.empty(MAX_CONTACTS, dtype=np.int64)
    # the near list may be new: the coarse steps need the nearest untouched obstacle
    min_q2 = 0.0
    if fast and n_overlap > 0 and gentle >= GENTLE_STEPS:
        min_q2 = nearest_untouched_q2(x, y, ux, uy, h, r2, near_x, near_y, n_near)
    dvx = dvy = dom = lag_x = lag_y = lag_th = 0.0

    while n < n_limit:
        if disp_near >= margin_near:
            reason = R_NEAR_LIST
            break
        n_sub = 1
        implicit = False
        if n_overlap == 0:
            if exact:
                # No contact force: a step of any length is exact while it provably
                # stays clear of every obstacle (the same bound as a jump).
                n_sub = free_flight_steps(x, y, ux, uy, vx, vy, om, near_x, near_y, n_near,
                                          h, r, g, dt, margin_near - disp_near)
                n_sub = max(1, min(n_sub, n_limit - n))
                if n_sub > 1:
                    free_jumps += 1
                    free_jumped += n_sub
        elif fast and gentle >= GENTLE_STEPS:
            implicit = implicit_ok and n_con <= MAX_CONTACTS
            n_sub = coarse_substeps(implicit, stiffness, dt, n_limit - n, vx, vy, om, h, g,
                                    r, min_q2, margin_near - disp_near)
            if implicit:
                dvx, dvy, dom, lag_x, lag_y, lag_th = implicit_contact_kick(
                    con, n_con, fx, fy, tau, vx, vy, om, m, inertia, g, k, eta, n_sub * dt)
            if n_sub > 1:
                coarse_steps += 1
                coarse_covered += n_sub
            else:
                sustained_at_dt += 1
        else:
            contact_at_dt += 1
        if n_sub == 1:
            step = dt
            hstep = hdt
        else:
            step = n_sub * dt
            hstep = 0.5 * step
        if implicit:
            vx += dvx
            vy, cvy = compensated_add(vy, cvy, dvy)
            om += dom
        else:
            vx += hstep * fx * inv_m
            vy, cvy = compensated_add(vy, cvy, hstep * (fy * inv_m - g))
            om += hstep * tau * inv_i
        if implicit:
            x, cx = compensated_add(x, cx, step * (vx - lag_x))
            y, cy = compensated_add(y, cy, step * (vy - lag_y))
            dth = step * (om - lag_th)
        else:
            x, cx = compensated_add(x, cx, step * vx)
            y, cy = compensated_add(y, cy, step * vy)
            dth = step * om
        th, cth = compensated_add(th, cth, dth)
        n += n_sub
        if n_sub > 1 or n & (AXIS_RESYNC - 1) == 0:
            ux = math.cos(th)
            uy = math.sin(th)
        else:
            ux, uy = rotate_axis(ux, uy, dth)
        moved = step * (abs(vx) + abs(vy) + h * abs(om))
        disp_far += moved
        disp_near += moved
        was_overlapping = n_overlap > 0
        # The sum over candidates stays inline: calling a function with arrays every
        # step costs reference counting that would dominate the step.
        fx = fy = tau = 0.0
        n_overlap = 0
        min_q2 = math.inf
        stiffness = 0.0
        vn2_max = 0.0
        if fast:
            n_before = min(n_touch, MAX_CONTACTS)
            for i in range(n_before):
                touched_before[i] = con_id[i]
            n_con = 0
            n_touch = 0
        for j in range(n_near):
            s, nx, ny, q2 = pair_geometry(near_x[j] - x, near_y[j] - y, ux, uy, h)
            if q2 >= r2:
                min_q2 = min(min_q2, q2)
                continue
            n_overlap += 1
            if q2 < PENETRATION_Q2 * r2:
                status = STATUS_PENETRATED
                continue
            f_n, unx, uny, q, v_n, dfx, dfy, dtau = pair_normal_force(
                s, nx, ny, q2, ux, uy, vx, vy, om, r, k, eta)
            fx += dfx
            fy += dfy
            tau += dtau
            if fast:
                stiffness += inv_m + s * s * inv_i
                # After a sustained step only an obstacle not touched before can bring
                # an impact: the others' v_n reflects the step's first-order geometry.
                new = not implicit or n_before == MAX_CONTACTS
                if not new:
                    new = True
                    for i in range(n_before):
                        if touched_before[i] == near_id[j]:
                            new = False
                            break
                if new:
                    vn2_max = max(vn2_max, v_n * v_n)
                if n_touch < MAX_CONTACTS:
                    con_id[n_touch] = near_id[j]
                n_touch += 1
                if f_n > 0.0:
                    if n_con < MAX_CONTACTS:
                        side = ux * uny - uy * unx
                        con[n_con, 0] = unx
                        con[n_con, 1] = uny
                        con[n_con, 2] = s * side
                        con[n_con, 3] = f_n
                        con[n_con, 4] = overlap_curvature(s, unx, uny, q, side, ux, uy,
                                                          vx, vy, om, h)
                    n_con += 1
            if mu > 0.0:
                dfx, dfy, dtau, n_hist, ok = pair_friction_force(
                    near_id[j], s, unx, uny, q, f_n, ux, uy, vx, vy, om, k_t, eta_t, mu,
                    step, hist_id, hist_xi, hist_seen, n_hist, n)
                if not ok:
                    status = STATUS_HISTORY_FULL
                fx += dfx
                fy += dfy
                tau += dtau
        if mu > 0.0 and n_hist > 0:
            n_hist = drop_separated(hist_id, hist_xi, hist_seen, n_hist, n)
        if not implicit:
            vx += hstep * fx * inv_m
            vy, cvy = compensated_add(vy, cvy, hstep * (fy * inv_m - g))
            om += hstep * tau * inv_i
        # omega_max^2 <= trace(M^-1 K) = sum_i k (1/m + s_i^2/I) (+ the tangential springs)
        if fast:
            stiffness *= k + k_t if mu > 0.0 else k
        if status != STATUS_RUNNING:
            reason = R_STOP
            break
        if n_overlap > 0:
            contact_steps += n_sub
            if not was_overlapping:
                episodes += 1
            if fast:
                gentle = gentle + n_sub if vn2_max < gentle2 else 0
            if vx * vx + vy * vy + arm2 * om * om < trap_speed2:
                trap_count += n_sub
                if trap_count >= trap_steps:
                    status = STATUS_TRAPPED
                    reason = R_STOP
                    break
            else:
                trap_count = 0
        else:
            trap_count = 0
            if exact:
                # Free flight is safe for K_EXIT steps if the nearest candidate and the
                # near margin are both farther than the (L1-bounded) reach by then.
                reach = (abs(vx) + abs(vy) + h * abs(om)) * t_exit + exit_gravity
                if reach < margin_near - disp_near and min_q2 > (r + reach) ** 2:
                    reason = R_FREE
                    break

    fst[F_X], fst[F_Y], fst[F_TH] = x, y, th
    fst[F_CX], fst[F_CY], fst[F_CTH] = cx, cy, cth
    fst[F_VX], fst[F_VY], fst[F_OM] = vx, vy, om
    fst[F_CVY] = cvy
    fst[F_FX], fst[F_FY], fst[F_TAU] = fx, fy, tau
    fst[F_UX], fst[F_UY] = ux, uy
    fst[F_DISP_FAR], fst[F_DISP_NEAR] = disp_far, disp_near
    ist[I_STEP] = n
    ist[I_TRAP_COUNT] = trap_count
    ist[I_N_OVERLAP] = n_overlap
    ist[I_N_HIST] = n_hist
    ist[I_STATUS] = status
    ist[I_GENTLE] = gentle
    ist[I_N_CON] = n_con
    ist[I_N_TOUCH] = n_touch
    fst[F_STIFFNESS] = stiffness
    stats[S_INTEGRATED] += n - n_start - coarse_covered + coarse_steps - free_jumped
    stats[S_JUMPED] += free_jumped
    stats[S_JUMPS] += free_jumps
    stats[S_COARSE_STEPS] += coarse_steps
    stats[S_COARSE_COVERED] += coarse_covered
    stats[S_EPISODES] += episodes
    stats[S_CONTACT_STEPS] += contact_steps
    stats[S_CONTACT_AT_DT] += contact_at_dt
    stats[S_SUSTAINED_AT_DT] += sustained_at_dt
    return reason
