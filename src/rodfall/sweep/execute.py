"""Run a campaign: serially, on a local process pool, or on a Dask distributed cluster.

:func:`run_campaign` joins the parts: the session's core (:mod:`.session`: the plan,
what is done, stale or failed, the manifest and the report), a batching policy
(:mod:`.batching`: one run per unit, or batches in lanes), an executor (:mod:`.executors`:
this process, a local pool, Dask) and the gate that stops starting runs
(:mod:`.control`: the time limit and SIGUSR1). Results do not depend on the backend,
the order or the interruptions, because every run's seed and file name follow from its
state point alone.
"""

from __future__ import annotations

import numbers
import os
import threading
import time
from collections.abc import Callable, Sequence
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .batching import OneByOne, Policy, lanes_apply_to, lanes_for
from .control import Gate, format_duration, no_sigint, parse_duration
from .executors import DaskExecutor, Executor, PoolExecutor, SchedulerError, SerialExecutor, drive
from .plan import RunTask
from .select import Selection, select_points
from .session import (
    STALE_CHOICES,
    CampaignInterrupted,
    CampaignMismatchError,
    CampaignReport,
    Session,
    StaleRunsError,
    StopCampaign,
    open_session,
)
from .spec import CampaignSpec
from .storage import campaign_lock
from .worker import RunOutcome

__all__ = ["STALE_CHOICES", "CampaignInterrupted", "CampaignMismatchError", "CampaignReport",
           "SchedulerError", "StaleRunsError", "default_workers", "format_duration",
           "parse_duration", "run_campaign"]


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def run_campaign(spec: CampaignSpec, out: str | Path, *, workers: int | None = None,
                 scheduler: Any = None, progress: bool = False, redo_failed: bool = True,
                 tasks: Sequence[RunTask] | None = None, summarize: bool = True,
                 on_outcome: Callable[[RunOutcome], None] | None = None,
                 stale: str = "refuse", time_limit: float | None = None,
                 stop_starting: threading.Event | None = None,
                 replace_spec: bool = False, lanes: bool = True,
                 select: Selection | None = None) -> CampaignReport:
    """Run the missing runs of ``spec`` into the campaign directory ``out``.

    Parameters
    ----------
    workers : int, optional
        Local processes (default: the CPUs available); 1 runs in this process.
    scheduler : str or distributed.Client, optional
        Address of a Dask distributed scheduler (``tcp://HOST:PORT``), a scheduler file
        (``dask scheduler --scheduler-file``) or a client; the
        workers must see ``out`` under the same path (a shared file system).
    redo_failed : bool
        Rerun runs that failed before (default) or leave them failed.
    tasks : sequence of RunTask, optional
        Tasks to execute instead of the spec's plan (tests inject faults this way).
    summarize : bool
        Rebuild ``summary.csv`` / ``summary.parquet`` at the end.
    on_outcome : callable, optional
        Called with each :class:`~.worker.RunOutcome` as it arrives.
    stale : {"refuse", "rerun", "keep"}
        Finished runs whose file records another method or algorithm version than the
        installed one (:mod:`rodfall.methods`) are *stale*. ``"refuse"`` (default) raises
        :class:`StaleRunsError` before anything runs, unless each of them was kept
        before; ``"rerun"`` redoes them; ``"keep"`` keeps them and records them in the
        manifest (``kept_stale``).
    time_limit : float, optional
        Wall seconds after which no run is started (a batch job's time limit less the
        longest run): the runs in flight finish, then the call returns with ``paused``
        set; the next call resumes.
    stop_starting : threading.Event, optional
        The same on demand: once set, no run is started (the CLI sets it on SIGUSR1).
    replace_spec : bool
        Run ``spec`` in a directory that holds a campaign of another name
        (:class:`CampaignMismatchError` otherwise). A spec of the same name (more
        realizations, another grid) is always taken. Either way the finished runs it
        shares are reused, the others kept and ignored, and the replaced spec is appended
        to the manifest's ``spec_history``.
    select : Selection, optional
        Run only part of the campaign (``--where``, ``--shard``; :mod:`.select`): the
        report counts that part (``complete`` when all of it is done), the manifest
        still plans the whole campaign, and the session records the selection. Run ids
        and seeds do not depend on it. :class:`~.select.SelectionError` (a ValueError)
        before anything runs for an unknown key or a selection of no run.
    lanes : bool
        True (default): execute the runs in batches through
        :func:`rodfall.simulate_many`, whose lanes take the contact steps of up to
        ``LANES`` runs at once: the same run files, in about half the CPU time where
        contacts dominate (when every run to do uses the exact or velocity-Verlet method
        without friction; otherwise ignored). A batch is
        one task of the pool or of Dask (or runs in this process); each run's file is
        written as the run ends, so an interrupted batch loses only its runs in hand,
        and no run is started once ``time_limit`` has passed or ``stop_starting`` is set
        (on Dask, seen when the next batch ends); the runs in hand finish first.
        False: one run per task (progress and the time limit per run).

    Returns a :class:`CampaignReport`. A run that raises is recorded as failed and the
    others go on; a run file that cannot be written because the disk (or quota) is full
    or the directory is read-only (:data:`~.storage.STORAGE_ERRNOS`) is recorded as
    failed and *stops* the campaign (every further run would fail too): the report's
    ``stopped`` says why. Ctrl-C (:class:`KeyboardInterrupt`) stops it too: the runs in
    flight are discarded, the manifest records the session as interrupted, and
    :class:`CampaignInterrupted` (a :class:`KeyboardInterrupt`) carries the report.
    """
    _check(stale, workers, time_limit)
    if select and tasks is None:
        select_points(spec, select)  # a bad selection is refused before anything is made
    start = time.perf_counter()
    gate = Gate(start, time_limit, stop_starting)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    with campaign_lock(out):
        session = open_session(spec, out, tasks=tasks, select=select, stale=stale,
                               redo_failed=redo_failed, replace_spec=replace_spec,
                               start=start)
        session.on_outcome = on_outcome
        _run_session(session, workers, scheduler, progress, lanes, gate)
        if summarize and not session.report.stopped:
            session.summarize()
        return session.report


def _check(stale: str, workers: int | None, time_limit: float | None) -> None:
    if stale not in STALE_CHOICES:
        raise ValueError(f"stale must be one of {STALE_CHOICES}, got {stale!r}")
    if workers is not None and (isinstance(workers, bool)
                                or not isinstance(workers, numbers.Integral) or workers < 1):
        raise ValueError(f"workers must be a positive integer or None, got {workers!r}")
    if time_limit is not None and not time_limit > 0:
        raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit!r}")


def _run_session(session: Session, workers: int | None, scheduler: Any, progress: bool,
                 lanes: bool, gate: Gate) -> None:
    """Execute the session's runs on the backend asked for, then close its book (also
    when interrupted: :class:`CampaignInterrupted` carries the report)."""
    todo = session.todo
    n_workers = min(workers or default_workers(), max(1, len(todo)))
    backend = "dask" if scheduler is not None else ("serial" if n_workers <= 1 else "pool")
    policy: Policy = OneByOne()
    if lanes and lanes_apply_to(todo):
        policy = lanes_for(todo, n_workers if backend == "pool" else 1, session.out,
                           gate.deadline())
    session.begin(backend=backend, workers=None if backend == "dask" else n_workers,
                  time_limit=gate.time_limit, lanes=policy.lanes)
    bar = tqdm(total=len(todo), unit="run", disable=not progress, dynamic_ncols=True)

    def handle(outcome: RunOutcome) -> None:
        bar.update(1)
        bar.set_postfix(done=session.report.n_done, failed=session.report.n_failed,
                        refresh=False)
        session.record(outcome)

    status, in_flight = "interrupted", 0
    interrupted: KeyboardInterrupt | None = None
    executor: Executor | None = None
    try:
        if todo and gate.open():  # nothing to run needs no scheduler
            executor = _executor(backend, n_workers, scheduler)
            if backend == "dask":  # a batch per worker thread at least
                policy = policy.for_threads(len(todo), executor.slots())
                session.entry["lanes"] = policy.lanes
            drive(executor, policy, todo, handle, gate)
        status = "complete" if session.report.complete else "incomplete"
    except StopCampaign as exc:
        status, in_flight = "stopped", getattr(exc, "in_flight", 0)
    except SchedulerError:  # nothing ran: the session says why, not "interrupted"
        status = "scheduler unreachable"
        raise
    except KeyboardInterrupt as exc:
        interrupted, in_flight = exc, getattr(exc, "in_flight", 0)
    finally:
        with no_sigint():  # a second Ctrl-C does not cut the clean-up short
            bar.close()
            if executor is not None:
                executor.close()
            status = session.finish(status, in_flight,
                                    lambda: gate.reason if not gate.open() else "")
            policy.end(status)
    if interrupted is not None:
        raise CampaignInterrupted(session.report) from interrupted


def _executor(backend: str, workers: int, scheduler: Any) -> Executor:
    if backend == "dask":
        return DaskExecutor(scheduler)
    if backend == "pool":
        return PoolExecutor(workers)
    return SerialExecutor()
