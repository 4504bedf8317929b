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
from .flight import free_flight_steps
from .forces import STATUS_NONFINITE, STATUS_RUNNING
from .geometry import segment_distance_sq
from .layout import (
    F_CTH,
    F_CVY,
    F_CX,
    F_CY,
    F_DISP_FAR,
    F_DISP_NEAR,
    F_OM,
    F_SHIFTX,
    F_SHIFTY,
    F_TH,
    F_UX,
    F_UY,
    F_VX,
    F_VY,
    F_X,
    F_Y,
    I_N_OVERLAP,
    I_NEXT_SAMPLE,
    I_STATUS,
    I_STEP,
    I_TRAP_COUNT,
    K_MIN,
    MODE_VERLET,
    ORIGIN_GRID,
    P_BOX,
    P_DT,
    P_G,
    P_HALF_LENGTH,
    P_MARGIN_FAR,
    P_MARGIN_NEAR,
    P_RADIUS,
    R_FREE,
    S_FAR_BUILDS,
    S_JUMPED,
    S_JUMPS,
    S_NEAR_BUILDS,
)
from .neighbors import query_capsule
from .stepping import integrate_steps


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
              hist_id, hist_xi, hist_seen, con, con_id, out, out_nc):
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
            n_jump = free_flight_steps(
                fst[F_X], fst[F_Y], fst[F_UX], fst[F_UY], fst[F_VX], fst[F_VY], fst[F_OM],
                far_x, far_y, n_far, h, r, g, dt, margin_far - fst[F_DISP_FAR])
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
                                 near_x, near_y, near_id, n_near, hist_id, hist_xi, hist_seen,
                                 con, con_id)
        if reason == R_FREE:
            planning = True

    # the final state after the last step is a sample if it falls on the grid
    n = ist[I_STEP]
    i_sample = ist[I_NEXT_SAMPLE]
    if i_sample < n_samples and n == i_sample * sample_every:
        _record(out, out_nc, i_sample, fst[F_X], fst[F_Y], fst[F_TH], fst[F_VX],
                fst[F_VY], fst[F_OM], fst[F_SHIFTX], fst[F_SHIFTY], ist[I_N_OVERLAP])
        ist[I_NEXT_SAMPLE] = i_sample + 1
