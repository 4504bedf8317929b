"""`simulate`: one rod, one obstacle field, from a seed or from what the user supplies.

The start (seeds, field, initial state) is :mod:`rodfall.start`; the kernels and the
arrays they share are :mod:`rodfall._kernels` (see its concept -> file map).
"""

from __future__ import annotations

import math
import os
import time
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path

import numpy as np
from tqdm.auto import tqdm

from ._kernels import records as _records
from ._kernels.driver import AT_ANCHOR, run_chunk
from ._kernels.records import KernelParams
from ._kernels.workspace import HISTORY_CAPACITY, Workspace, kernel_params
from ._version import __version__
from .checkpoint import Checkpoint, capture, field_digest
from .methods import METHODS, Method, algorithm_version
from .obstacles import ObstacleField, field_obstacles
from .params import (
    MAX_MOVE_PER_DT,
    ParameterError,
    Params,
    State,
    check_run_size,
    is_real,
    start_speed,
)
from .start import SimulationError, draw_start, initial_state, overlapping, seed_sequences
from .trajectory import Trajectory

__all__ = ["SimulationError", "simulate"]

#: Steps per kernel call: fixed, so that showing progress never changes a trajectory; a
#: chunk boundary moves it at rounding level, so this is part of the pinned algorithm.
#: Chunks end at multiples of it (a continued run keeps them where one run has them).
CHUNK_STEPS = 1 << 27
#: Default wall time between two periodic checkpoints, in seconds.
CHECKPOINT_EVERY = 300.0
_FAILURES = {
    _records.STATUS_NONFINITE: "the state became non-finite",
    _records.STATUS_HISTORY_FULL: f"more than {HISTORY_CAPACITY} simultaneous contacts",
}


def _steps(duration: float, dt: float, name: str) -> int:
    n = round(duration / dt)
    if n < 1 or abs(n * dt - duration) > 1e-9 * max(duration, dt):
        raise ParameterError(f"{name} must be a positive multiple of dt = {dt:g}, got {duration!r}")
    return n


def _real(value: object, name: str, positive: bool = False) -> float:
    """``value`` as a finite float, ``> 0`` if ``positive`` else ``>= 0``, or a
    ParameterError naming ``name``."""
    if not is_real(value) or not math.isfinite(value) or value < 0 \
            or (positive and value == 0):
        raise ParameterError(f"{name} must be a finite real number {'>' if positive else '>='}"
                             f" 0, got {value!r}")
    return float(value)


def _check_speed(params: Params, state: State) -> None:
    """Refuse a start so fast that the rod would step past obstacles unseen
    (:data:`~rodfall.params.MAX_MOVE_PER_DT`). Later speeds are the contact law's to
    bound: an overlap past d/4 ends the run as ``outcome == "left_domain"``."""
    fastest = start_speed(params, state.vx, state.vy, state.omega)
    move = fastest * params.dt / params.contact_radius
    if move > MAX_MOVE_PER_DT:
        raise ParameterError(
            f"the rod would move {move:.3g} contact radii in its first dt (|v| + (l/2)|omega| "
            f"= {fastest:.3g} d per time unit, dt = {params.dt:g}); at most "
            f"{MAX_MOVE_PER_DT:g} resolves its contacts: start it slower (vx_std, "
            f"omega_std, state) or lower dt")


def simulate(params: Params, seed: int | None = None, *, obstacles: np.ndarray | None = None,
             state: State | None = None, T: float | None = None, sample_dt: float = 0.01,
             method: Method = "exact", vx_std: float = 1.0, omega_std: float | None = None,
             progress: bool = False, checkpoint: str | os.PathLike[str] | None = None,
             checkpoint_every: float = CHECKPOINT_EVERY) -> Trajectory:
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
        1024 dt in which the overlaps follow their quasi-static values (with friction
        too), bounded by each contact's geometry; impacts stay at
        ``dt``. It is a different discretisation of the same model, validated
        statistically (see the README), not sample by sample; its step boundaries
        include the samples, so its trajectory also depends on ``sample_dt``.
    vx_std, omega_std : float
        Spread of the random initial ``v_x`` and ``omega`` (``omega_std = 1/l`` if None).
    progress : bool
        Show a progress bar in simulated time.
    checkpoint : path, optional
        A run file that holds the run so far while it goes, rewritten (atomically) at
        the first chunk boundary (every ``CHUNK_STEPS`` steps) after each
        ``checkpoint_every`` seconds of wall time, and the whole run at the end: after a
        crash or a kill, :func:`rodfall.resume` of that file finishes the run as if it
        had never stopped.
    checkpoint_every : float
        Wall seconds between two periodic checkpoints (0: at every chunk boundary).

    Returns
    -------
    Trajectory
        Samples, the outcome (``"ran_to_T"``, ``"trapped"``, or ``"left_domain"``: an
        overlap passed half the contact distance, ``d/4`` for point obstacles, where the
        soft contact no longer models the impact; the run ends there, at ``t_end``, and
        ``stats`` add the ``exit_overlap`` (in d) and ``exit_normal_speed`` (its ``v_n``
        then, in ``sqrt(g d)``, or ``d`` per time unit where ``g = 0``) of that contact),
        and ``stats``: ``max_overlap`` (the largest overlap of any contact over the run, in
        ``d``), ``max_normal_speed`` (the largest normal approach speed ``v_n`` of any
        contact at its first step, in ``sqrt(g d)``; both 0 without contact),
        ``steps_integrated`` (steps computed one at a time, a coarse step counting once),
        ``steps_jumped`` / ``n_jumps`` (free flight done analytically), ``contact_steps``
        and ``contact_episodes``, the list rebuilds, ``coarse_steps`` /
        ``steps_coarse_covered`` (fast method: sustained steps longer than dt and the dt
        they cover), ``contact_steps_at_dt`` (contact steps by velocity Verlet at dt),
        ``sustained_steps_at_dt``, ``wall_seconds`` and ``cpu_seconds`` of the integration
        (the thread's CPU time: a paused or oversubscribed worker inflates the wall time
        only). ``checkpoint``: what :func:`rodfall.resume` needs to continue the run to
        a longer ``T``.

    Raises
    ------
    SimulationError
        The state became non-finite, or more contacts than the friction history holds.
    """
    if not is_real(checkpoint_every) or math.isnan(checkpoint_every) or checkpoint_every < 0:
        raise ParameterError(f"checkpoint_every must be a number of seconds >= 0, got "
                             f"{checkpoint_every!r}")
    run = _prepare(params, seed, obstacles, state, T, sample_dt, method, vx_std, omega_std)
    return _finish(run, progress, checkpoint, checkpoint_every)


def _finish(run: _Run, progress: bool, checkpoint: str | os.PathLike[str] | None,
            checkpoint_every: float) -> Trajectory:
    """Run a prepared (or restored) run to its end: its Trajectory, the run file
    ``checkpoint`` written along the way and at the end."""
    bar = (tqdm(total=run.duration, initial=run.ws.count("step") * run.params.dt, unit="t",
                leave=False,
                bar_format="{l_bar}{bar}| t={n:.1f}/{total:g} [{elapsed}<{remaining}]")
           if progress else None)  # tqdm costs ~0.1 ms even disabled: more than a run
    save = None
    if checkpoint is not None:
        path = Path(checkpoint)
        due = time.perf_counter() + checkpoint_every

        def save(wall: float, cpu: float) -> None:
            nonlocal due
            if time.perf_counter() >= due:
                _trajectory(run, wall, cpu).save(path)
                due = time.perf_counter() + checkpoint_every
    try:
        wall, cpu = _advance(run, bar, save)
    finally:
        if bar is not None:
            bar.close()
    traj = _trajectory(run, wall, cpu)
    if checkpoint is not None:
        traj.save(checkpoint)
    return traj


def _anchor_mode(run: _Run, n_stop: int) -> int:
    """``ANCHOR_WATCH`` for the chunk that ends a run which can be continued exactly
    (it ends on the sample grid, not at a chunk boundary), else ``ANCHOR_OFF``."""
    last = (n_stop == run.n_end and run.n_end % CHUNK_STEPS != 0
            and run.n_end % run.sample_every == 0)
    return _records.ANCHOR_WATCH if last else _records.ANCHOR_OFF


def _advance(run: _Run, bar: tqdm | None = None,
             save: Callable[[float, float], None] | None = None) -> tuple[float, float]:
    """Drive the kernels from the run's current step to its end (or trapping), chunk by
    chunk; ``save(wall, cpu)`` is offered the run between two chunks. Returns the wall
    and CPU seconds of the run so far (with those of earlier parts, ``run.seconds``)."""
    ws, p, field, n_end = run.ws, run.kernel, run.field, run.n_end
    arrays = ws.arrays(field)
    start, start_cpu = time.perf_counter(), time.thread_time()

    def seconds() -> tuple[float, float]:
        return (run.seconds[0] + time.perf_counter() - start,
                run.seconds[1] + time.thread_time() - start_cpu)

    while ws.count("step") < n_end and ws.count("status") == _records.STATUS_RUNNING:
        before = ws.count("step")
        n_stop = min(n_end, (before // CHUNK_STEPS + 1) * CHUNK_STEPS)
        ws.state[0]["anchor"] = _anchor_mode(run, n_stop)
        while True:
            code = run_chunk(ws.state, ws.counters, p, n_stop, arrays)
            if code == AT_ANCHOR:  # the state a longer run continues from: keep it
                run.anchor = capture(ws, ws.state, ws.counters)
            elif code == 0:  # reached n_stop, trapped or stopped
                break
            else:  # the far list outgrew the buffers: resume with longer ones
                ws.grow_lists(code)
                arrays = ws.arrays(field)
        if bar is not None:
            bar.update((ws.count("step") - before) * run.params.dt)
        if (save is not None and ws.count("step") < n_end
                and ws.count("status") == _records.STATUS_RUNNING):
            save(*seconds())
    return seconds()


@dataclass
class _Run:
    """A run set up for the kernels: its workspace, constants, field and start."""

    params: Params
    seed: int
    method: Method
    ws: Workspace
    kernel: KernelParams
    field: ObstacleField
    state: State
    counts: dict[str, int]
    duration: float
    n_end: int
    sample_every: int
    vx_std: float
    omega_std: float | None
    given_field: bool = False
    given_state: bool = False
    #: the kernel arrays at the anchor of the last chunk (``checkpoint.capture``)
    anchor: dict[str, np.ndarray] | None = None
    #: wall and CPU seconds of the parts run before (a resumed run)
    seconds: tuple[float, float] = (0.0, 0.0)


def _prepare(params: Params, seed: int | None, obstacles: np.ndarray | None,
             state: State | None, T: float | None, sample_dt: float, method: Method,
             vx_std: float, omega_std: float | None) -> _Run:
    """Check the arguments of :func:`simulate` and set the run up (field, start, buffers)."""
    if not isinstance(params, Params):
        raise ParameterError(f"params must be a rodfall.Params, got {type(params).__name__}")
    if state is not None and not isinstance(state, State):
        raise ParameterError(f"state must be a rodfall.State, got {type(state).__name__}")
    if method not in METHODS:
        raise ParameterError(f"method must be one of {METHODS}, got {method!r}")
    duration = params.run_time if T is None else _real(T, "T", positive=True)
    sample_dt = _real(sample_dt, "sample_dt", positive=True)
    if sample_dt > duration:
        raise ParameterError(f"sample_dt must be <= T = {duration:g} (at least two samples), "
                             f"got {sample_dt!r}")
    vx_std = _real(vx_std, "vx_std")
    if omega_std is not None:
        omega_std = _real(omega_std, "omega_std")
    check_run_size(params, duration, sample_dt)
    n_end = _steps(duration, params.dt, "T")
    sample_every = _steps(sample_dt, params.dt, "sample_dt")
    if seed is not None and (isinstance(seed, bool) or not isinstance(seed, int | np.integer)
                             or not 0 <= seed < 2**63):
        raise ParameterError(f"seed must be an integer in [0, 2^63), got {seed!r}")
    if seed is None:
        seed = int(np.random.SeedSequence().generate_state(1, np.uint64)[0] >> np.uint64(1))
    counts = {"field_redraws": 0, "theta_redraws": 0}
    given_state = state is not None
    if obstacles is None and state is None:
        field, state, counts = draw_start(params, seed, vx_std, omega_std)
    else:
        if obstacles is None:
            obstacles = field_obstacles(params, np.random.default_rng(seed_sequences(seed)[0]))
        field = ObstacleField(obstacles, params.box)
    if state is None:
        state, counts["theta_redraws"] = initial_state(
            params, field, np.random.default_rng(seed_sequences(seed)[1]), vx_std, omega_std)
    elif overlapping(field, params, state.x, state.y, state.theta):
        raise ParameterError("state overlaps an obstacle; start the rod in free space")
    _check_speed(params, state)

    ws = Workspace(state, n_end // sample_every + 1)
    p = kernel_params(params, len(field), method, sample_every)
    return _Run(params, seed, method, ws, p, field, state, counts, duration, n_end,
                sample_every, vx_std, omega_std, given_field=obstacles is not None,
                given_state=given_state)


def _trajectory(run: _Run, wall: float, cpu: float) -> Trajectory:
    """The :class:`Trajectory` of a finished run (a SimulationError if it broke; an
    overlap past the guard is the outcome ``"left_domain"``)."""
    params, ws, field, state, method = run.params, run.ws, run.field, run.state, run.method
    seed, counts, sample_every = run.seed, run.counts, run.sample_every
    vx_std, omega_std = run.vx_std, run.omega_std
    status = ws.count("status")
    t_end = float(ws.count("step") * params.dt)
    left = status == _records.STATUS_PENETRATED
    if status not in (_records.STATUS_RUNNING, _records.STATUS_TRAPPED) and not left:
        reason = _FAILURES.get(status, f"status {status}")
        raise SimulationError(f"run stopped at t = {t_end:.6g}: {reason}")

    count = ws.count("next_sample")
    final = np.array([ws.value(name) for name in ("x", "y", "theta", "vx", "vy", "omega")])
    final[0] += ws.value("shift_x")
    final[1] += ws.value("shift_y")
    trapped = status == _records.STATUS_TRAPPED
    speed_unit = math.sqrt(params.g * params.d) if params.g > 0.0 else 1.0
    q2 = ws.value("min_contact_q2")  # the deepest contact's (r - sqrt(q^2) is monotonic)
    deepest = run.kernel.radius - math.sqrt(q2) if q2 < math.inf else 0.0
    contact_stats = {"max_overlap": deepest / params.d,
                     "max_normal_speed": ws.value("max_vn") / speed_unit}
    if left:
        contact_stats["exit_overlap"] = ws.value("exit_overlap") / params.d
        contact_stats["exit_normal_speed"] = ws.value("exit_vn") / speed_unit
    # a whole run's columns are views of the buffer (column-major); a run cut short
    # copies its part, so that the unused rest is not kept alive
    whole = count == ws.n_samples
    x, y, theta, vx, vy, omega, n_contacts = (
        column if whole else column.copy()
        for column in (*ws.out[:count].T, ws.out_nc[:count]))
    return Trajectory(
        t=np.arange(count) * (sample_every * params.dt),
        x=x, y=y, theta=theta, vx=vx, vy=vy, omega=omega, n_contacts=n_contacts,
        trapped=trapped,
        outcome="left_domain" if left else "trapped" if trapped else "ran_to_T",
        t_trap=t_end if trapped else math.nan,
        y_trap=float(final[1] - state.y) if trapped else math.nan,
        params=params, seed=seed, sample_dt=sample_every * params.dt, t_end=t_end,
        final_state=final,
        stats={
            "method": method,
            **ws.stats(),
            **contact_stats,
            "wall_seconds": wall,
            "cpu_seconds": cpu,
            **counts,
            "n_obstacles": len(field),
            "vx_std": vx_std,
            "omega_std": 1.0 / params.l if omega_std is None else omega_std,
        },
        version=__version__,
        algorithm_version=algorithm_version(method),
        checkpoint=_checkpoint(run),
    )


def _checkpoint(run: _Run) -> Checkpoint:
    """The checkpoint of a run that ended or stopped between two chunks: the kernel
    arrays from which a longer run goes on (none for a run that trapped, or whose end
    is off the sample grid: its last steps were cut to that end)."""
    ws, state = run.ws, run.state
    step, status = ws.count("step"), ws.count("status")
    kernel: dict[str, np.ndarray] = {}
    if status == _records.STATUS_RUNNING and (step < run.n_end
                                              or run.n_end % run.sample_every == 0):
        if step == run.n_end and run.anchor is not None:
            kernel = run.anchor
        else:  # the lists and the mode are in the state, or the next chunk starts afresh
            kernel = capture(ws, ws.state, ws.counters)
    return Checkpoint(
        T=run.duration, start=np.array(state.as_tuple(), dtype=np.float64),
        start_from="state" if run.given_state else "seed",
        field_from="obstacles" if run.given_field else "seed",
        field_digest=field_digest(run.field.xy), chunk_steps=CHUNK_STEPS, kernel=kernel)


# -- the run's set-up and end, for the package's other drivers ---------------------------
# rodfall.batch (many runs in lanes) and rodfall.resume drive a run as `simulate` does:
# these names are their API into the engine (internal to the package, not the user's).
#: A run set up for the kernels: its parameters, field, workspace, constants and start.
PreparedRun = _Run
#: ``prepare_run(params, seed, obstacles, state, T, sample_dt, method, vx_std, omega_std)
#: -> PreparedRun``: check :func:`simulate`'s arguments and set the run up.
prepare_run = _prepare
#: ``finish_run(run, wall, cpu) -> Trajectory``: the trajectory of a run whose kernels
#: ended (raises its SimulationError if it broke); ``wall``, ``cpu`` its seconds.
finish_run = _trajectory
#: ``run_to_end(run, progress, checkpoint, checkpoint_every) -> Trajectory``: drive a
#: prepared (or restored) run to its end, as :func:`simulate` does.
run_to_end = _finish
#: ``anchor_mode(run, n_stop) -> int``: the ``anchor`` of the chunk that ends at ``n_stop``.
anchor_mode = _anchor_mode
