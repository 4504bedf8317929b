"""`simulate`: one rod, one obstacle field, from a seed or from what the user supplies."""

from __future__ import annotations

import math
import time
import numpy as np
from tqdm.auto import tqdm

from ._kernels import forces as _status
from ._kernels import integrate as _integrate
from ._kernels import layout as _k
from ._kernels.implicit import CONTACT_COLUMNS, MAX_CONTACTS
from ._version import __version__
from .methods import METHODS, Method, algorithm_version
from .obstacles import ObstacleField, random_obstacles
from .params import TRAP_SPEED, TRAP_TIME, ParameterError, Params, State
from .trajectory import Trajectory

_MODES = {"verlet": _k.MODE_VERLET, "exact": _k.MODE_EXACT, "fast": _k.MODE_FAST}
#: Steps per kernel call; fixed so that showing progress never changes a trajectory.
CHUNK_STEPS = 1 << 27
#: Redraws of theta, then of the whole field, allowed before giving up on a free start.
MAX_THETA_REDRAWS = 10_000
MAX_FIELD_REDRAWS = 100
#: Size of the per-contact friction history (simultaneous contacts).
HISTORY_CAPACITY = 64


class SimulationError(RuntimeError):
    """The integration broke down (non-finite state, an obstacle through the axis...)."""


def run_seeds(seed: int) -> tuple[np.random.SeedSequence, np.random.SeedSequence]:
    """Independent seed sequences for the obstacle field and the initial state."""
    obstacles_seq, state_seq = np.random.SeedSequence(seed).spawn(2)
    return obstacles_seq, state_seq


def _field_seed(obstacle_seq: np.random.SeedSequence, attempt: int) -> np.random.SeedSequence:
    if attempt == 0:
        return obstacle_seq
    return np.random.SeedSequence(obstacle_seq.entropy,
                                  spawn_key=(*obstacle_seq.spawn_key, attempt))


def overlapping(field: ObstacleField, params: Params, x: float, y: float, theta: float) -> int:
    """Number of obstacles overlapping a rod at ``(x, y, theta)``."""
    pos, _ = field.near_segment(x, y, theta, 0.5 * params.l, 0.5 * params.d)
    return pos.shape[0]


def initial_state(params: Params, field: ObstacleField, rng: np.random.Generator,
                  vx_std: float = 1.0, omega_std: float | None = None) -> tuple[State, int]:
    """The paper's start: box center, ``theta ~ U[0, pi)``, ``v_y = 0``, random ``v_x, omega``.

    ``v_x ~ N(0, vx_std^2)`` and ``omega ~ N(0, omega_std^2)`` with ``omega_std = 1/l``
    by default. ``theta`` is redrawn until the rod overlaps no obstacle.

    Returns
    -------
    (state, redraws) : the state and how many times ``theta`` was redrawn.

    Raises
    ------
    SimulationError
        When no orientation is free: an obstacle within ``d/2`` of the center, or
        ``MAX_THETA_REDRAWS`` draws all overlapping.
    """
    if omega_std is None:
        omega_std = 1.0 / params.l
    vx = rng.normal(0.0, vx_std)
    omega = rng.normal(0.0, omega_std)
    center = 0.5 * params.box
    if field.near_segment(center, center, 0.0, 0.0, 0.5 * params.d)[0].shape[0]:
        raise SimulationError("an obstacle lies within d/2 of the box center: "
                              "every orientation overlaps it")
    for redraws in range(MAX_THETA_REDRAWS):
        theta = rng.uniform(0.0, math.pi)
        if overlapping(field, params, center, center, theta) == 0:
            return State(center, center, theta, vx, 0.0, omega), redraws
    raise SimulationError(
        f"no overlap-free orientation at the box center after {MAX_THETA_REDRAWS} draws")


def seeded_start(params: Params, seed: int, vx_std: float = 1.0,
                 omega_std: float | None = None) -> tuple[np.ndarray, State, dict[str, int]]:
    """Obstacle field and initial state of run ``seed``, as :func:`simulate` draws them.

    When the field leaves no free orientation at the box center (an obstacle within
    ``d/2`` of it: a chance of about ``pi rho d^2 / 4``, 2.6% at ``rho d l = 1`` for
    ``l = 30``), the field is redrawn from the next child seed: runs are conditioned
    on a free start, as the paper's "no rod-obstacle overlap" requires.

    Returns ``(obstacles, state, counts)`` with ``counts = {"field_redraws": ...,
    "theta_redraws": ...}``.
    """
    obstacle_seq, state_seq = run_seeds(seed)
    rng = np.random.default_rng(state_seq)
    for attempt in range(MAX_FIELD_REDRAWS):
        xy = random_obstacles(params, np.random.default_rng(_field_seed(obstacle_seq, attempt)))
        field = ObstacleField(xy, params.box)
        try:
            state, redraws = initial_state(params, field, rng, vx_std, omega_std)
        except SimulationError:
            continue
        return field.xy, state, {"field_redraws": attempt, "theta_redraws": redraws}
    raise SimulationError(f"no field with a free start in {MAX_FIELD_REDRAWS} draws")


def run_obstacles(params: Params, seed: int) -> np.ndarray:
    """The obstacle positions (N, 2) that run ``seed`` of ``params`` used."""
    return seeded_start(params, seed)[0]


def list_margins(params: Params, n_obstacles: int) -> tuple[float, float]:
    """Margins ``(M, m)`` of the far and near neighbour lists.

    ``M ~ 1 / (2 rho (l + d))`` is about half a free path, so the far list holds a few
    obstacles and a free flight needs few list rebuilds; it is capped so that the
    query capsule spans less than half the box. ``m`` keeps the per-step list short.
    """
    rho = n_obstacles / params.box**2
    cap = 0.25 * params.box - 0.5 * params.l - params.d
    margin_far = 0.5 / (rho * (params.l + params.d)) if rho > 0 else cap
    margin_far = min(max(margin_far, 2.0 * params.d), cap)
    return margin_far, min(0.25 * params.d, 0.25 * margin_far)


def _parameter_vector(params: Params, margins: tuple[float, float]) -> np.ndarray:
    par = np.zeros(_k.N_PAR)
    par[_k.P_HALF_LENGTH] = 0.5 * params.l
    par[_k.P_RADIUS] = 0.5 * params.d
    par[_k.P_M] = params.m
    par[_k.P_INERTIA] = params.inertia
    par[_k.P_G] = params.g
    par[_k.P_K] = params.k
    par[_k.P_ETA] = params.eta
    par[_k.P_KT] = params.k_t
    par[_k.P_ETAT] = params.eta_t
    par[_k.P_MU] = params.mu
    par[_k.P_DT] = params.dt
    par[_k.P_MARGIN_FAR], par[_k.P_MARGIN_NEAR] = margins
    par[_k.P_TRAP_SPEED2] = TRAP_SPEED**2
    par[_k.P_SPEED_ARM] = 0.5 * (params.l + params.d)
    par[_k.P_BOX] = params.box
    return par


def _steps(duration: float, dt: float, name: str) -> int:
    n = round(duration / dt)
    if n < 1 or abs(n * dt - duration) > 1e-9 * max(duration, dt):
        raise ParameterError(f"{name} must be a positive multiple of dt = {dt:g}, got {duration!r}")
    return n


def simulate(params: Params, seed: int | None = None, *, obstacles: np.ndarray | None = None,
             state: State | None = None, T: float | None = None, sample_dt: float = 0.01,
             method: Method = "exact", vx_std: float = 1.0, omega_std: float | None = None,
             progress: bool = False) -> Trajectory:
    """Simulate one rod falling through fixed point obstacles.

    Parameters
    ----------
    params : Params
    seed : int, optional
        Derives the obstacle field and the initial state (via ``SeedSequence``); drawn
        at random (and recorded) when omitted.
    obstacles : ndarray, shape (N, 2), optional
        Obstacle positions in the periodic box ``[0, L)^2`` instead of a random field.
    state : State, optional
        Initial state instead of the paper's random start; must not overlap an obstacle.
    T : float, optional
        Run length (default: ``params.run_time``); a multiple of ``dt``.
    sample_dt : float
        Sampling interval, a multiple of ``dt``.
    method : {"exact", "verlet", "fast"}
        ``"exact"`` jumps collision-free stretches analytically (velocity Verlet is
        exact under constant gravity), ``"verlet"`` steps every ``dt``; both give the
        same samples to rounding. ``"fast"`` (opt-in) also integrates sustained
        contacts, once their impact has damped out, with backward-Euler steps of up to
        1024 dt in which the overlaps follow their quasi-static values (with friction:
        velocity-Verlet steps of up to 64 dt, ``omega_max step <= 1``); impacts stay at
        ``dt``. It is a different discretisation of the same model, validated
        statistically (see the README), not sample by sample; its step boundaries
        include the samples, so its trajectory also depends on ``sample_dt``.
    vx_std, omega_std : float
        Spread of the random initial ``v_x`` and ``omega`` (``omega_std = 1/l`` if None).
    progress : bool
        Show a progress bar in simulated time.

    Returns
    -------
    Trajectory
        Samples, trapping, and ``stats``: ``steps_integrated`` (steps computed one at a
        time, a coarse step counting once), ``steps_jumped`` / ``n_jumps`` (free flight
        done analytically), ``contact_steps`` and ``contact_episodes``, the list
        rebuilds, ``coarse_steps`` / ``steps_coarse_covered`` (fast method: sustained
        steps longer than dt and the dt they cover), ``contact_steps_at_dt`` (contact
        steps by velocity Verlet at dt), ``sustained_steps_at_dt``, ``wall_seconds``.
    """
    if method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}, got {method!r}")
    duration = params.run_time if T is None else float(T)
    n_end = _steps(duration, params.dt, "T")
    sample_every = _steps(sample_dt, params.dt, "sample_dt")
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> np.uint64(1))
    counts = {"field_redraws": 0, "theta_redraws": 0}
    if obstacles is None and state is None:
        obstacles, state, counts = seeded_start(params, seed, vx_std, omega_std)
    elif obstacles is None:
        obstacles = random_obstacles(params, np.random.default_rng(run_seeds(seed)[0]))
    field = ObstacleField(obstacles, params.box)
    if state is None:
        state, counts["theta_redraws"] = initial_state(
            params, field, np.random.default_rng(run_seeds(seed)[1]), vx_std, omega_std)
    elif overlapping(field, params, state.x, state.y, state.theta):
        raise ParameterError("state overlaps an obstacle; start the rod in free space")

    n_samples = n_end // sample_every + 1
    out = np.empty((n_samples, 6))
    out_nc = np.zeros(n_samples, dtype=np.int32)
    fst = np.zeros(_k.N_FST)
    fst[[_k.F_X, _k.F_Y, _k.F_TH, _k.F_VX, _k.F_VY, _k.F_OM]] = state.as_tuple()
    fst[_k.F_UX], fst[_k.F_UY] = math.cos(state.theta), math.sin(state.theta)
    ist = np.zeros(_k.N_IST, dtype=np.int64)
    stats = np.zeros(_k.N_STATS, dtype=np.int64)
    hist_id = np.full(HISTORY_CAPACITY, -1, dtype=np.int64)
    hist_xi = np.zeros(HISTORY_CAPACITY)
    hist_seen = np.zeros(HISTORY_CAPACITY, dtype=np.int64)
    contacts = np.zeros((MAX_CONTACTS, CONTACT_COLUMNS))  # fast method: the sustained contacts
    contact_ids = np.full(MAX_CONTACTS, -1, dtype=np.int64)
    par = _parameter_vector(params, list_margins(params, len(field)))
    trap_steps = round(TRAP_TIME / params.dt)

    bar = (tqdm(total=duration, unit="t", leave=False,
                bar_format="{l_bar}{bar}| t={n:.1f}/{total:g} [{elapsed}<{remaining}]")
           if progress else None)  # tqdm costs ~0.1 ms even disabled: more than a run
    start = time.perf_counter()
    while ist[_k.I_STEP] < n_end and ist[_k.I_STATUS] == _status.STATUS_RUNNING:
        before = ist[_k.I_STEP]
        n_stop = min(n_end, before + CHUNK_STEPS)
        _integrate.run_chunk(fst, ist, stats, par, n_stop, trap_steps, sample_every,
                     _MODES[method], field.sorted_xy, field.sorted_ids,
                     field.cell_start, field.n_cells, hist_id, hist_xi, hist_seen,
                     contacts, contact_ids, out, out_nc)
        if bar is not None:
            bar.update((ist[_k.I_STEP] - before) * params.dt)
    wall = time.perf_counter() - start
    if bar is not None:
        bar.close()

    status = int(ist[_k.I_STATUS])
    t_end = float(ist[_k.I_STEP] * params.dt)
    if status not in (_status.STATUS_RUNNING, _status.STATUS_TRAPPED):
        reason = {
            _status.STATUS_NONFINITE: "the state became non-finite",
            _status.STATUS_PENETRATED: "an overlap exceeded d/4: the contact is not "
                                       "resolved (dt too large or an impact too fast)",
            _status.STATUS_HISTORY_FULL: f"more than {HISTORY_CAPACITY} simultaneous contacts",
        }.get(status, f"status {status}")
        raise SimulationError(f"run stopped at t = {t_end:.6g}: {reason}")

    count = int(ist[_k.I_NEXT_SAMPLE])
    final = fst[[_k.F_X, _k.F_Y, _k.F_TH, _k.F_VX, _k.F_VY, _k.F_OM]].copy()
    final[0] += fst[_k.F_SHIFTX]
    final[1] += fst[_k.F_SHIFTY]
    trapped = status == _status.STATUS_TRAPPED
    samples = out[:count]
    return Trajectory(
        t=np.arange(count) * (sample_every * params.dt),
        x=samples[:, 0].copy(), y=samples[:, 1].copy(), theta=samples[:, 2].copy(),
        vx=samples[:, 3].copy(), vy=samples[:, 4].copy(), omega=samples[:, 5].copy(),
        n_contacts=out_nc[:count].copy(),
        trapped=trapped,
        t_trap=t_end if trapped else math.nan,
        y_trap=float(final[1] - state.y) if trapped else math.nan,
        params=params, seed=seed, sample_dt=sample_every * params.dt, t_end=t_end,
        final_state=final,
        stats={
            "method": method,
            "steps_integrated": int(stats[_k.S_INTEGRATED]),
            "steps_jumped": int(stats[_k.S_JUMPED]),
            "n_jumps": int(stats[_k.S_JUMPS]),
            "contact_episodes": int(stats[_k.S_EPISODES]),
            "contact_steps": int(stats[_k.S_CONTACT_STEPS]),
            "far_list_builds": int(stats[_k.S_FAR_BUILDS]),
            "near_list_builds": int(stats[_k.S_NEAR_BUILDS]),
            "coarse_steps": int(stats[_k.S_COARSE_STEPS]),
            "steps_coarse_covered": int(stats[_k.S_COARSE_COVERED]),
            "contact_steps_at_dt": int(stats[_k.S_CONTACT_AT_DT]),
            "sustained_steps_at_dt": int(stats[_k.S_SUSTAINED_AT_DT]),
            "wall_seconds": wall,
            **counts,
            "n_obstacles": len(field),
            "vx_std": vx_std,
            "omega_std": 1.0 / params.l if omega_std is None else omega_std,
        },
        version=__version__,
        algorithm_version=algorithm_version(method),
    )
