"""How a session cuts its runs into units for the executors: one by one, or lanes.

A policy deals the runs to do into units (:meth:`units`), says what an executor calls
for a unit (:meth:`call`) and how many runs a running unit holds (:meth:`in_hand`); any
executor (:mod:`.executors`) takes either.

- :class:`OneByOne`: a unit is one run (:func:`~.worker.execute_task`).
- :class:`Lanes`: a unit is a batch of runs of similar cost, executed through
  :func:`rodfall.simulate_many`, whose lanes take the contact steps of up to ``LANES``
  runs at once (:func:`~.worker.execute_batch`): the same run files. The batch's
  workers start no run once the deadline has passed or the session's stop file exists
  (:meth:`Lanes.close` makes it); the runs in hand finish first.
"""

from __future__ import annotations

import dataclasses
import os
import socket
import time
from collections.abc import Callable, Iterable, Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..batch import LANES, MIN_BUSY, batchable
from ..params import Params
from .plan import RunTask
from .session import finished_current
from .worker import RunOutcome, execute_batch, execute_task

__all__ = ["BATCH_RUNS", "STOP_FILE", "Call", "Lanes", "OneByOne", "Policy", "batch_size",
           "lanes_apply_to", "lanes_for"]

#: The file (one per session: ``STOP_FILE-<host>-<pid>-<ns>``) a lanes session touches to
#: tell its workers to start no more runs; left behind by an interrupted session, so
#: that a Dask batch still running (cancel cannot stop it) stops starting runs too.
STOP_FILE = ".stop-starting"
#: Runs per batch of a lanes session, at most: 4 fills of the lanes, so that a batch
#: spends little of its time with lanes running dry at its end.
BATCH_RUNS = 4 * LANES

@dataclass(frozen=True)
class Call:
    """What an executor calls for a unit: ``fn(*args, **kwargs)``; ``kind`` names it
    (``"run"`` or ``"batch"``, in a Dask task's key)."""

    fn: Callable[..., Any]
    args: tuple[Any, ...]
    kwargs: dict[str, Any]
    kind: str = "run"


@dataclass(frozen=True)
class OneByOne:
    """One run per unit."""

    lanes = False
    #: Seconds an executor waits for a unit before the session looks at its gate again
    #: (None: until one ends; nothing more starts while the gate is shut).
    poll: float | None = None

    def units(self, todo: Sequence[RunTask]) -> list[list[RunTask]]:
        return [[t] for t in todo]

    def call(self, unit: list[RunTask], stop: Callable[[], bool] | None = None) -> Call:
        return Call(execute_task, (unit[0],), {})

    def in_hand(self, units: Iterable[Sequence[RunTask]]) -> int:
        return sum(1 for _ in units)

    def for_threads(self, n_runs: int, threads: int) -> OneByOne:
        return self

    def close(self) -> None:
        """Nothing to tell: a unit is one run."""

    def end(self, status: str) -> None:
        """Nothing to clean up."""


@dataclass(frozen=True)
class Lanes:
    """Batches of at most ``size`` runs, dealt to ``groups`` shares (see :meth:`units`),
    whose workers start no run after ``deadline`` (``time.time()``) or once
    ``stop_file`` exists."""

    size: int
    deadline: float | None
    stop_file: str
    groups: int = 1
    lanes = True
    poll: float | None = 1.0

    def units(self, todo: Sequence[RunTask]) -> list[list[RunTask]]:
        """The runs (costliest first) dealt in turn into ``groups`` shares (one per
        worker: each an equal slice of every cost), each share cut into consecutive
        batches of at most ``size``, the shares' batches taken in turn.

        A batch so holds runs of similar cost, and its lanes stay full until its last
        few runs; in batches of every cost the few longest runs of each were left to end
        alone, one by one (``benchmarks/lanes_schedule.py`` models both)."""
        shares = [list(todo[g::self.groups]) for g in range(self.groups)]
        n = -(-len(shares[0]) // self.size) if todo else 0
        return [unit for j in range(n) for share in shares
                if (unit := share[j * self.size:(j + 1) * self.size])]

    def call(self, unit: list[RunTask], stop: Callable[[], bool] | None = None) -> Call:
        """``stop``: the driver's gate, where the batch runs in the driver's process."""
        kwargs = {} if stop is None else {"stop": stop}
        return Call(execute_batch, (unit, self.deadline, self.stop_file), kwargs, "batch")

    def in_hand(self, units: Iterable[Sequence[RunTask]]) -> int:
        """Runs in flight in running units, counted as the report counts them: the late
        files found afterwards are subtracted, so the units' finished files are added
        here (up to ``LANES`` runs are in hand per batch)."""
        n = 0
        for unit in units:
            finished = sum(finished_current(t) for t in unit) if len(unit) > 1 else 0
            n += min(LANES, len(unit) - finished) + finished
        return n

    def for_threads(self, n_runs: int, threads: int) -> Policy:
        """The same batching for ``threads`` workers (a Dask cluster's threads); one by
        one where the batches would be too small to use the lanes."""
        size = batch_size(n_runs, threads)
        if size < MIN_BUSY:
            return OneByOne()
        return dataclasses.replace(self, size=size, groups=threads)

    def close(self) -> None:
        """Tell the workers to start no more runs (the gate closed)."""
        Path(self.stop_file).touch()

    def end(self, status: str) -> None:
        """A session that ended (complete, paused) removes its stop file; one interrupted
        or stopped leaves it, so that a batch still running starts no more runs."""
        if status in ("complete", "paused", "incomplete"):
            Path(self.stop_file).unlink(missing_ok=True)
        else:
            self.close()


Policy = OneByOne | Lanes


def batch_size(n_runs: int, workers: int) -> int:
    """Runs per batch: a multiple of ``workers`` batches, of at most ``BATCH_RUNS``."""
    per_worker = max(1, -(-n_runs // workers))
    return -(-per_worker // -(-per_worker // BATCH_RUNS))


def _batchable(task: RunTask) -> bool:
    try:
        params = Params.from_dict(task.params)
    except Exception:  # a task that cannot run: its failure is recorded one by one
        return False
    return batchable(params, task.method)  # type: ignore[arg-type]


def lanes_apply_to(todo: Sequence[RunTask]) -> bool:
    """Whether lanes can take these runs: every one exact or verlet without friction."""
    return bool(todo) and all(_batchable(t) for t in todo)


def lanes_for(todo: Sequence[RunTask], workers: int, out: Path,
              deadline: float | None) -> Policy:
    """Batches for ``workers``: a multiple of them, of at most ``BATCH_RUNS`` runs, with a
    fresh stop file in ``out``; one by one where they would hold fewer than ``MIN_BUSY``
    runs (those never use the lanes, and a process pays a few seconds once to set the
    lanes up: lanes pay from a few dozen runs per worker)."""
    if batch_size(len(todo), workers) < MIN_BUSY:
        return OneByOne()
    for old in out.glob(f"{STOP_FILE}*"):  # a day old: no batch of theirs still runs
        if time.time() - old.stat().st_mtime > 86400:
            old.unlink(missing_ok=True)
    stop_file = out / f"{STOP_FILE}-{socket.gethostname()}-{os.getpid()}-{time.time_ns()}"
    return Lanes(batch_size(len(todo), workers), deadline, str(stop_file), groups=workers)


def outcomes_of(result: Any) -> list[RunOutcome]:
    """A unit's result as a list of outcomes (a run's, or a batch's)."""
    return result if isinstance(result, list) else [result]
