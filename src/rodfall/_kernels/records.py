"""The named records the kernels share: parameters, the rod's state, counters, contacts.

- :class:`KernelParams`: the run's constants (a NamedTuple; numba passes it by value).
- :data:`ROD_STATE`: everything a run needs to continue from one kernel call to the
  next, one record of a structured array of length 1 (numba writes through it).
- :data:`COUNTERS`: the step counters reported as ``Trajectory.stats`` (same names).
- :data:`CONTACT`: one row per pushing contact of the fast method's implicit step.
- :class:`RunArrays`: every array of one run the driver uses, in named groups (the cell
  grid, the neighbour lists, the friction history, the fast method's contacts, the
  samples): the one layout :func:`.driver.run_chunk` and :func:`.batch.run_lanes` take.

Status codes and the reasons a stretch of stepping ends live here too.
"""

from typing import NamedTuple

import numpy as np


class CellGrid(NamedTuple):
    """The obstacle field's cell grid (:func:`.neighbors.build_cell_grid`)."""

    xy_sorted: np.ndarray   #: (N, 2) positions, cell by cell
    ids_sorted: np.ndarray  #: (N,) their obstacle ids
    cell_start: np.ndarray  #: (n_cells^2 + 1,) CSR offsets
    n_cells: int


class NeighbourLists(NamedTuple):
    """The far and near lists (one length; ``n_far, n_near`` in the state record)."""

    far_x: np.ndarray
    far_y: np.ndarray
    far_id: np.ndarray
    near_x: np.ndarray
    near_y: np.ndarray
    near_id: np.ndarray
    near_touch: np.ndarray  #: bool: the near obstacle touched at the last step


class FrictionHistory(NamedTuple):
    """The tangential springs, ``n_hist`` of them (in the state record)."""

    hist_id: np.ndarray    #: obstacle ids
    hist_xi: np.ndarray    #: elongations
    hist_seen: np.ndarray  #: the last step each touched


class FastContacts(NamedTuple):
    """The fast method's contacts, carried from one call to the next."""

    rows: np.ndarray    #: ``CONTACT`` rows of the ``n_con`` pushing contacts
    ids: np.ndarray     #: the ``n_touch`` touching obstacles' ids
    before: np.ndarray  #: scratch: the ids touching before a step


class Samples(NamedTuple):
    """The samples: ``out`` (n, 6) ``(x, y, theta, vx, vy, omega)`` and ``out_nc`` (n,)."""

    out: np.ndarray
    out_nc: np.ndarray


class RunArrays(NamedTuple):
    """Every array of one run that the driver uses."""

    grid: CellGrid
    lists: NeighbourLists
    friction: FrictionHistory
    contacts: FastContacts
    samples: Samples


class KernelParams(NamedTuple):
    """Constants of one run, in the units of :class:`rodfall.Params`."""

    half_length: float   #: l / 2
    radius: float        #: the contact distance d/2 + a (a: the obstacles' radius)
    m: float
    inertia: float
    g: float
    k: float
    eta: float
    k_t: float
    eta_t: float
    mu: float
    dt: float
    margin_far: float    #: list margins (distances), see ``workspace.list_margins``
    margin_near: float
    trap_speed2: float   #: square of the trapping speed threshold
    speed_arm: float     #: (l + d) / 2, the lever arm of omega in the trapping speed
    box: float
    mode: int            #: MODE_VERLET, MODE_EXACT or MODE_FAST
    trap_steps: int      #: steps the trapping rule must hold
    sample_every: int    #: steps between samples


#: Integration modes: step every dt; exact free-flight jumps; jumps plus sustained steps.
MODE_VERLET, MODE_EXACT, MODE_FAST = 0, 1, 2

_F8, _I8 = np.float64, np.int64
#: The rod's state. Positions live in a local frame whose origin, on the ORIGIN_GRID, is
#: ``shift_x, shift_y`` in unwrapped coordinates (so contacts use small numbers);
#: ``comp_*`` are the Kahan compensations, ``u*_ref`` the axis ``u`` is rotated from, by
#: ``axis_turned`` (:func:`~.verlet.advance_axis`), ``disp_*`` the displacement bounds of the
#: neighbour lists, ``fx, fy, torque`` the force of the last step, ``stiffness`` a bound
#: on ``omega_max^2`` of the contacts (fast method), ``min_contact_q2`` the smallest
#: ``q^2`` of any contact so far (inf before the first; the largest overlap is
#: ``d/2 + a - sqrt(min_contact_q2)``), ``max_vn`` the largest normal approach speed
#: ``v_n`` of any contact at its first step (0 before the first), ``exit_overlap,
#: exit_vn`` the overlap and ``v_n`` of the contact that passed the guard
#: (``STATUS_PENETRATED``, :func:`.contact.exit_contact`). Integers: the step, the trapping
#: count, the next sample, the status, the overlapping obstacles, the friction
#: histories, the steps the contact has been gentle, the pushing and touching contacts,
#: how the driver resumes (``RESUME_*``), and, while the lanes step the run
#: (:mod:`.lanes`) or after a chunk that hands the run over (``anchor``), the lengths of
#: its neighbour lists and the step it stops at; whether the chunk is the last of a run
#: that may be continued later (``ANCHOR_*``).
ROD_STATE = np.dtype([
    ("x", _F8), ("y", _F8), ("theta", _F8), ("vx", _F8), ("vy", _F8), ("omega", _F8),
    ("fx", _F8), ("fy", _F8), ("torque", _F8), ("shift_x", _F8), ("shift_y", _F8),
    ("ux", _F8), ("uy", _F8), ("ux_ref", _F8), ("uy_ref", _F8), ("axis_turned", _F8),
    ("comp_x", _F8), ("comp_y", _F8), ("comp_theta", _F8),
    ("comp_vy", _F8), ("disp_far", _F8), ("disp_near", _F8), ("stiffness", _F8),
    ("min_contact_q2", _F8), ("max_vn", _F8), ("exit_overlap", _F8), ("exit_vn", _F8),
    ("step", _I8), ("trap_count", _I8), ("next_sample", _I8), ("status", _I8),
    ("n_overlap", _I8), ("n_hist", _I8), ("gentle", _I8), ("n_con", _I8), ("n_touch", _I8),
    ("resume", _I8), ("n_far", _I8), ("n_near", _I8), ("n_limit", _I8), ("anchor", _I8),
], align=True)

#: Counters of one run (``Trajectory.stats`` under the same names).
COUNTERS = np.dtype([(name, _I8) for name in (
    "steps_integrated",       # steps computed one at a time (a multi-dt step counts once)
    "steps_jumped",           # steps covered by exact free flight
    "n_jumps",
    "contact_episodes",
    "contact_steps",
    "far_list_builds",
    "near_list_builds",
    "coarse_steps",           # fast method: sustained steps longer than dt ...
    "steps_coarse_covered",   # ... and the dt they cover
    "contact_steps_at_dt",    # velocity-Verlet steps at dt in contact
    "sustained_steps_at_dt",  # sustained steps no longer than dt
    "lane_steps",             # contact steps at dt taken in lanes (simulate_many)
)])

#: One pushing contact of the fast method's implicit step. What the contact sum measured:
#: the axial coordinate ``s`` (``|s| < l/2``: beside the rod, else at an end cap), the
#: distance ``q``, the normal ``(nx, ny)`` toward the obstacle and the normal force ``f0``;
#: with friction also ``T = (u_t, ((s u + q u_n) x u_t)_z)``, the spring ``xi`` and the
#: tangential force ``f_t`` (see ``implicit_friction``). What one step uses, from those
#: (``implicit.step_rows``): ``G`` (``gx, gy, gtheta``), the force ``f_n`` and the
#: overlap's path curvature ``kappa`` (see ``implicit``).
CONTACT = np.dtype([(name, _F8) for name in (
    "gx", "gy", "gtheta", "f_n", "kappa", "s", "q", "nx", "ny", "f0",
    "tx", "ty", "ttheta", "xi", "f_t")])

#: Status codes of a run.
STATUS_RUNNING = 0
STATUS_TRAPPED = 1
STATUS_NONFINITE = 2
STATUS_PENETRATED = 3
STATUS_HISTORY_FULL = 4

#: How the driver resumes a run: afresh (a new chunk), or in the middle of a chunk that
#: stopped because the neighbour lists outgrew their buffers, planning a jump or stepping
#: (the lists are rebuilt), or, keeping the lists (``n_far, n_near`` in the state), after
#: contact steps taken by the lanes (:mod:`.lanes`), planning or stepping.
RESUME_NONE, RESUME_PLANNING, RESUME_STEPPING, RESUME_KEEP_PLANNING, RESUME_KEEP_STEPPING = \
    range(5)

#: A run's last chunk, to be continued later (:mod:`rodfall.resume`): a run to a longer
#: end would not cut its last jump at this chunk's end. ``ANCHOR_WATCH``: the driver
#: returns ``AT_ANCHOR`` before the first jump that ``n_stop`` cuts short (the caller
#: keeps that state) and hands the run over at ``n_stop`` (lists and mode kept, as the
#: lanes do); ``ANCHOR_TAKEN``: it cuts jumps as usual and hands the run over;
#: ``ANCHOR_OFF``: neither (every other chunk).
ANCHOR_OFF, ANCHOR_WATCH, ANCHOR_TAKEN = range(3)

#: Why a stretch of stepping returned: the step limit, the near list expired, free
#: flight is safe, the run stopped (trapped or broken), or (when asked to) the next step
#: is a contact step at dt, which the lanes take (:mod:`.lanes`).
R_LIMIT, R_NEAR_LIST, R_FREE, R_STOP, R_CONTACT = range(5)
