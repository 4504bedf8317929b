"""The batch driver: up to ``LANES`` runs advanced together, their contact steps in lanes.

Each run is driven as :func:`.driver.run_chunk` drives it alone, chunk by chunk; only
its velocity-Verlet steps in contact are taken by :func:`.lanes.lanes_step`, all lanes
at once. A run hands its next step to the lanes when ``run_chunk(..., batched=True)``
returns ``IN_CONTACT`` and comes back when a lane leaves; in between the driver's free
flight, list rebuilds and samples of the other runs go on one run at a time. Every run
follows the trajectory ``simulate`` gives it to the last bit (``tests/engine/
test_batch.py``).
"""

import numpy as np

from . import jit
from .contact import exit_contact
from .driver import IN_CONTACT, run_chunk
from .flight import flight_is_safe
from .lanes import (
    LANES,
    LEAVE,
    MIN_Q2,
    N_CONST,
    N_ROWS,
    N_SCRATCH,
    PENETRATED,
    lanes_step,
    load_lane,
    store_lane,
)
from .records import (
    MODE_FAST,
    MODE_VERLET,
    RESUME_KEEP_PLANNING,
    RESUME_KEEP_STEPPING,
    STATUS_PENETRATED,
    STATUS_RUNNING,
    STATUS_TRAPPED,
)

#: What ``_drive`` and ``run_lanes`` return when a run's chunk ended and the next is set
#: up: control goes back to Python (for Ctrl-C) between chunks, as in ``simulate``.
CHUNK_END = -2


@jit
def _leave_lane(S, NT, i, step, state, counters, p, lists):
    """Hand lane ``i``'s run back to the driver after its last lane step: the state, the
    counts, and what comes next (stopped, free flight, or more stepping)."""
    rod = state[i]
    taken = step[i] - rod.step
    contact = store_lane(S, NT, i, rod, lists)
    ctr = counters[i]
    ctr.steps_integrated += taken
    ctr.contact_steps_at_dt += taken
    ctr.contact_steps += contact
    ctr.lane_steps += taken
    rod.step = step[i]
    penetrated = S[PENETRATED * LANES + i] > 0.0
    touching = rod.n_overlap > 0 and not penetrated
    rod.resume = RESUME_KEEP_STEPPING
    if penetrated:
        rod.status = STATUS_PENETRATED
        rod.exit_overlap, rod.exit_vn = exit_contact(rod, p, lists)
    elif touching:
        if rod.trap_count >= p.trap_steps:
            rod.status = STATUS_TRAPPED
    elif p.mode != MODE_VERLET and flight_is_safe(
            rod.vx, rod.vy, rod.omega, p.half_length, p.radius, p.g, p.dt,
            p.margin_near - rod.disp_near, S[MIN_Q2 * LANES + i]):
        rod.resume = RESUME_KEEP_PLANNING


@jit
def _drive(i, state, counters, p, arrays, n_stop, n_end, chunk_steps, batched):
    """Drive lane ``i``'s run (as ``simulate`` does, chunk by chunk) until its next step is
    the lanes' (``IN_CONTACT``), it needs longer lists (the far list's length), its chunk
    ended (``CHUNK_END``: the next one is set up) or the run ended (0). Only the exact
    and velocity-Verlet methods without friction are ever batched."""
    batched = batched and p.mode != MODE_FAST and p.mu == 0.0
    code = run_chunk(state[i:i + 1], counters[i:i + 1], p, n_stop[i], arrays, batched)
    if code != 0:
        return code
    rod = state[i]
    if rod.step >= n_end[i] or rod.status != STATUS_RUNNING:
        return 0
    n_stop[i] = min(n_end[i], rod.step + chunk_steps)
    return CHUNK_END


@jit(nrt=True)  # the typed lists' items are reference counted
def run_lanes(state, counters, params, arrays, n_stop, n_end, busy, chunk_steps, batched,
              tally):
    """Advance the runs of the ``busy`` lanes until one of them ends or outgrows its lists.

    ``state, counters`` (LANES,): each lane's ``ROD_STATE`` and ``COUNTERS`` record;
    ``params`` and ``arrays``: typed lists of each lane's ``KernelParams`` (any
    conditions) and :class:`~.records.RunArrays`, as :func:`.driver.run_chunk` takes
    them; ``n_stop, n_end, busy`` (LANES,): the end of each run's current chunk
    (advanced here) and of the run, and which lanes hold a run. ``batched``: contact steps
    in lanes (else each run is driven alone, as ``simulate`` does). ``tally`` (4,) int64
    is added to: lane steps taken (all lanes), steps of lanes in use, lanes leaving, runs
    entering the lanes.

    Returns ``(lane, code)``: that lane's run ended (``code`` 0: trapped, stopped or at
    ``n_end``), its far list needs ``code`` slots (grow its buffers and call again) or its
    chunk ended (``CHUNK_END``: call again); ``(-1, 0)`` when no lane is busy. The other
    runs are left where they can go on.
    """
    K = LANES
    S = np.zeros(N_ROWS * K)
    C = np.zeros(N_CONST * K)
    W = np.zeros(N_SCRATCH * K)
    capacity = 1
    for i in range(K):
        if busy[i]:
            capacity = max(capacity, arrays[i].lists.near_x.shape[0])
    NX = np.zeros(capacity * K)
    NY = np.zeros(capacity * K)
    NT = np.zeros(capacity * K)
    step = np.zeros(K, np.int64)
    n_limit = np.zeros(K, np.int64)
    n_near = np.zeros(K, np.int64)
    in_lanes = np.zeros(K, np.bool_)
    pending = busy.copy()
    while True:
        # the driver's part of each run that is not in a lane
        for i in range(K):
            if not pending[i]:
                continue
            code = _drive(i, state, counters, params[i], arrays[i], n_stop, n_end,
                          chunk_steps, batched)
            if code != IN_CONTACT:
                for other in range(K):  # the others go on from their records next call
                    if in_lanes[other]:
                        _leave_lane(S, NT, other, step, state, counters, params[other],
                                    arrays[other].lists)
                return i, code
            pending[i] = False
            in_lanes[i] = True
            tally[3] += 1
            rod = state[i]
            load_lane(S, C, i, rod, params[i], arrays[i].lists, NX, NY, NT)
            step[i], n_limit[i], n_near[i] = rod.step, rod.n_limit, rod.n_near
        if not in_lanes.any():
            return -1, 0
        # the lanes' part: contact steps until a lane leaves
        n_slots = n_in = 0
        for i in range(K):
            n_slots = max(n_slots, n_near[i])
            n_in += 1 if in_lanes[i] else 0
        ticks = 1
        while lanes_step(S, C, W, step, n_limit, n_near, n_slots, NX, NY, NT) == 0:
            ticks += 1
        tally[0] += ticks * K
        tally[1] += ticks * n_in
        for i in range(K):
            if S[LEAVE * K + i] > 0.0:
                tally[2] += 1
                _leave_lane(S, NT, i, step, state, counters, params[i], arrays[i].lists)
                in_lanes[i] = False
                pending[i] = True
                n_near[i] = 0
