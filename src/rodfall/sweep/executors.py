"""Where units of runs execute: in this process, on a local process pool, on Dask.

Every executor meets one protocol, :class:`Executor` (in the manner of
``concurrent.futures``): ``submit`` a unit's call and get a handle, ``wait`` for some
handles to end, take a handle's ``outcomes``, ``stop`` at once (an interrupt) or
``close`` (the end). :func:`drive` runs a session's units through any of them: it
submits while the gate is open and a slot is free, hands each run's outcome on, and
says how many runs were in flight when it was stopped. What a unit is (one run, or a
batch in lanes) is the policy's (:mod:`.batching`); what came back is the session's
(:mod:`.session`).
"""

from __future__ import annotations

import contextlib
import math
import multiprocessing
import os
from collections import deque
from collections.abc import Callable, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor
from concurrent.futures import wait as futures_wait
from concurrent.futures.process import BrokenProcessPool
from pathlib import Path
from typing import Any, Protocol

from .batching import Call, Policy, outcomes_of
from .control import Gate, no_sigint, usr1_blocked
from .plan import RunTask
from .session import failure_outcome, finished_current
from .worker import RunOutcome, init_pool_worker

__all__ = ["MAX_POOL_RESTARTS", "DaskExecutor", "Executor", "PoolExecutor", "SchedulerError",
           "SerialExecutor", "drive"]

#: Times a broken local pool (a worker process died) is rebuilt before giving up.
MAX_POOL_RESTARTS = 3


class SchedulerError(RuntimeError):
    """The Dask scheduler given could not be reached; no run was started."""


class Executor(Protocol):
    """What :func:`drive` needs of a backend."""

    #: Units run in the driver's process (a batch then sees the gate itself).
    in_process: bool

    def slots(self) -> int:
        """Units that may run at once (workers, threads)."""

    def submit(self, call: Call, unit: list[RunTask]) -> Any:
        """Start ``call`` (a unit's); returns its handle."""

    def wait(self, handles: Sequence[Any], timeout: float | None) -> list[Any]:
        """The handles among ``handles`` that ended (at least one, unless ``timeout``)."""

    def outcomes(self, handle: Any, unit: list[RunTask]) -> list[RunOutcome] | None:
        """The outcomes of an ended unit (its failures as outcomes), or None when the
        backend lost it (a broken pool): :meth:`recover`, then submit it again."""

    def recover(self) -> bool:
        """Make the backend usable again after a lost unit; False when it gives up."""

    def in_flight(self, running: dict[Any, list[RunTask]]) -> list[list[RunTask]]:
        """The units running now (of ``running``, the submitted ones not yet taken)."""

    def stop(self) -> None:
        """Stop at once: the units running are discarded."""

    def close(self) -> None:
        """The end: release the backend."""


def drive(executor: Executor, policy: Policy, todo: Sequence[RunTask],
          handle: Callable[[RunOutcome], None], gate: Gate) -> int:
    """Run ``todo`` through ``executor`` in the ``policy``'s units, each run's outcome to
    ``handle``, submitting only while ``gate`` is open. Returns 0, or on any exception
    (Ctrl-C, a stop) sets the exception's ``in_flight`` (runs discarded) and re-raises."""
    queue = deque(policy.units(todo))
    running: dict[Any, list[RunTask]] = {}

    def stop() -> bool:
        return not gate.open()
    try:
        while True:
            while queue and len(running) < executor.slots() and gate.open():
                unit = queue.popleft()
                call = policy.call(unit, stop if executor.in_process else None)
                running[executor.submit(call, unit)] = unit
            if not running:
                return 0
            ended = executor.wait(list(running), policy.poll)
            if not gate.open():
                policy.close()
            lost = []
            for h in ended:
                unit = running.pop(h)
                outcomes = executor.outcomes(h, unit)
                if outcomes is None:
                    lost.append(unit)
                    continue
                for outcome in outcomes:
                    handle(outcome)
            if lost:
                _requeue(executor, queue, lost, running, handle)
    except BaseException as exc:
        exc.in_flight = policy.in_hand(executor.in_flight(running))  # type: ignore[attr-defined]
        executor.stop()
        raise


def _requeue(executor: Executor, queue: deque[list[RunTask]], lost: list[list[RunTask]],
             running: dict[Any, list[RunTask]], handle: Callable[[RunOutcome], None]) -> None:
    """Units a broken pool lost (every running one is lost with it, unless it ended
    first): their runs without a finished file go first in the queue of the rebuilt
    pool; when it cannot be rebuilt, every run left fails."""
    for h in executor.wait(list(running), 0):
        outcomes = executor.outcomes(h, running[h])
        if outcomes is not None:
            del running[h]
            for outcome in outcomes:
                handle(outcome)
    lost += list(running.values())
    running.clear()
    units = [[t for t in unit if not finished_current(t)] for unit in lost]
    if executor.recover():
        queue.extendleft(reversed([u for u in units if u]))
        return
    for task in [t for u in [*units, *queue] for t in u]:
        handle(RunOutcome(task.run_id, False, math.nan,
                          error=f"BrokenProcessPool: a worker process died "
                                f"{MAX_POOL_RESTARTS + 1} times; run not attempted again"))
    queue.clear()


class _Done:
    """A unit run to its end at submission (the serial executor's handle)."""

    def __init__(self, result: Any = None, error: BaseException | None = None) -> None:
        self.result, self.error = result, error


class SerialExecutor:
    """Units run in this process, one at a time (``workers=1``); a batch in lanes sees
    the gate itself (``stop``) between runs."""

    in_process = True

    def __init__(self) -> None:
        self.current: list[RunTask] | None = None  # the unit running (for an interrupt)

    def slots(self) -> int:
        return 1

    def submit(self, call: Call, unit: list[RunTask]) -> _Done:
        self.current = unit
        try:
            done = _Done(call.fn(*call.args, **call.kwargs))
        except Exception as exc:  # as a pool would report it
            done = _Done(error=exc)
        self.current = None  # (a Ctrl-C leaves it set: the unit was in flight)
        return done

    def wait(self, handles: Sequence[Any], timeout: float | None) -> list[Any]:
        return list(handles)

    def outcomes(self, handle: _Done, unit: list[RunTask]) -> list[RunOutcome]:
        if handle.error is not None:
            return [failure_outcome(t, handle.error) for t in unit]
        return outcomes_of(handle.result)

    def recover(self) -> bool:
        return False

    def in_flight(self, running: dict[Any, list[RunTask]]) -> list[list[RunTask]]:
        return [self.current] if self.current is not None else []

    def stop(self) -> None:
        """Nothing runs elsewhere."""

    def close(self) -> None:
        """Nothing to release."""


class PoolExecutor:
    """A local process pool (spawn) of ``workers`` processes, each started with SIGINT and
    SIGUSR1 left to the driver; a pool broken by a dying worker is rebuilt (up to
    :data:`MAX_POOL_RESTARTS` times)."""

    in_process = False

    def __init__(self, workers: int) -> None:
        self.workers = workers
        self.restarts = 0
        self.pool = self._pool()

    def _pool(self) -> ProcessPoolExecutor:
        context = multiprocessing.get_context("spawn")
        with usr1_blocked():  # its queues' locks start the resource tracker
            return ProcessPoolExecutor(max_workers=self.workers, mp_context=context,
                                       initializer=init_pool_worker, initargs=(os.getpid(),))

    def slots(self) -> int:
        return self.workers

    def submit(self, call: Call, unit: list[RunTask]) -> Future[Any]:
        with no_sigint(), usr1_blocked():  # the workers start during a submission
            try:
                return self.pool.submit(call.fn, *call.args, **call.kwargs)
            except BrokenProcessPool as exc:  # a worker died since the last wait
                broken: Future[Any] = Future()
                broken.set_exception(exc)
                return broken

    def wait(self, handles: Sequence[Any], timeout: float | None) -> list[Any]:
        ended, _ = futures_wait(handles, timeout=timeout, return_when=FIRST_COMPLETED)
        return list(ended)

    def outcomes(self, handle: Future[Any], unit: list[RunTask]) -> list[RunOutcome] | None:
        exc = handle.exception()
        if isinstance(exc, BrokenProcessPool):
            return None
        if exc is not None:
            return [failure_outcome(t, exc) for t in unit]
        return outcomes_of(handle.result())

    def recover(self) -> bool:
        self.pool.shutdown(wait=False, cancel_futures=True)
        if self.restarts >= MAX_POOL_RESTARTS:
            return False
        self.restarts += 1
        self.pool = self._pool()
        return True

    def in_flight(self, running: dict[Any, list[RunTask]]) -> list[list[RunTask]]:
        return [u for f, u in running.items() if f.running()][:self.workers]

    def stop(self) -> None:
        """Terminate the workers (their runs are discarded), dead before their temporary
        files are cleaned up."""
        processes = list(getattr(self.pool, "_processes", {}).values())
        for process in processes:
            process.terminate()
        for process in processes:
            process.join(timeout=5)
        self.pool.shutdown(wait=False, cancel_futures=True)

    def close(self) -> None:
        self.pool.shutdown(wait=True)


class DaskExecutor:
    """A Dask distributed cluster: ``scheduler`` an address (``tcp://HOST:PORT``), a
    scheduler file or a ``distributed.Client``. A unit is a task keyed by its first run's
    id; a task whose worker died is rescheduled by the scheduler (up to
    ``distributed.scheduler.allowed-failures`` times). As many units are submitted as the
    cluster has threads (an adaptive cluster's count, asked again each time)."""

    in_process = False

    def __init__(self, scheduler: Any) -> None:
        from distributed import Client

        self.live: set[Any] = set()  # futures submitted, not yet taken
        self.own = not isinstance(scheduler, Client)
        try:
            if self.own and Path(str(scheduler)).is_file():
                self.client = Client(scheduler_file=str(scheduler))
            else:
                self.client = Client(scheduler) if self.own else scheduler
        except OSError as exc:  # distributed raises OSError (TimeoutError) when unreachable
            raise SchedulerError(f"cannot reach the Dask scheduler {scheduler}: "
                                 f"{exc}") from None

    def slots(self) -> int:
        return int(max(1, sum(self.client.nthreads().values())))

    def submit(self, call: Call, unit: list[RunTask]) -> Any:
        future = self.client.submit(call.fn, *call.args, **call.kwargs, pure=False,
                                    key=f"rodfall-{call.kind}-{unit[0].run_id}")
        self.live.add(future)
        return future

    def wait(self, handles: Sequence[Any], timeout: float | None) -> list[Any]:
        from distributed import wait as dask_wait

        try:
            ended, _ = dask_wait(list(handles), timeout=timeout, return_when=FIRST_COMPLETED)
        except TimeoutError:
            return []
        return list(ended)

    def outcomes(self, handle: Any, unit: list[RunTask]) -> list[RunOutcome]:
        try:
            result = outcomes_of(handle.result())
        except Exception as exc:
            result = [failure_outcome(t, exc) for t in unit]
        self.live.discard(handle)
        handle.release()
        return result

    def recover(self) -> bool:
        return False

    def in_flight(self, running: dict[Any, list[RunTask]]) -> list[list[RunTask]]:
        try:
            threads = self.slots()
        except Exception:  # the scheduler is gone: nothing to count
            return []
        return [u for f, u in running.items() if not f.done()][:threads]

    def stop(self) -> None:
        """Cancel the tasks not taken (a batch already running cannot be stopped: its
        session's stop file tells it to start no more runs)."""
        with contextlib.suppress(Exception):  # the scheduler is gone: nothing to cancel
            self.client.cancel(list(self.live))
        self.live.clear()

    def close(self) -> None:
        if self.own and self.client.status not in ("closed", "closing"):
            self.client.close()
