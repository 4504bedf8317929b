"""Lanes: the velocity-Verlet contact steps of ``LANES`` runs at once, as SIMD instructions.

One run's step in contact is a serial chain (position, closest point, ``sqrt``,
``1/q``, force, kick), ~45 ns here whatever is trimmed around it
(``benchmarks/contact_step_floor.py``). Independent runs have independent chains: held
side by side, one *lane* per run, in rows of ``LANES`` numbers (``S[row * LANES + i]``),
every operation of the step becomes a loop over the lanes that the compiler turns into
vector instructions (``benchmarks/lane_steps.py``: 0.49x the engine's cost per step).

The arithmetic is the engine's, operation for operation (:mod:`.verlet`, :mod:`.geometry`,
:mod:`.contact`, :mod:`.trapping`), so a run stepped in a lane follows the same
trajectory to the last bit: a contact a lane does not have is computed and selected
away, never branched around. A run enters the lanes when the driver is about to take a
contact step at dt (``run_chunk(..., batched=True)`` returns ``IN_CONTACT``) and leaves
after the first step at which the driver would have stopped stepping: no obstacle
touching (free flight or steps away from contact follow), the step limit (a sample or
the chunk's end), the near list used up, trapped, penetrated. The lanes support the
exact and velocity-Verlet methods without friction; each lane carries its own run's
constants, so runs of any conditions share them.

``LANES`` is a compile-time constant: with constant row offsets the compiler proves the
rows apart and vectorises the lane loops (with the strides of a 2-D array it does not).
"""

import math

from . import jit
from .contact import PENETRATION_Q2
from .verlet import AXIS_RESYNC, AXIS_TURN

#: Runs stepped at once: four 4-wide AVX2 vectors.
LANES = 16

#: Rows of the lane state, each ``LANES`` long: the rod's state (as in ``ROD_STATE``),
#: this step's force sum by-products, the trapping count, the contact steps taken,
#: whether the lane is in use and must leave, the smallest ``q^2`` of a contact and the
#: largest first-step ``v_n`` (``min_contact_q2, max_vn`` in ``ROD_STATE``), and the
#: step as a float (the touching stamps'; exact below 2^53).
(X, CX, Y, CY, TH, CTH, VX, VY, CVY, OM, UX, UY, UXR, UYR, TURNED, FX, FY, TAU, DISP_FAR,
 DISP_NEAR, MIN_Q2, N_OVERLAP, PENETRATED, TRAP, CONTACT, ACTIVE, LEAVE, MIN_CONTACT_Q2,
 MAX_VN, STEP, N_ROWS) = range(31)
#: Scratch rows of one obstacle slot over the lanes: ``s, nx, ny, q^2``, and touching
#: (``TOUCHING``, or ``NEW_CONTACT`` at a contact's first step).
N_SCRATCH = 5
TOUCHING, NEW_CONTACT = 1.0, 2.0
#: The touching stamps ``NT[j * LANES + i]``: the last step at which slot ``j`` of lane
#: ``i`` touched (``NEVER``: not since the lane was loaded), written only where some
#: lane touches the slot, so that a slot no lane touches costs nothing.
NEVER = -1.0
#: Rows of the lanes' constants ``C[row * LANES + i]``: each lane holds its own run's
#: (runs of different conditions share the lanes), derived as the stepping loop does.
(C_H, C_R, C_K, C_ETA, C_G, C_DT, C_HDT, C_INV_M, C_INV_I, C_R2, C_PEN2, C_ARM2,
 C_TRAP_SPEED2, C_TRAP_STEPS, C_MARGIN_NEAR, N_CONST) = range(16)


@jit
def load_lane(S, C, i, rod, p, lists, NX, NY, NT):
    """Put the run in ``rod`` (a ``ROD_STATE`` record; constants ``p``) into lane ``i``
    with its near list (``rod.n_near`` obstacles of ``lists``, a
    :class:`~.records.NeighbourLists`: positions, whether each touches) in the lane's
    slots of ``NX, NY, NT``."""
    K = LANES
    r = p.radius
    C[C_H * K + i], C[C_R * K + i], C[C_K * K + i], C[C_ETA * K + i] = \
        p.half_length, r, p.k, p.eta
    C[C_G * K + i], C[C_DT * K + i], C[C_HDT * K + i] = p.g, p.dt, 0.5 * p.dt
    C[C_INV_M * K + i], C[C_INV_I * K + i] = 1.0 / p.m, 1.0 / p.inertia
    C[C_R2 * K + i] = r * r
    C[C_PEN2 * K + i] = PENETRATION_Q2 * (r * r)
    C[C_ARM2 * K + i] = p.speed_arm ** 2
    C[C_TRAP_SPEED2 * K + i], C[C_TRAP_STEPS * K + i] = p.trap_speed2, p.trap_steps
    C[C_MARGIN_NEAR * K + i] = p.margin_near
    S[X * K + i], S[CX * K + i], S[Y * K + i], S[CY * K + i] = rod.x, rod.comp_x, rod.y, rod.comp_y
    S[TH * K + i], S[CTH * K + i] = rod.theta, rod.comp_theta
    S[VX * K + i], S[VY * K + i], S[CVY * K + i], S[OM * K + i] = \
        rod.vx, rod.vy, rod.comp_vy, rod.omega
    S[UX * K + i], S[UY * K + i], S[UXR * K + i], S[UYR * K + i] = \
        rod.ux, rod.uy, rod.ux_ref, rod.uy_ref
    S[TURNED * K + i] = rod.axis_turned
    S[FX * K + i], S[FY * K + i], S[TAU * K + i] = rod.fx, rod.fy, rod.torque
    S[DISP_FAR * K + i], S[DISP_NEAR * K + i] = rod.disp_far, rod.disp_near
    S[TRAP * K + i] = rod.trap_count
    S[N_OVERLAP * K + i] = rod.n_overlap
    S[PENETRATED * K + i] = S[CONTACT * K + i] = S[LEAVE * K + i] = 0.0
    S[MIN_Q2 * K + i] = math.inf
    S[ACTIVE * K + i] = 1.0
    S[STEP * K + i] = float(rod.step)
    S[MIN_CONTACT_Q2 * K + i], S[MAX_VN * K + i] = rod.min_contact_q2, rod.max_vn
    for j in range(rod.n_near):
        NX[j * K + i] = lists.near_x[j]
        NY[j * K + i] = lists.near_y[j]
        NT[j * K + i] = float(rod.step) if lists.near_touch[j] else NEVER


@jit
def store_lane(S, NT, i, rod, lists):
    """Write lane ``i`` back into ``rod`` (and ``lists.near_touch``, its ``rod.n_near``
    near obstacles) and free the lane. Returns the contact steps the lane took (steps with an
    obstacle touching, penetrations excepted)."""
    K = LANES
    rod.x, rod.comp_x, rod.y, rod.comp_y = S[X * K + i], S[CX * K + i], S[Y * K + i], S[CY * K + i]
    rod.theta, rod.comp_theta = S[TH * K + i], S[CTH * K + i]
    rod.vx, rod.vy, rod.comp_vy, rod.omega = \
        S[VX * K + i], S[VY * K + i], S[CVY * K + i], S[OM * K + i]
    rod.ux, rod.uy, rod.ux_ref, rod.uy_ref = \
        S[UX * K + i], S[UY * K + i], S[UXR * K + i], S[UYR * K + i]
    rod.axis_turned = S[TURNED * K + i]
    rod.fx, rod.fy, rod.torque = S[FX * K + i], S[FY * K + i], S[TAU * K + i]
    rod.disp_far, rod.disp_near = S[DISP_FAR * K + i], S[DISP_NEAR * K + i]
    rod.trap_count = int(S[TRAP * K + i])
    rod.n_overlap = int(S[N_OVERLAP * K + i])
    rod.min_contact_q2, rod.max_vn = S[MIN_CONTACT_Q2 * K + i], S[MAX_VN * K + i]
    for j in range(rod.n_near):
        lists.near_touch[j] = NT[j * K + i] == S[STEP * K + i]
    S[ACTIVE * K + i] = 0.0
    return int(S[CONTACT * K + i])


@jit(inline="always")
def _normal_speed(S, W, i):
    """Lane ``i``'s ``v_n`` at the slot whose closest point is in ``W``, with the same
    operations as the force sum of :func:`lanes_step` (so the same bits)."""
    K = LANES
    s, nx, ny, q2 = W[i], W[K + i], W[2 * K + i], W[3 * K + i]
    q = math.sqrt(q2)
    unx = nx / q
    uny = ny / q
    om = S[OM * K + i]
    ux, uy = S[UX * K + i], S[UY * K + i]
    return (S[VX * K + i] - om * s * uy) * unx + (S[VY * K + i] + om * s * ux) * uny


@jit
def lanes_step(S, C, W, step, n_limit, n_near, n_slots, NX, NY, NT):
    """One velocity-Verlet step at ``dt`` of every lane (``C``: the lanes' constants).

    ``step, n_limit, n_near`` (LANES,) int64: each lane's step (advanced here), the step it
    stops at and its near obstacles (0 in a free lane); ``n_slots`` the most near obstacles
    of any lane; ``NX, NY, NT`` the near obstacles and whether each touched at the last
    step (updated), slot ``j`` of lane ``i`` at ``j * LANES + i``; ``W`` (N_SCRATCH *
    LANES,) scratch. Returns how many lanes in use must leave (row ``LEAVE``): the driver
    takes their next step. The step's phases are the engine's (:mod:`.stepping`): kick
    and drift, the forces, the second half kick with the book-keeping.
    """
    lanes_kick_and_drift(S, C, step)
    for j in range(n_slots):
        lanes_slot_forces(S, C, W, j, n_near, NX, NY, NT)
    return lanes_kick_and_leave(S, C, step, n_limit)


@jit(inline="always")
def lanes_kick_and_drift(S, C, step):
    """Half kick, drift (Kahan sums), the axis rotated from its reference (resynchronised
    from ``theta`` where due, :func:`.verlet.advance_axis`), the lists' displacement
    bounds; clears this step's force sums."""
    K = LANES
    for i in range(K):
        hdt, dt, g = C[C_HDT * K + i], C[C_DT * K + i], C[C_G * K + i]
        inv_m, inv_i = C[C_INV_M * K + i], C[C_INV_I * K + i]
        vx = S[VX * K + i] + hdt * S[FX * K + i] * inv_m
        inc = hdt * (S[FY * K + i] * inv_m - g) - S[CVY * K + i]
        t = S[VY * K + i] + inc
        S[CVY * K + i] = (t - S[VY * K + i]) - inc
        vy = t
        om = S[OM * K + i] + hdt * S[TAU * K + i] * inv_i
        inc = dt * vx - S[CX * K + i]
        t = S[X * K + i] + inc
        S[CX * K + i] = (t - S[X * K + i]) - inc
        S[X * K + i] = t
        inc = dt * vy - S[CY * K + i]
        t = S[Y * K + i] + inc
        S[CY * K + i] = (t - S[Y * K + i]) - inc
        S[Y * K + i] = t
        dth = dt * om
        inc = dth - S[CTH * K + i]
        t = S[TH * K + i] + inc
        S[CTH * K + i] = (t - S[TH * K + i]) - inc
        S[TH * K + i] = t
        turned = S[TURNED * K + i] + dth
        a2 = turned * turned  # verlet.rotate_axis below AXIS_TURN
        c = 1.0 - a2 * (0.5 - a2 * (1.0 / 24.0))
        s_ = turned * (1.0 - a2 * (1.0 / 6.0 - a2 * (1.0 / 120.0)))
        S[UX * K + i] = S[UXR * K + i] * c - S[UYR * K + i] * s_
        S[UY * K + i] = S[UXR * K + i] * s_ + S[UYR * K + i] * c
        S[TURNED * K + i] = turned
        moved = dt * (abs(vx) + abs(vy) + C[C_H * K + i] * abs(om))
        S[DISP_FAR * K + i] += moved
        S[DISP_NEAR * K + i] += moved
        S[VX * K + i], S[VY * K + i], S[OM * K + i] = vx, vy, om
        S[FX * K + i] = S[FY * K + i] = S[TAU * K + i] = 0.0
        S[MIN_Q2 * K + i] = math.inf
        S[N_OVERLAP * K + i] = S[PENETRATED * K + i] = 0.0
        S[STEP * K + i] += 1.0
    # the axes due a resynchronisation (verlet.advance_axis): cos/sin, lane by lane
    for i in range(K):
        step[i] += 1
        if step[i] & (AXIS_RESYNC - 1) == 0 or abs(S[TURNED * K + i]) > AXIS_TURN:
            S[UX * K + i] = S[UXR * K + i] = math.cos(S[TH * K + i])
            S[UY * K + i] = S[UYR * K + i] = math.sin(S[TH * K + i])
            S[TURNED * K + i] = 0.0


@jit(inline="always")
def lanes_slot_forces(S, C, W, j, n_near, NX, NY, NT):
    """The forces of near slot ``j`` over the lanes: closest points first, then the
    square roots and divisions (the divider's throughput bounds the step) where a lane
    touches; the touching marks and, at a contact's first step (rare), its ``v_n``."""
    K = LANES
    n_touching = n_new = 0
    for i in range(K):
        h, r2 = C[C_H * K + i], C[C_R2 * K + i]
        ux, uy = S[UX * K + i], S[UY * K + i]
        dx = NX[j * K + i] - S[X * K + i]
        dy = NY[j * K + i] - S[Y * K + i]
        s = min(max(dx * ux + dy * uy, -h), h)
        nx = dx - s * ux
        ny = dy - s * uy
        q2 = nx * nx + ny * ny
        used = j < n_near[i]
        touching = used & (not q2 >= r2)  # as the engine's branch: NaN touches
        W[i], W[K + i], W[2 * K + i], W[3 * K + i] = s, nx, ny, q2
        W[4 * K + i] = TOUCHING if touching else 0.0
        n_touching += 1 if touching else 0
        free_q2 = q2 if used & (q2 >= r2) else math.inf
        S[MIN_Q2 * K + i] = min(S[MIN_Q2 * K + i], free_q2)
    if n_touching == 0:
        return
    for i in range(K):
        r, k, eta = C[C_R * K + i], C[C_K * K + i], C[C_ETA * K + i]
        s, nx, ny, q2 = W[i], W[K + i], W[2 * K + i], W[3 * K + i]
        touching = W[4 * K + i] > 0.0
        pushing = touching & (not q2 < C[C_PEN2 * K + i])
        ux, uy = S[UX * K + i], S[UY * K + i]
        q = math.sqrt(q2)
        unx = nx / q
        uny = ny / q
        om = S[OM * K + i]
        v_n = (S[VX * K + i] - om * s * uy) * unx + (S[VY * K + i] + om * s * ux) * uny
        f_n = k * (r - q) + eta * v_n
        f_n = f_n if f_n > 0.0 else 0.0
        S[FX * K + i] += -f_n * unx if pushing else 0.0
        S[FY * K + i] += -f_n * uny if pushing else 0.0
        S[TAU * K + i] += -f_n * s * (ux * uny - uy * unx) if pushing else 0.0
        S[N_OVERLAP * K + i] += 1.0 if touching else 0.0
        S[PENETRATED * K + i] += 1.0 if touching & (not pushing) else 0.0
        S[MIN_CONTACT_Q2 * K + i] = min(S[MIN_CONTACT_Q2 * K + i],
                                         q2 if touching else math.inf)
        stamp, last = S[STEP * K + i], NT[j * K + i]
        new = touching & (last != stamp - 1.0)  # not touching at the step before
        NT[j * K + i] = stamp if touching else last
        W[4 * K + i] = NEW_CONTACT if new else W[4 * K + i]
        n_new += 1 if new else 0
    if n_new > 0:  # a contact's first step (rare): its v_n, as the step computed it
        for i in range(K):
            if W[4 * K + i] == NEW_CONTACT:
                S[MAX_VN * K + i] = max(S[MAX_VN * K + i], _normal_speed(S, W, i))


@jit(inline="always")
def lanes_kick_and_leave(S, C, step, n_limit):
    """The second half kick, the trapping rule, and who leaves (row ``LEAVE``; returns how
    many lanes in use do)."""
    K = LANES
    n_leave = 0
    for i in range(K):
        hdt, g = C[C_HDT * K + i], C[C_G * K + i]
        S[VX * K + i] += hdt * S[FX * K + i] * C[C_INV_M * K + i]
        inc = hdt * (S[FY * K + i] * C[C_INV_M * K + i] - g) - S[CVY * K + i]
        t = S[VY * K + i] + inc
        S[CVY * K + i] = (t - S[VY * K + i]) - inc
        S[VY * K + i] = t
        S[OM * K + i] += hdt * S[TAU * K + i] * C[C_INV_I * K + i]
        vx, vy, om = S[VX * K + i], S[VY * K + i], S[OM * K + i]
        penetrated = S[PENETRATED * K + i] > 0.0
        touching = (S[N_OVERLAP * K + i] > 0.0) & (not penetrated)
        slow = vx * vx + vy * vy + C[C_ARM2 * K + i] * om * om < C[C_TRAP_SPEED2 * K + i]
        trap = S[TRAP * K + i]
        trap = (trap + 1.0 if slow else 0.0) if touching else (trap if penetrated else 0.0)
        S[TRAP * K + i] = trap
        S[CONTACT * K + i] += 1.0 if touching else 0.0
        leave = (penetrated | (not touching) | (trap >= C[C_TRAP_STEPS * K + i])
                 | (step[i] >= n_limit[i])
                 | (S[DISP_NEAR * K + i] >= C[C_MARGIN_NEAR * K + i])) \
            & (S[ACTIVE * K + i] > 0.0)
        S[LEAVE * K + i] = 1.0 if leave else 0.0
        n_leave += 1 if leave else 0
    return n_leave
