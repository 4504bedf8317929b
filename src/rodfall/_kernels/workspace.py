"""The Python side of the kernels: the parameters, state and buffers one run needs."""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import numpy as np

from ..params import TRAP_SPEED, TRAP_TIME, Params, State
from .records import (
    CONTACT,
    COUNTERS,
    MODE_EXACT,
    MODE_FAST,
    MODE_VERLET,
    ROD_STATE,
    CellGrid,
    FastContacts,
    FrictionHistory,
    KernelParams,
    NeighbourLists,
    RunArrays,
    Samples,
)
from .sustained import MAX_CONTACTS

if TYPE_CHECKING:
    from ..obstacles import ObstacleField

MODES = {"verlet": MODE_VERLET, "exact": MODE_EXACT, "fast": MODE_FAST}
#: Size of the per-contact friction history (simultaneous contacts).
HISTORY_CAPACITY = 64
#: Initial length of the neighbour-list buffers (obstacles).
LIST_CAPACITY = 64
#: The fast method's far margin, in half free paths.
FAST_FAR_FACTOR = 4.0


def list_margins(params: Params, n_obstacles: int, method: str = "exact") -> tuple[float, float]:
    """Margins ``(far, near)`` of the two neighbour lists, in ``d``.

    The far margin ``~ 1 / (2 rho (l + d + 2a))`` is about half a free path, so the far list
    holds a few obstacles and a free flight needs few list rebuilds; it is capped so
    that the query capsule spans less than half the box. The near margin keeps the
    per-step list short: ``d/4``. The fast method's sustained steps may not move the rod
    farther than the near list allows, so where the near strip holds few obstacles
    (``rho (l + d) margin <~ 1/8``) it widens, up to ``d``: a long rod sliding at speed
    then needs a new list every few steps, not every step. Its far margin is
    ``FAST_FAR_FACTOR`` half free paths (the exact method's margins stay as they are:
    they decide where its jumps round).
    """
    rho = n_obstacles / params.box**2
    width = params.excluded_width  # d + 2a: the contact distance is half of it
    cap = 0.25 * params.box - 0.5 * params.l - width
    half_path = 0.5 / (rho * (params.l + width)) if rho > 0 else cap
    if method == "fast":
        # fewer far-list rebuilds (a long rod's capsule query costs ~10 us) for a far
        # list of a few more obstacles
        half_path *= FAST_FAR_FACTOR
    margin_far = min(max(half_path, 2.0 * params.d), cap)
    margin_near = min(0.25 * params.d, 0.25 * margin_far)
    if method == "fast":
        margin_near = min(max(margin_near, 0.25 * half_path / FAST_FAR_FACTOR), params.d,
                          0.25 * margin_far)
    return margin_far, margin_near


def kernel_params(params: Params, n_obstacles: int, method: str,
                  sample_every: int) -> KernelParams:
    """The constants of one run as the kernels take them."""
    margin_far, margin_near = list_margins(params, n_obstacles, method)
    return KernelParams(
        half_length=0.5 * params.l, radius=0.5 * params.d + params.obstacle_radius, m=params.m,
        inertia=params.inertia, g=params.g, k=params.k, eta=params.eta, k_t=params.k_t,
        eta_t=params.eta_t, mu=params.mu, dt=params.dt, margin_far=margin_far,
        margin_near=margin_near, trap_speed2=TRAP_SPEED**2,
        speed_arm=0.5 * (params.l + params.d), box=params.box, mode=MODES[method],
        trap_steps=round(TRAP_TIME / params.dt), sample_every=sample_every)


@dataclass
class Workspace:
    """The arrays one run's kernel calls share, from its initial state.

    ``state`` and ``counters`` are structured arrays of length 1
    (:data:`~.records.ROD_STATE`, :data:`~.records.COUNTERS`); ``far_*`` and ``near_*``
    hold the neighbour lists (positions and ids; one length, grown by
    :meth:`grow_lists`), ``near_touch`` which near obstacles touch; ``out`` (n, 6),
    column-major so that each sampled quantity is one contiguous column, and ``out_nc``
    (n,) receive the samples.
    """

    start: State
    n_samples: int
    state: np.ndarray = field(init=False)
    counters: np.ndarray = field(init=False)
    far_x: np.ndarray = field(init=False)
    far_y: np.ndarray = field(init=False)
    far_id: np.ndarray = field(init=False)
    near_x: np.ndarray = field(init=False)
    near_y: np.ndarray = field(init=False)
    near_id: np.ndarray = field(init=False)
    near_touch: np.ndarray = field(init=False)
    hist_id: np.ndarray = field(init=False)
    hist_xi: np.ndarray = field(init=False)
    hist_seen: np.ndarray = field(init=False)
    contacts: np.ndarray = field(init=False)
    contact_ids: np.ndarray = field(init=False)
    previous_ids: np.ndarray = field(init=False)
    out: np.ndarray = field(init=False)
    out_nc: np.ndarray = field(init=False)

    def __post_init__(self) -> None:
        self.state = np.zeros(1, dtype=ROD_STATE)
        rod = self.state[0]
        (rod["x"], rod["y"], rod["theta"], rod["vx"], rod["vy"],
         rod["omega"]) = self.start.as_tuple()
        rod["ux"], rod["uy"] = math.cos(self.start.theta), math.sin(self.start.theta)
        rod["ux_ref"], rod["uy_ref"], rod["axis_turned"] = rod["ux"], rod["uy"], 0.0
        rod["min_contact_q2"] = math.inf
        self.counters = np.zeros(1, dtype=COUNTERS)
        self._allocate_lists(LIST_CAPACITY)
        self.hist_id = np.full(HISTORY_CAPACITY, -1, dtype=np.int64)
        self.hist_xi = np.zeros(HISTORY_CAPACITY)
        self.hist_seen = np.zeros(HISTORY_CAPACITY, dtype=np.int64)
        self.contacts = np.zeros(MAX_CONTACTS, dtype=CONTACT)
        self.contact_ids = np.full(MAX_CONTACTS, -1, dtype=np.int64)
        self.previous_ids = np.full(MAX_CONTACTS, -1, dtype=np.int64)
        self.out = np.empty((self.n_samples, 6), order="F")
        self.out_nc = np.zeros(self.n_samples, dtype=np.int32)

    def grow_lists(self, n: int) -> None:
        """Make the neighbour-list buffers hold at least ``n`` obstacles (and at least
        twice as many as before). Their contents are not kept: the driver rebuilds the
        lists when it resumes."""
        self._allocate_lists(max(n, 2 * self.far_x.size))

    def _allocate_lists(self, size: int) -> None:
        self.far_x, self.far_y, self.near_x, self.near_y = (np.empty(size) for _ in range(4))
        self.far_id, self.near_id = np.empty(size, np.int64), np.empty(size, np.int64)
        self.near_touch = np.zeros(size, np.bool_)

    def arrays(self, field: ObstacleField) -> RunArrays:
        """The arrays the driver takes (:func:`~.driver.run_chunk`), with ``field``'s cell
        grid; a new value after :meth:`grow_lists`."""
        return RunArrays(
            CellGrid(field.sorted_xy, field.sorted_ids, field.cell_start, field.n_cells),
            NeighbourLists(self.far_x, self.far_y, self.far_id, self.near_x, self.near_y,
                           self.near_id, self.near_touch),
            FrictionHistory(self.hist_id, self.hist_xi, self.hist_seen),
            FastContacts(self.contacts, self.contact_ids, self.previous_ids),
            Samples(self.out, self.out_nc))

    def value(self, name: str) -> float:
        """One float field of the rod's state record."""
        return float(self.state[0][name])

    def count(self, name: str) -> int:
        """One integer field of the rod's state record (step, status, ...)."""
        return int(self.state[0][name])

    def stats(self) -> dict[str, int]:
        """The counters as ``{name: count}``."""
        return {name: int(self.counters[0][name]) for name in COUNTERS.names or ()}
