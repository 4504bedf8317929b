"""What a worker does with one task (or a batch of them): simulate, reduce, decimate,
write atomically.

Runs in the worker process (local pool or Dask worker); returns a small
:class:`RunOutcome`, never raises for a failed run (the error and its traceback travel
back to the driver instead).
"""

from __future__ import annotations

import math
import os
import signal
import socket
import threading
import time
import traceback
from collections.abc import Callable, Iterator
from dataclasses import dataclass, replace
from typing import Any

from ..analysis import run_record
from ..batch import simulate_many
from ..engine import simulate
from ..params import Params
from ..resume import resume
from ..trajectory import Trajectory
from .extend import fine_samples, shorter_run
from .plan import RunTask
from .storage import STORAGE_ERRNOS, storage_errno, stored_record, write_run

__all__ = ["RunOutcome", "decimate", "execute_batch", "execute_task", "init_pool_worker",
           "watch_parent"]


@dataclass(frozen=True)
class RunOutcome:
    """Result of one task as the driver sees it."""

    run_id: str
    ok: bool
    wall_seconds: float
    trapped: bool = False
    t_end: float = math.nan
    error: str = ""
    traceback: str = ""
    host: str = ""
    pid: int = 0
    #: The errno of writing the run file when it is one of
    #: :data:`~.storage.STORAGE_ERRNOS` (disk full, read-only): the campaign stops.
    storage_errno: int = 0
    #: The record written to the run file, as :func:`~.storage.read_record` reads it
    #: back (with ``seed`` and ``run_id``), so the driver's summary need not reread it.
    record: dict[str, Any] | None = None


def decimate(trajectory: Trajectory, store_dt: float) -> Trajectory:
    """Every ``store_dt / sample_dt``-th sample (from ``t = 0``); outcome and stats kept."""
    step = round(store_dt / trajectory.sample_dt)
    if step <= 1:
        return trajectory
    columns = ("t", "x", "y", "theta", "vx", "vy", "omega", "n_contacts")
    sliced = {name: getattr(trajectory, name)[::step].copy() for name in columns}
    return replace(trajectory, **sliced, sample_dt=step * trajectory.sample_dt)


def execute_task(task: RunTask) -> RunOutcome:
    """Run one task (or continue the shorter run it names, ``task.continue_from``) and
    write its file; failures come back as an outcome."""
    start = time.perf_counter()
    try:
        params = Params.from_dict(task.params)
        if task.continue_from:  # a shorter run of it, continued (sweep.extend)
            traj = resume(shorter_run(task), task.T)
        else:
            traj = simulate(params, seed=task.seed, T=task.T, sample_dt=task.sample_dt,
                            method=task.method,  # type: ignore[arg-type]
                            vx_std=task.vx_std, omega_std=task.omega_std, progress=False)
    except Exception as exc:
        return _failed(task, start, exc)
    return _write(task, traj, start)


def execute_batch(tasks: list[RunTask], deadline: float | None = None,
                  stop_file: str | None = None,
                  stop: Callable[[], bool] | None = None) -> list[RunOutcome]:
    """Run ``tasks`` through :func:`rodfall.simulate_many` (their contact steps in lanes,
    the same trajectories as :func:`execute_task`), each file written as its run ends.

    No run is started once ``time.time()`` passes ``deadline``, ``stop_file`` exists or
    ``stop()`` is true (the driver's time limit and SIGUSR1; ``stop`` in the driver's
    own process); those runs are left out of the outcomes, to run another time; the runs
    in hand (up to 16) finish first. A run's ``wall_seconds`` is its share of the
    batch's time. A task continuing a shorter run (``continue_from``) is done alone, by
    :func:`execute_task`.
    """
    outcomes: list[RunOutcome] = []
    started: list[RunTask] = []  # the tasks handed to simulate_many, by its index

    def runs() -> Iterator[dict[str, Any]]:
        for task in tasks:
            if ((deadline is not None and time.time() >= deadline)
                    or (stop_file is not None and os.path.exists(stop_file))
                    or (stop is not None and stop())):
                return
            if task.continue_from:
                outcomes.append(execute_task(task))
                continue
            try:
                params = Params.from_dict(task.params)
            except Exception as exc:  # this task's outcome; the others go on
                outcomes.append(_failed(task, time.perf_counter(), exc))
                continue
            started.append(task)
            yield {"params": params, "seed": task.seed, "T": task.T,
                   "sample_dt": task.sample_dt, "method": task.method,
                   "vx_std": task.vx_std, "omega_std": task.omega_std}

    start = time.perf_counter()
    try:
        for index, result in simulate_many(runs(), errors="yield"):
            task = started[index]
            if isinstance(result, Exception):
                tb = "".join(traceback.format_exception(result))
                outcomes.append(_failed(task, start, result, tb=tb))
                continue
            outcome = _write(task, result, time.perf_counter() - result.stats["wall_seconds"])
            outcomes.append(outcome)
            if outcome.storage_errno:
                break
    except Exception as exc:  # a kernel's error: the batch's runs in hand are lost
        done = {o.run_id for o in outcomes}
        outcomes += [_failed(t, start, exc) for t in tasks if t.run_id not in done]
    return outcomes


def _write(task: RunTask, traj: Trajectory, start: float) -> RunOutcome:
    """Reduce and write a finished run; the outcome (failed if the file cannot be written)."""
    host, pid = socket.gethostname(), os.getpid()
    try:
        record = run_record(traj, max_lag=task.max_lag, coarse_dt=task.coarse_dt)
    except Exception as exc:
        return _failed(task, start, exc)
    try:
        write_run(task.path, decimate(traj, task.store_dt), record, task.run_id,
                  task.state_point,
                  fine_samples(traj, task.coarse_dt) if task.extendable else None)
    except Exception as exc:
        code = storage_errno(exc)
        return _failed(task, start, exc, code if code in STORAGE_ERRNOS else 0)
    return RunOutcome(task.run_id, True, time.perf_counter() - start, trapped=traj.trapped,
                      t_end=traj.t_end, host=host, pid=pid,
                      record=stored_record(record, task.seed, task.run_id,
                                           traj.outcome == "left_domain",
                                           traj.stats.get("max_overlap", math.nan)))


def _failed(task: RunTask, start: float, exc: Exception, code: int = 0,
            tb: str | None = None) -> RunOutcome:
    seen: BaseException | None = exc
    while seen is not None:  # numba reports a Ctrl-C inside a kernel as a SystemError
        if isinstance(seen, KeyboardInterrupt):
            raise KeyboardInterrupt from exc
        seen = seen.__cause__ or seen.__context__
    return RunOutcome(task.run_id, False, time.perf_counter() - start,
                      error=f"{type(exc).__name__}: {exc}",
                      traceback=traceback.format_exc() if tb is None else tb,
                      host=socket.gethostname(), pid=os.getpid(), storage_errno=code)


def init_pool_worker(parent_pid: int) -> None:
    """Pool initializer: leave Ctrl-C (SIGINT) and SIGUSR1 (start no more runs) to the
    driver, which stops the workers itself, and exit when the driver dies
    (:func:`watch_parent`)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    if hasattr(signal, "SIGUSR1"):  # its default would kill a worker sent it by group
        signal.signal(signal.SIGUSR1, signal.SIG_IGN)
    watch_parent(parent_pid)


def watch_parent(parent_pid: int, interval: float = 0.5) -> None:
    """Pool initializer: exit this worker soon after the driver dies (even by SIGKILL).

    An orphaned worker would otherwise finish (or hang on) its queue with nobody left to
    collect the results; the run in flight is lost, which is allowed, and its temporary
    file is removed by the next driver.
    """
    def watch() -> None:
        while True:
            time.sleep(interval)
            if os.getppid() != parent_pid:
                os._exit(70)

    threading.Thread(target=watch, name="rodfall-watch-parent", daemon=True).start()
