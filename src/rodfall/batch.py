"""Many runs at once, their contact steps taken side by side: `simulate_batch`, `simulate_many`.

A run's velocity-Verlet step in contact is a serial chain of ~45 ns that no rewrite of
one run shortens much. Sixteen runs stepped as the lanes of vector instructions take
~19 ns each (:mod:`rodfall._kernels.lanes`, ``benchmarks/lane_steps.py``). The exact
method spends nearly all its time in such steps wherever contacts dominate, so these
functions keep up to ``LANES`` runs in hand: each is driven as ``simulate`` drives it
(free flight, lists, samples), and whenever several are in contact their steps are
taken together. The trajectories are ``simulate``'s to the last bit; only the timing
stats differ (the batch's time, shared out). Runs of any conditions share the lanes.
"""

from __future__ import annotations

import time
from collections.abc import Iterable, Iterator, Mapping
from typing import Any

import numpy as np
from numba.typed import List
from tqdm.auto import tqdm

from . import engine as _engine
from ._kernels.batch import CHUNK_END, run_lanes
from ._kernels.driver import AT_ANCHOR
from ._kernels.lanes import LANES
from ._kernels.records import COUNTERS, ROD_STATE
from .checkpoint import capture
from .engine import PreparedRun, anchor_mode, finish_run, prepare_run, simulate
from .methods import Method
from .params import Params
from .start import SimulationError
from .trajectory import Trajectory

__all__ = ["LANES", "batchable", "simulate_batch", "simulate_many"]

#: Below this many runs in hand the lanes cost more than they save: a step of the lanes
#: costs the same whatever number of them is in use, and with 8 in contact it equals 8
#: engine steps (``benchmarks/lane_steps.py``: 18.7 ns per run-step with 16 in use,
#: 37.6 with 8, the engine 38.3); runs in hand are not all in contact. The rest run
#: one by one.
MIN_BUSY = 10

#: The keyword arguments of ``simulate`` a run of ``simulate_many`` may give.
RUN_KEYS = ("params", "seed", "T", "sample_dt", "method", "vx_std", "omega_std")


def batchable(params: Params, method: Method) -> bool:
    """Whether the lanes can take this run's contact steps: the exact and velocity-Verlet
    methods without friction (other runs are simulated one by one, with the same
    results)."""
    return method in ("exact", "verlet") and params.mu == 0.0




def _prepare_run(run: Mapping[str, Any]) -> PreparedRun:
    unknown = set(run) - set(RUN_KEYS)
    if unknown or "params" not in run:
        raise TypeError(f"a run is a mapping with 'params' and any of {RUN_KEYS[1:]}; "
                        f"got keys {sorted(run)}")
    return prepare_run(run["params"], run.get("seed"), None, None, run.get("T"),
                    run.get("sample_dt", 0.01), run.get("method", "exact"),
                    run.get("vx_std", 1.0), run.get("omega_std"))


def simulate_many(runs: Iterable[Mapping[str, Any]], *, tally: np.ndarray | None = None,
                  errors: str = "raise") -> Iterator[tuple[int, Trajectory | Exception]]:
    """Simulate runs of any conditions, up to ``LANES`` at a time, as they finish.

    Parameters
    ----------
    runs : iterable of mappings
        Each the keyword arguments of :func:`rodfall.simulate` for one run: ``params``
        and any of ``seed, T, sample_dt, method, vx_std, omega_std``. Read as needed
        (a run is set up, its field drawn, when a lane is free for it).
    tally : ndarray, shape (4,), int64, optional
        Diagnostics, added to: lane steps taken (``LANES`` per step of the lanes),
        those of lanes in use, lanes leaving, runs entering the lanes.
    errors : {"raise", "yield"}
        What a run whose set-up raises (a bad argument: ``ParameterError``,
        ``TypeError``) does: raise, ending the batch (default), or come out as that
        run's outcome like a SimulationError, the others going on (a campaign's batch).

    Yields
    ------
    (int, Trajectory or SimulationError)
        The run's index in ``runs`` and its trajectory (equal to ``simulate``'s in
        every sample, the final state and the step counters; ``stats["wall_seconds"]``
        and ``["cpu_seconds"]`` are the batch's times shared out by the steps each run
        integrated while it was in hand, ``stats["batch"]`` is True), or the
        SimulationError that stopped it (or found no start); in the order the runs
        finish. A bad argument raises ``ParameterError`` (or ``TypeError``) when its run
        is set up (or, with ``errors="yield"``, is that run's outcome).
    """
    if errors not in ("raise", "yield"):
        raise ValueError(f"errors must be 'raise' or 'yield', got {errors!r}")
    source = enumerate(runs)
    state = np.zeros(LANES, dtype=ROD_STATE)
    counters = np.zeros(LANES, dtype=COUNTERS)
    n_stop = np.zeros(LANES, dtype=np.int64)
    n_end = np.zeros(LANES, dtype=np.int64)
    busy = np.zeros(LANES, dtype=np.bool_)
    tally = np.zeros(4, dtype=np.int64) if tally is None else tally
    times = np.zeros((LANES, 2))  # each lane's run's share of wall and CPU seconds
    held: list[tuple[int, PreparedRun] | None] = [None] * LANES
    arrays: List | None = None
    params: List | None = None

    caught = SimulationError if errors == "raise" else Exception

    def take(i: int) -> Iterator[tuple[int, Trajectory | Exception]]:
        """Set the next batchable run up in lane ``i``; others are simulated here."""
        nonlocal arrays, params
        for index, spec in source:
            try:
                run = _prepare_run(spec)
            except caught as error:  # no free start in its field (...): its outcome
                yield index, error
                continue
            if not batchable(run.params, run.method):
                yield index, _alone(spec, caught)
                continue
            if arrays is None or params is None:  # typed lists take the first run's types
                arrays = List([run.ws.arrays(run.field)] * LANES)
                params = List([run.kernel] * LANES)
            arrays[i] = run.ws.arrays(run.field)
            params[i] = run.kernel
            held[i] = (index, run)
            state[i], counters[i] = run.ws.state[0], run.ws.counters[0]
            n_end[i] = run.n_end
            n_stop[i] = min(run.n_end, _engine.CHUNK_STEPS)
            state[i]["anchor"] = anchor_mode(run, int(n_stop[i]))
            busy[i] = True
            times[i] = 0.0
            return

    for i in range(LANES):
        yield from take(i)
    while busy.any():
        assert arrays is not None
        assert params is not None
        n_busy = int(busy.sum())
        before = counters["steps_integrated"].copy()
        wall, cpu = time.perf_counter(), time.thread_time()
        lane, code = run_lanes(state, counters, params, arrays, n_stop, n_end, busy,
                               _engine.CHUNK_STEPS, n_busy >= MIN_BUSY, tally)
        wall, cpu = time.perf_counter() - wall, time.thread_time() - cpu
        share = np.where(busy, counters["steps_integrated"] - before + 1, 0)
        times += np.outer(share / share.sum(), [wall, cpu])
        entry = held[lane]
        assert entry is not None
        index, run = entry
        if code == CHUNK_END:  # back in Python between chunks, as simulate (Ctrl-C)
            state[lane]["anchor"] = anchor_mode(run, int(n_stop[lane]))
            continue
        if code == AT_ANCHOR:  # where a longer run would go on (the run's checkpoint)
            run.anchor = capture(run.ws, state[lane:lane + 1], counters[lane:lane + 1])
            continue
        if code > 0:  # its far list outgrew the buffers
            run.ws.grow_lists(code)
            arrays[lane] = run.ws.arrays(run.field)
            continue
        run.ws.state[0], run.ws.counters[0] = state[lane], counters[lane]
        held[lane] = None
        busy[lane] = False
        try:
            traj: Trajectory | Exception = finish_run(run, *times[lane])
            traj.stats["batch"] = True  # type: ignore[union-attr]
        except caught as error:
            traj = error
        yield index, traj
        yield from take(lane)


def _alone(spec: Mapping[str, Any],
           caught: type[Exception] = SimulationError) -> Trajectory | Exception:
    try:
        return simulate(**spec)
    except caught as error:
        return error


def simulate_batch(params: Params, seeds: Iterable[int], *, T: float | None = None,
                   sample_dt: float = 0.01, method: Method = "exact", vx_std: float = 1.0,
                   omega_std: float | None = None,
                   progress: bool = False) -> list[Trajectory]:
    """``[simulate(params, seed, ...) for seed in seeds]``, the same trajectories, faster
    where contacts dominate (:func:`simulate_many`; up to ``LANES`` fields in memory).

    The arguments are :func:`rodfall.simulate`'s; ``progress`` shows a bar in runs. A
    run that breaks raises its SimulationError (naming its seed) after the others ended.
    """
    seeds = list(seeds)
    runs = ({"params": params, "seed": seed, "T": T, "sample_dt": sample_dt,
             "method": method, "vx_std": vx_std, "omega_std": omega_std} for seed in seeds)
    results: list[Trajectory | Exception | None] = [None] * len(seeds)
    with tqdm(total=len(seeds), unit="run", leave=False, disable=not progress) as bar:
        for index, result in simulate_many(runs):
            results[index] = result
            bar.update()
    for seed, outcome in zip(seeds, results, strict=True):
        if isinstance(outcome, SimulationError):
            raise SimulationError(f"seed {seed}: {outcome}") from outcome
    return results  # type: ignore[return-value]
