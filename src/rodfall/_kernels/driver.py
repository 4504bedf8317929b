"""The run driver: one kernel call advances a run to a given step.

It alternates exact free-flight jumps (:mod:`.flight`) with stepping near obstacles
(:mod:`.stepping`), keeps the neighbour lists exact (:mod:`.neighbors`), and writes the
samples (:mod:`.sampling`). The Python layer calls it in chunks of a fixed number of
steps (``engine.CHUNK_STEPS``) so it can show progress; everything a chunk needs to
continue is carried in the state record, the counters and the friction history. A chunk
boundary recentres the frame and rebuilds the lists, which changes the trajectory at
rounding level (and contacts amplify it), so ``CHUNK_STEPS`` is part of the algorithm
that the pinned checksums fix; the progress bar never changes it. A call that stops
because the neighbour lists outgrew their buffers is not such a boundary: it returns at
a far-list rebuild, before changing anything, and the next call repeats that rebuild
(its displacement bounds start infinite) in the same mode, planning or stepping.
"""

import math

import numpy as np

from . import jit
from .contact import exit_contact
from .flight import K_MIN, free_flight_steps, jump
from .neighbors import filter_near, query_capsule
from .records import (
    MODE_VERLET,
    R_CONTACT,
    R_FREE,
    RESUME_KEEP_PLANNING,
    RESUME_KEEP_STEPPING,
    RESUME_NONE,
    RESUME_PLANNING,
    RESUME_STEPPING,
    STATUS_NONFINITE,
    STATUS_PENETRATED,
    STATUS_RUNNING,
)
from .sampling import is_finite, record_flight_samples, record_sample
from .stepping import integrate_steps

#: What ``run_chunk(..., batched=True)`` returns when the lanes are to take the next step.
IN_CONTACT = -1

#: Spacing of the local origins (a power of two, so moving the origin is exact).
ORIGIN_GRID = 2.0**-20


@jit
def _wrap(coordinate, box):
    """``coordinate mod box`` in ``[0, box)``, exactly (fmod is exact)."""
    w = np.fmod(coordinate, box)
    return w + box if w < 0.0 else w


@jit
def _origin_shift(rod):
    """The move ``(kx, ky)`` of the local origin next to the rod: a multiple of
    ORIGIN_GRID, so that moving it is exact and every method keeps identical physics
    whenever it recentres."""
    return (round(rod.x / ORIGIN_GRID) * ORIGIN_GRID,
            round(rod.y / ORIGIN_GRID) * ORIGIN_GRID)


@jit
def _next_sample(i_sample, n_samples, sample_every):
    return i_sample * sample_every if i_sample < n_samples else -1


@jit
def run_chunk(state, counters, p, n_stop, xy_sorted, ids_sorted, cell_start, n_cells,
              far_x, far_y, far_id, near_x, near_y, near_id, near_touch, hist_id, hist_xi,
              hist_seen, con, con_id, con_before, out, out_nc, batched=False):
    """Advance the run in ``state[0]`` to step ``n_stop`` (or trapping, or an error).

    ``xy_sorted, ids_sorted, cell_start, n_cells`` are the obstacle field's cell grid;
    ``far_*`` and ``near_*`` (all six one length: the near list is filtered from the
    far one) hold the neighbour lists, ``near_touch`` which near obstacles touch (as
    the last step found them); ``hist_*`` the
    friction springs; ``con, con_id, con_before`` the fast method's contacts; ``out``
    (n_samples, 6) and ``out_nc`` (n_samples,) receive the samples.

    Returns 0, or the far list's length when it outgrew the list buffers: the run then
    stopped just before that list (the state says how to resume), and the caller grows
    the buffers and calls again with the same ``n_stop``, which continues the run
    exactly as if they had been long enough.

    ``batched`` (exact and velocity-Verlet methods without friction): return
    ``IN_CONTACT`` before a velocity-Verlet step in contact instead of taking it, with the
    lists' lengths and the step limit in the state (``n_far, n_near, n_limit``); the lanes
    (:mod:`.lanes`) take the contact steps and hand the run back with ``resume`` set to
    ``RESUME_KEEP_*``, and a call with the same ``n_stop`` goes on with the same lists, as
    if it had taken those steps itself.
    """
    rod = state[0]
    ctr = counters[0]
    h = p.half_length
    n_samples = out.shape[0]
    n_far = n_near = 0
    if rod.resume == RESUME_KEEP_PLANNING or rod.resume == RESUME_KEEP_STEPPING:
        # back from the lanes: the lists are as they were
        planning = rod.resume == RESUME_KEEP_PLANNING
        n_far, n_near = rod.n_far, rod.n_near
        rod.resume = RESUME_NONE
    else:
        rod.disp_far = math.inf
        rod.disp_near = math.inf
        if rod.resume != RESUME_NONE:  # after the lists outgrew their buffers
            planning = rod.resume == RESUME_PLANNING
            rod.resume = RESUME_NONE
        else:
            planning = p.mode != MODE_VERLET and rod.n_overlap == 0

    while rod.step < n_stop and rod.status == STATUS_RUNNING:
        n = rod.step
        next_sample = _next_sample(rod.next_sample, n_samples, p.sample_every)
        if n == next_sample:
            if not is_finite(rod):
                rod.status = STATUS_NONFINITE
                break
            record_sample(out, out_nc, rod.next_sample, rod)
            rod.next_sample += 1
            next_sample = _next_sample(rod.next_sample, n_samples, p.sample_every)

        # -- keep the neighbour lists exact -----------------------------------------------
        if planning:
            rebuild_far = rod.disp_far > 0.5 * p.margin_far
        else:
            rebuild_far = (rod.disp_near >= p.margin_near
                           and rod.disp_far + p.margin_near >= p.margin_far)
        if rebuild_far:
            if not is_finite(rod):
                rod.status = STATUS_NONFINITE
                break
            kx, ky = _origin_shift(rod)
            n_far = query_capsule(
                rod.x - kx, rod.y - ky, _wrap(rod.shift_x + kx, p.box),
                _wrap(rod.shift_y + ky, p.box), rod.ux, rod.uy, h, p.radius + p.margin_far,
                xy_sorted, ids_sorted, cell_start, n_cells, p.box, far_x, far_y, far_id)
            if n_far > far_x.shape[0]:  # stop before the list; this step's sample is taken
                rod.resume = RESUME_PLANNING if planning else RESUME_STEPPING
                return n_far
            rod.x -= kx
            rod.y -= ky
            rod.shift_x += kx
            rod.shift_y += ky
            rod.disp_far = 0.0
            rod.disp_near = math.inf
            ctr.far_list_builds += 1
        if not planning and rod.disp_near >= p.margin_near:
            n_near = filter_near(rod.x, rod.y, rod.ux, rod.uy, h, p.radius + p.margin_near,
                                 far_x, far_y, far_id, n_far, near_x, near_y, near_id,
                                 p.radius * p.radius, near_touch)
            rod.disp_near = 0.0
            ctr.near_list_builds += 1

        if planning:
            # -- exact free flight: jump as many steps as provably stay collision-free ---
            n_jump = free_flight_steps(rod.x, rod.y, rod.ux, rod.uy, rod.vx, rod.vy,
                                       rod.omega, far_x, far_y, n_far, h, p.radius, p.g,
                                       p.dt, p.margin_far - rod.disp_far)
            n_jump = min(n_jump, n_stop - n)
            if n_jump < K_MIN:
                planning = False
                continue
            rod.next_sample = record_flight_samples(out, out_nc, rod.next_sample, n, n_jump,
                                                    p.sample_every, rod, p.g, p.dt)
            moved = jump(rod, n_jump, p.g, p.dt, h)
            rod.disp_far += moved
            rod.disp_near += moved
            rod.step = n + n_jump
            rod.trap_count = 0
            ctr.steps_jumped += n_jump
            ctr.n_jumps += 1
            continue

        # -- near obstacles: steps of dt, exact free multi-steps, sustained steps ----------
        n_limit = n_stop if next_sample < 0 else min(n_stop, next_sample)
        reason = integrate_steps(state, counters, p, n_limit, near_x, near_y, near_id,
                                 near_touch, n_near, hist_id, hist_xi, hist_seen, con, con_id,
                                 con_before, batched)
        if reason == R_FREE:
            planning = True
        elif reason == R_CONTACT:
            rod.n_far, rod.n_near, rod.n_limit = n_far, n_near, n_limit
            return IN_CONTACT
        elif rod.status == STATUS_PENETRATED:
            rod.exit_overlap, rod.exit_vn = exit_contact(rod, p, near_x, near_y, n_near)

    # the final state after the last step is a sample if it falls on the grid
    i_sample = rod.next_sample
    if i_sample < n_samples and rod.step == i_sample * p.sample_every:
        record_sample(out, out_nc, i_sample, rod)
        rod.next_sample = i_sample + 1
    return 0
