"""The run driver: one kernel call advances a run to a given step.

It alternates exact free-flight jumps (:mod:`.flight`) with stepping near obstacles
(:mod:`.stepping`), keeps the neighbour lists exact (:mod:`.neighbors`), and writes the
samples (:mod:`.sampling`). The Python layer calls it in chunks of a fixed number of
steps (``engine.CHUNK_STEPS``) so it can show progress; everything a chunk needs to
continue is carried in the state record (the lists' lengths too), the counters and the
arrays of :class:`~.records.RunArrays`. A chunk boundary recentres the frame and
rebuilds the lists, which changes the trajectory at rounding level (and contacts amplify
it), so ``CHUNK_STEPS`` is part of the algorithm that the pinned checksums fix; the
progress bar never changes it. A call that stops because the neighbour lists outgrew
their buffers is not such a boundary: it returns at a far-list rebuild, before changing
anything, and the next call repeats that rebuild (its displacement bounds start
infinite) in the same mode, planning or stepping.

One pass of the driver's loop is three named phases: the sample due
(:func:`take_sample`), the lists (:func:`keep_lists_exact`), then a jump
(:func:`jump_ahead`) or a stretch of steps (:func:`.stepping.integrate_steps`).

A run's last chunk may end at a step where a run to a longer end would have gone on
with the same lists and a longer jump: with ``anchor`` set (``records.ANCHOR_*``) the
driver returns ``AT_ANCHOR`` just before the first jump that ``n_stop`` cuts short,
leaving the state from which a longer run continues identically, and at ``n_stop`` it
leaves its lists and mode in the state (:mod:`rodfall.resume` continues from either).
"""

import math

import numpy as np

from . import jit
from .contact import exit_contact
from .flight import K_MIN, free_flight_steps, jump
from .neighbors import filter_near, query_capsule
from .records import (
    ANCHOR_OFF,
    ANCHOR_TAKEN,
    ANCHOR_WATCH,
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
#: What ``run_chunk`` returns, with ``anchor == ANCHOR_WATCH``, before a jump that
#: ``n_stop`` would cut short (call again to take it).
AT_ANCHOR = -3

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
def run_chunk(state, counters, p, n_stop, arrays, batched=False):
    """Advance the run in ``state[0]`` to step ``n_stop`` (or trapping, or an error).

    ``arrays`` (:class:`~.records.RunArrays`): the obstacle field's cell grid, the
    neighbour lists, the friction springs, the fast method's contacts and the samples.

    Returns 0, or the far list's length when it outgrew the list buffers: the run then
    stopped just before that list (the state says how to resume), and the caller grows
    the buffers and calls again with the same ``n_stop``, which continues the run
    exactly as if they had been long enough.

    ``batched`` (exact and velocity-Verlet methods without friction): return
    ``IN_CONTACT`` before a velocity-Verlet step in contact instead of taking it, with the
    step limit in the state (``n_limit``); the lanes (:mod:`.lanes`) take the contact
    steps and hand the run back with ``resume`` set to ``RESUME_KEEP_*``, and a call with
    the same ``n_stop`` goes on with the same lists, as if it had taken those steps
    itself.
    """
    rod, ctr = state[0], counters[0]
    planning = resume(rod, p)
    while rod.step < n_stop and rod.status == STATUS_RUNNING:
        next_sample = take_sample(rod, p, arrays.samples)
        if rod.status != STATUS_RUNNING:
            break
        n_far = keep_lists_exact(rod, ctr, p, arrays.grid, arrays.lists, planning)
        if n_far > 0:  # stop before the list; this step's sample is taken
            return n_far
        if rod.status != STATUS_RUNNING:
            break
        if planning:
            went = jump_ahead(rod, ctr, p, arrays.lists, arrays.samples, n_stop)
            if went == AT_ANCHOR:
                return AT_ANCHOR
            planning = went == 1
            continue
        # -- near obstacles: steps of dt, exact free multi-steps, sustained steps ----------
        n_limit = n_stop if next_sample < 0 else min(n_stop, next_sample)
        reason = integrate_steps(state, counters, p, n_limit, arrays.lists, arrays.friction,
                                 arrays.contacts, batched)
        if reason == R_FREE:
            planning = True
        elif reason == R_CONTACT:
            rod.n_limit = n_limit
            return IN_CONTACT
        elif rod.status == STATUS_PENETRATED:
            rod.exit_overlap, rod.exit_vn = exit_contact(rod, p, arrays.lists)
    if rod.anchor != ANCHOR_OFF and rod.step == n_stop and rod.status == STATUS_RUNNING:
        # the run's end, to be continued: with these lists, in this mode
        rod.resume = RESUME_KEEP_PLANNING if planning else RESUME_KEEP_STEPPING
    # the final state after the last step is a sample if it falls on the grid
    out, out_nc = arrays.samples
    i_sample = rod.next_sample
    if i_sample < out.shape[0] and rod.step == i_sample * p.sample_every:
        record_sample(out, out_nc, i_sample, rod)
        rod.next_sample = i_sample + 1
    return 0


@jit(inline="always")
def resume(rod, p):
    """Where a call starts: planning a jump or stepping. Back from the lanes the lists are
    as they were; otherwise they are rebuilt first (their displacement bounds infinite)."""
    mode = rod.resume
    rod.resume = RESUME_NONE
    if mode == RESUME_KEEP_PLANNING or mode == RESUME_KEEP_STEPPING:
        return mode == RESUME_KEEP_PLANNING
    rod.disp_far = math.inf
    rod.disp_near = math.inf
    rod.n_far = rod.n_near = 0
    if mode != RESUME_NONE:  # after the lists outgrew their buffers
        return mode == RESUME_PLANNING
    return p.mode != MODE_VERLET and rod.n_overlap == 0


@jit(inline="always")
def take_sample(rod, p, samples):
    """Record the sample due at this step, if one is; returns the step of the next sample
    (-1 if none is left). A state that is not finite stops the run instead."""
    out, out_nc = samples
    n_samples = out.shape[0]
    next_sample = _next_sample(rod.next_sample, n_samples, p.sample_every)
    if rod.step == next_sample:
        if not is_finite(rod):
            rod.status = STATUS_NONFINITE
            return next_sample
        record_sample(out, out_nc, rod.next_sample, rod)
        rod.next_sample += 1
        next_sample = _next_sample(rod.next_sample, n_samples, p.sample_every)
    return next_sample


@jit(inline="always")
def keep_lists_exact(rod, ctr, p, grid, lists, planning):
    """Rebuild the far list (recentring the frame) and the near list where their margins
    are used up. Returns 0, or the far list's length when it outgrew the buffers (the run
    stops before it, ``resume`` says how to go on). A state that is not finite stops the
    run instead of a far list."""
    if planning:
        rebuild_far = rod.disp_far > 0.5 * p.margin_far
    else:
        rebuild_far = (rod.disp_near >= p.margin_near
                       and rod.disp_far + p.margin_near >= p.margin_far)
    if rebuild_far:
        if not is_finite(rod):
            rod.status = STATUS_NONFINITE
            return 0
        kx, ky = _origin_shift(rod)
        segment = (rod.x - kx, rod.y - ky, rod.ux, rod.uy, p.half_length,
                   p.radius + p.margin_far)
        origin = (_wrap(rod.shift_x + kx, p.box), _wrap(rod.shift_y + ky, p.box))
        n_far = query_capsule(segment, origin, grid, p.box, lists.far_x, lists.far_y,
                              lists.far_id)
        if n_far > lists.far_x.shape[0]:
            rod.resume = RESUME_PLANNING if planning else RESUME_STEPPING
            return n_far
        rod.n_far = n_far
        rod.x -= kx
        rod.y -= ky
        rod.shift_x += kx
        rod.shift_y += ky
        rod.disp_far = 0.0
        rod.disp_near = math.inf
        ctr.far_list_builds += 1
    if not planning and rod.disp_near >= p.margin_near:
        rod.n_near = filter_near(rod, p, lists)
        rod.disp_near = 0.0
        ctr.near_list_builds += 1
    return 0


@jit(inline="always")
def jump_ahead(rod, ctr, p, lists, samples, n_stop):
    """Exact free flight: jump as many steps as provably stay collision-free (the far
    list's bound), filling the samples inside. Returns 1 to go on planning, 0 when no
    jump of ``K_MIN`` steps is safe (stepping takes over), or ``AT_ANCHOR`` (nothing
    done) before a jump that ``n_stop`` cuts short in a chunk that watches for it."""
    n = rod.step
    motion = (rod.x, rod.y, rod.ux, rod.uy, rod.vx, rod.vy, rod.omega)
    n_jump = free_flight_steps(motion, lists.far_x, lists.far_y, rod.n_far, p.half_length,
                               p.radius, p.g, p.dt, p.margin_far - rod.disp_far)
    if n_jump > n_stop - n:
        if rod.anchor == ANCHOR_WATCH:  # a longer run would jump farther: hand over
            rod.anchor = ANCHOR_TAKEN
            rod.resume = RESUME_KEEP_PLANNING
            return AT_ANCHOR
        n_jump = n_stop - n
    if n_jump < K_MIN:
        return 0
    out, out_nc = samples
    rod.next_sample = record_flight_samples(out, out_nc, rod.next_sample, n, n_jump,
                                            p.sample_every, rod, p.g, p.dt)
    moved = jump(rod, n_jump, p.g, p.dt, p.half_length)
    rod.disp_far += moved
    rod.disp_near += moved
    rod.step = n + n_jump
    rod.trap_count = 0
    ctr.steps_jumped += n_jump
    ctr.n_jumps += 1
    return 1
