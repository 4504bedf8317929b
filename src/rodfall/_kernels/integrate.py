"""Velocity Verlet with exact free-flight jumps, trapping and sampling.

One call advances the run from step ``ist[N]`` to ``n_stop`` (or trapping, or an
error). The Python layer calls it in chunks so it can show progress; everything a
chunk needs to continue is carried in the small arrays ``fst``, ``ist`` and the
friction history, so the chunking never changes the trajectory beyond rounding.

Neighbour lists are two-level and conservative. The *far* list holds every obstacle
within ``d/2 + M`` of the center line when it was built (from the cell grid); the
*near* list, filtered from it, those within ``d/2 + m``. ``disp_*`` bound how far any
center-line point moved since each list was built (``|dx| + |dy| + (l/2)|dtheta|``
per step or jump), so a list stays exact while its margin exceeds that bound.
"""

import math

import numpy as np

from . import jit
from .forces import (
    PENETRATION_Q2,
    STATUS_HISTORY_FULL,
    STATUS_NONFINITE,
    STATUS_PENETRATED,
    STATUS_RUNNING,
    STATUS_TRAPPED,
    drop_separated,
    pair_friction_force,
    pair_geometry,
    pair_normal_force,
)
from .geometry import safe_free_steps, segment_distance_sq
from .neighbors import query_capsule

# Layout of the parameter vector ``par``.
P_HALF_LENGTH, P_RADIUS, P_M, P_INERTIA, P_G, P_K, P_ETA, P_KT, P_ETAT, P_MU = range(10)
P_DT, P_MARGIN_FAR, P_MARGIN_NEAR, P_TRAP_SPEED2, P_SPEED_ARM, P_BOX = range(10, 16)
N_PAR = 16
# Layout of the float state ``fst``: position in a local frame whose origin, on the
# ORIGIN_GRID, is ``F_SHIFT*`` in unwrapped coordinates (so contacts use small numbers),
# velocities, the force at the step, the axis ``u``, the Kahan compensations, and the
# displacement bounds of the neighbour lists.
F_X, F_Y, F_TH, F_VX, F_VY, F_OM, F_FX, F_FY, F_TAU, F_SHIFTX, F_SHIFTY = range(11)
F_UX, F_UY, F_CX, F_CY, F_CTH, F_CVY, F_DISP_FAR, F_DISP_NEAR, F_STIFFNESS = range(11, 20)
N_FST = 20
# Layout of the integer state ``ist``.
I_STEP, I_TRAP_COUNT, I_NEXT_SAMPLE, I_STATUS, I_N_OVERLAP, I_N_HIST, I_CONTACT_AGE = range(7)
N_IST = 7
# Layout of the counters ``stats``.
S_INTEGRATED, S_JUMPED, S_JUMPS, S_EPISODES, S_CONTACT_STEPS, S_FAR_BUILDS, S_NEAR_BUILDS = (
    range(7)
)
S_COARSE_STEPS, S_COARSE_COVERED = 7, 8
N_STATS = 9
#: Integration modes: step every dt; exact free-flight jumps; jumps plus coarse steps
#: through sustained contacts.
MODE_VERLET, MODE_EXACT, MODE_FAST = 0, 1, 2
#: Fast mode: a contact counts as sustained after this many steps (about 7 damping times
#: 2 m / eta of the paper's contact, so the impact oscillation has decayed 1000-fold) ...
SETTLE_STEPS = 1000
#: ... and is then stepped with at most this many dt per step, keeping
#: omega_max * step <= FAST_OMEGA_STEP (velocity Verlet is stable below 2).
FAST_MAX_STEPS = 64
FAST_OMEGA_STEP = 1.0

#: Smallest jump worth planning, and the free-flight margin (in steps) that ends stepping.
K_MIN = 16
K_EXIT = 32
#: The axis is rotated incrementally each step and recomputed from theta every this many
#: steps (a power of two), so both methods resynchronise at the same steps.
AXIS_RESYNC = 4096
#: Spacing of the local origins (a power of two, so moving the origin is exact).
ORIGIN_GRID = 2.0**-20
#: Why :func:`integrate_steps` returned.
R_LIMIT, R_NEAR_LIST, R_FREE, R_STOP = range(4)


@jit
def _record(out, out_nc, i, x, y, th, vx, vy, om, shift_x, shift_y, n_overlap):
    out[i, 0] = x + shift_x
    out[i, 1] = y + shift_y
    out[i, 2] = th
    out[i, 3] = vx
    out[i, 4] = vy
    out[i, 5] = om
    out_nc[i] = n_overlap


@jit
def _finite(x, y, th, vx, vy, om):
    return (math.isfinite(x) and math.isfinite(y) and math.isfinite(th)
            and math.isfinite(vx) and math.isfinite(vy) and math.isfinite(om))


@jit
def _wrap(coordinate, box):
    """``coordinate mod box`` in ``[0, box)``, exactly (fmod is exact)."""
    w = np.fmod(coordinate, box)
    return w + box if w < 0.0 else w


@jit
def _min_q2(x, y, ux, uy, half_length, cand_x, cand_y, n):
    best = math.inf
    for j in range(n):
        q2 = segment_distance_sq(cand_x[j] - x, cand_y[j] - y, ux, uy, half_length)
        if q2 < best:
            best = q2
    return best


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
def coarse_substeps(stiffness, dt, n_left, vx, vy, om, h, g, r, min_q2, near_left):
    """Number of dt in the next coarse step of a sustained contact (1 when none is safe).

    ``stiffness`` bounds ``omega_max^2`` of the contact modes; the step must also stay
    clear of every obstacle not yet touched: none can be reached within it.
    """
    n_sub = FAST_MAX_STEPS
    if stiffness > 0.0:
        n_sub = min(n_sub, int(FAST_OMEGA_STEP / (math.sqrt(stiffness) * dt)))
    gap = min(math.sqrt(min_q2) - r, near_left)
    # half the free-flight bound: contact forces act during the step too
    n_sub = min(n_sub, n_left, safe_free_steps(0.5 * gap, abs(vx) + abs(vy), abs(om), h, g, dt))
    return max(n_sub, 1)


@jit
def integrate_steps(fst, ist, stats, par, n_limit, mode, trap_steps,
                    near_x, near_y, near_id, n_near, hist_id, hist_xi, hist_seen):
    """Velocity-Verlet steps at ``dt`` until ``n_limit``, an event, or the near list expires.

    In ``MODE_FAST``, a contact that has lasted ``SETTLE_STEPS`` (its impact oscillation
    has damped out) is integrated with coarse steps of up to ``FAST_MAX_STEPS`` dt, as
    long as ``omega_max * step <= FAST_OMEGA_STEP`` for the stiffest contact mode and no
    other obstacle can be reached within the step (new contacts always start at ``dt``).

    Each step is the LAMMPS order: half kick with the current force, drift, forces from
    the new positions and half-step velocities, half kick. Positions, ``theta`` and
    ``v_y`` (which gravity changes every step) are summed with Kahan compensation: the
    increments per step are ~1e-6 of the values, and plain summation would drift from
    the exact free-flight solution by ~1e-10 per time unit, which contacts amplify.

    Returns one of ``R_LIMIT, R_NEAR_LIST, R_FREE`` (exact and fast modes: free flight
    is safe for ``K_EXIT`` steps) or ``R_STOP`` (``ist[I_STATUS]`` says trapped or broken).
    """
    exact = mode != MODE_VERLET
    fast = mode == MODE_FAST
    h = par[P_HALF_LENGTH]
    r = par[P_RADIUS]
    inv_m = 1.0 / par[P_M]
    inv_i = 1.0 / par[P_INERTIA]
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
    contact_age = ist[I_CONTACT_AGE]
    status = STATUS_RUNNING
    n_start = n
    episodes = 0
    contact_steps = 0
    coarse_steps = 0
    coarse_covered = 0
    free_jumps = 0
    free_jumped = 0
    reason = R_LIMIT
    stiffness = fst[F_STIFFNESS]
    min_q2 = 0.0  # unknown until the first force evaluation: no coarse step before it

    while n < n_limit:
        if disp_near >= margin_near:
            reason = R_NEAR_LIST
            break
        n_sub = 1
        if n_overlap == 0:
            if exact:
                # No contact force: a step of any length is exact while it provably
                # stays clear of every obstacle (the same bound as a jump).
                gap = min(math.sqrt(min_q2) - r, margin_near - disp_near)
                n_sub = safe_free_steps(gap * (1.0 - 1e-9), math.sqrt(vx * vx + vy * vy),
                                        abs(om), h, g, dt)
                n_sub = max(1, min(n_sub, n_limit - n))
                if n_sub > 1:
                    free_jumps += 1
                    free_jumped += n_sub
        elif fast and contact_age >= SETTLE_STEPS:
            n_sub = coarse_substeps(stiffness, dt, n_limit - n, vx, vy, om, h, g, r,
                                    min_q2, margin_near - disp_near)
            if n_sub > 1:
                coarse_steps += 1
                coarse_covered += n_sub
        step = n_sub * dt
        hstep = 0.5 * step
        vx += hstep * fx * inv_m
        vy, cvy = compensated_add(vy, cvy, hstep * (fy * inv_m - g))
        om += hstep * tau * inv_i
        x, cx = compensated_add(x, cx, step * vx)
        y, cy = compensated_add(y, cy, step * vy)
        dth = step * om
        th, cth = compensated_add(th, cth, dth)
        n_before = n
        n += n_sub
        if (n_before ^ n) >= AXIS_RESYNC:
            ux = math.cos(th)
            uy = math.sin(th)
        else:
            ux, uy = rotate_axis(ux, uy, dth)
        moved = step * (abs(vx) + abs(vy) + h * abs(om))
        disp_far += moved
        disp_near += moved
        was_overlapping = n_overlap > 0
        n_overlap_before = n_overlap
        # contact_forces() inline: calling a function with arrays every step costs
        # reference counting that would dominate the step.
        fx = fy = tau = 0.0
        n_overlap = 0
        min_q2 = math.inf
        stiffness = 0.0
        for j in range(n_near):
            s, nx, ny, q2 = pair_geometry(near_x[j] - x, near_y[j] - y, ux, uy, h)
            if q2 >= r2:
                min_q2 = min(min_q2, q2)
                continue
            n_overlap += 1
            if q2 < PENETRATION_Q2 * r2:
                status = STATUS_PENETRATED
                continue
            f_n, unx, uny, q, dfx, dfy, dtau = pair_normal_force(
                s, nx, ny, q2, ux, uy, vx, vy, om, r, k, eta)
            fx += dfx
            fy += dfy
            tau += dtau
            stiffness += inv_m + s * s * inv_i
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
        vx += hstep * fx * inv_m
        vy, cvy = compensated_add(vy, cvy, hstep * (fy * inv_m - g))
        om += hstep * tau * inv_i
        # omega_max^2 <= trace(M^-1 K) = sum_i k (1/m + s_i^2/I) (+ the tangential springs)
        stiffness *= k + k_t if mu > 0.0 else k
        if status != STATUS_RUNNING:
            reason = R_STOP
            break
        if n_overlap > 0:
            contact_steps += n_sub
            if not was_overlapping:
                episodes += 1
            contact_age = contact_age + n_sub if n_overlap <= n_overlap_before else 0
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
            contact_age = 0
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
    ist[I_CONTACT_AGE] = contact_age
    fst[F_STIFFNESS] = stiffness
    stats[S_INTEGRATED] += n - n_start - coarse_covered + coarse_steps - free_jumped
    stats[S_JUMPED] += free_jumped
    stats[S_JUMPS] += free_jumps
    stats[S_COARSE_STEPS] += coarse_steps
    stats[S_COARSE_COVERED] += coarse_covered
    stats[S_EPISODES] += episodes
    stats[S_CONTACT_STEPS] += contact_steps
    return reason


@jit
def _filter_near(x, y, ux, uy, h, reach, far_x, far_y, far_id, n_far,
                 near_x, near_y, near_id):
    reach2 = reach * reach
    n_near = 0
    for j in range(n_far):
        if segment_distance_sq(far_x[j] - x, far_y[j] - y, ux, uy, h) < reach2:
            if n_near == near_x.shape[0]:
                near_x = np.concatenate((near_x, np.empty(n_near)))
                near_y = np.concatenate((near_y, np.empty(n_near)))
                near_id = np.concatenate((near_id, np.empty(n_near, np.int64)))
            near_x[n_near] = far_x[j]
            near_y[n_near] = far_y[j]
            near_id[n_near] = far_id[j]
            n_near += 1
    return n_near, near_x, near_y, near_id


@jit
def free_flight(fst, n_jump, g, dt, half_length):
    """Jump ``n_jump`` collision-free steps at once: velocity Verlet is exact under gravity.

    ``r += v K dt - (g/2)(K dt)^2 e_y``, ``v -= g K dt e_y``, ``theta += omega K dt``.
    Returns the bound on the center-line displacement used by the neighbour lists.
    """
    tk = n_jump * dt
    dx = fst[F_VX] * tk
    dy = fst[F_VY] * tk - 0.5 * g * tk * tk
    dth = fst[F_OM] * tk
    fst[F_X] += dx
    fst[F_Y] += dy
    fst[F_TH] += dth
    fst[F_CX] = fst[F_CY] = fst[F_CTH] = 0.0
    fst[F_VY] -= g * tk
    fst[F_CVY] = 0.0
    fst[F_UX] = math.cos(fst[F_TH])
    fst[F_UY] = math.sin(fst[F_TH])
    return abs(dx) + abs(dy) + half_length * abs(dth)


@jit
def run_chunk(fst, ist, stats, par, n_stop, trap_steps, sample_every, mode,
              xy_sorted, ids_sorted, cell_start, n_cells,
              hist_id, hist_xi, hist_seen, out, out_nc):
    """Advance one run to step ``n_stop``; see the module docstring for the arrays."""
    h = par[P_HALF_LENGTH]
    r = par[P_RADIUS]
    g = par[P_G]
    dt = par[P_DT]
    margin_far = par[P_MARGIN_FAR]
    margin_near = par[P_MARGIN_NEAR]
    box = par[P_BOX]
    n_samples = out.shape[0]

    far_x = np.empty(64)
    far_y = np.empty(64)
    far_id = np.empty(64, dtype=np.int64)
    near_x = np.empty(16)
    near_y = np.empty(16)
    near_id = np.empty(16, dtype=np.int64)
    n_far = 0
    n_near = 0
    fst[F_DISP_FAR] = math.inf
    fst[F_DISP_NEAR] = math.inf
    planning = mode != MODE_VERLET and ist[I_N_OVERLAP] == 0

    while ist[I_STEP] < n_stop and ist[I_STATUS] == STATUS_RUNNING:
        n = ist[I_STEP]
        i_sample = ist[I_NEXT_SAMPLE]
        next_sample = i_sample * sample_every if i_sample < n_samples else -1
        if n == next_sample:
            if not _finite(fst[F_X], fst[F_Y], fst[F_TH], fst[F_VX], fst[F_VY], fst[F_OM]):
                ist[I_STATUS] = STATUS_NONFINITE
                break
            _record(out, out_nc, i_sample, fst[F_X], fst[F_Y], fst[F_TH], fst[F_VX],
                    fst[F_VY], fst[F_OM], fst[F_SHIFTX], fst[F_SHIFTY], ist[I_N_OVERLAP])
            ist[I_NEXT_SAMPLE] = i_sample = i_sample + 1
            next_sample = i_sample * sample_every if i_sample < n_samples else -1
        if ist[I_STATUS] != STATUS_RUNNING:
            break

        # -- keep the neighbour lists exact -----------------------------------------------
        disp_far = fst[F_DISP_FAR]
        if planning:
            rebuild_far = disp_far > 0.5 * margin_far
        else:
            rebuild_far = (fst[F_DISP_NEAR] >= margin_near
                           and disp_far + margin_near >= margin_far)
        if rebuild_far:
            if not _finite(fst[F_X], fst[F_Y], fst[F_TH], fst[F_VX], fst[F_VY], fst[F_OM]):
                ist[I_STATUS] = STATUS_NONFINITE
                break
            # Move the local origin next to the rod by a multiple of ORIGIN_GRID, which
            # is exact, so both methods keep identical physics whenever they recentre.
            kx = round(fst[F_X] / ORIGIN_GRID) * ORIGIN_GRID
            ky = round(fst[F_Y] / ORIGIN_GRID) * ORIGIN_GRID
            fst[F_X] -= kx
            fst[F_Y] -= ky
            fst[F_SHIFTX] += kx
            fst[F_SHIFTY] += ky
            n_far, far_x, far_y, far_id = query_capsule(
                fst[F_X], fst[F_Y], _wrap(fst[F_SHIFTX], box), _wrap(fst[F_SHIFTY], box),
                fst[F_UX], fst[F_UY], h, r + margin_far, xy_sorted, ids_sorted,
                cell_start, n_cells, box, far_x, far_y, far_id)
            fst[F_DISP_FAR] = 0.0
            fst[F_DISP_NEAR] = math.inf
            stats[S_FAR_BUILDS] += 1
        if not planning and fst[F_DISP_NEAR] >= margin_near:
            n_near, near_x, near_y, near_id = _filter_near(
                fst[F_X], fst[F_Y], fst[F_UX], fst[F_UY], h, r + margin_near,
                far_x, far_y, far_id, n_far, near_x, near_y, near_id)
            fst[F_DISP_NEAR] = 0.0
            stats[S_NEAR_BUILDS] += 1

        if planning:
            # -- exact free flight: jump as many steps as provably stay collision-free ---
            q2 = _min_q2(fst[F_X], fst[F_Y], fst[F_UX], fst[F_UY], h, far_x, far_y, n_far)
            gap = min(math.sqrt(q2) - r, margin_far - fst[F_DISP_FAR])
            speed = math.sqrt(fst[F_VX] ** 2 + fst[F_VY] ** 2)
            n_jump = safe_free_steps(gap * (1.0 - 1e-9), speed, abs(fst[F_OM]), h, g, dt)
            n_jump = min(n_jump, n_stop - n)
            if n_jump < K_MIN:
                planning = False
                continue
            while next_sample >= 0 and next_sample <= n + n_jump:
                tk = (next_sample - n) * dt
                _record(out, out_nc, i_sample, fst[F_X] + fst[F_VX] * tk,
                        fst[F_Y] + fst[F_VY] * tk - 0.5 * g * tk * tk,
                        fst[F_TH] + fst[F_OM] * tk, fst[F_VX], fst[F_VY] - g * tk,
                        fst[F_OM], fst[F_SHIFTX], fst[F_SHIFTY], 0)
                i_sample += 1
                next_sample = i_sample * sample_every if i_sample < n_samples else -1
            ist[I_NEXT_SAMPLE] = i_sample
            moved = free_flight(fst, n_jump, g, dt, h)
            fst[F_DISP_FAR] += moved
            fst[F_DISP_NEAR] += moved
            ist[I_STEP] = n + n_jump
            ist[I_TRAP_COUNT] = 0
            stats[S_JUMPED] += n_jump
            stats[S_JUMPS] += 1
            continue

        # -- contact or near contact: step every dt ----------------------------------------
        n_limit = n_stop if next_sample < 0 else min(n_stop, next_sample)
        reason = integrate_steps(fst, ist, stats, par, n_limit, mode, trap_steps,
                                 near_x, near_y, near_id, n_near, hist_id, hist_xi, hist_seen)
        if reason == R_FREE:
            planning = True

    # the final state after the last step is a sample if it falls on the grid
    n = ist[I_STEP]
    i_sample = ist[I_NEXT_SAMPLE]
    if i_sample < n_samples and n == i_sample * sample_every:
        _record(out, out_nc, i_sample, fst[F_X], fst[F_Y], fst[F_TH], fst[F_VX],
                fst[F_VY], fst[F_OM], fst[F_SHIFTX], fst[F_SHIFTY], ist[I_N_OVERLAP])
        ist[I_NEXT_SAMPLE] = i_sample + 1
