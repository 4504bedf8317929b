"""Run a campaign: serially, on a local process pool, or on a Dask distributed cluster.

Only the driver writes the manifest and the failure files; workers write their own run
files, atomically (see :mod:`.storage`). Whatever is interrupted, the next call of
:func:`run_campaign` finds the finished files by name, removes stale temporary files,
and runs the rest: results do not depend on the backend, the order or the interruptions,
because every run's seed and file name follow from its state point alone.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import socket
import time
import traceback
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import ProcessPoolExecutor, as_completed
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .._version import __version__
from .estimate import run_seconds
from .plan import RunTask, plan_tasks
from .spec import CampaignSpec, Condition
from .storage import (
    campaign_lock,
    clear_failure,
    is_finished,
    read_failures,
    read_manifest,
    remove_stale_temp,
    write_failure,
    write_manifest,
)
from .worker import RunOutcome, execute_task, watch_parent

__all__ = ["CampaignReport", "default_workers", "run_campaign"]

#: Times a broken local pool (a worker process died) is rebuilt before giving up.
MAX_POOL_RESTARTS = 3
#: Seconds between manifest refreshes during a session.
MANIFEST_INTERVAL = 30.0


@dataclass
class CampaignReport:
    """What one :func:`run_campaign` call did."""

    out: Path
    n_planned: int
    n_skipped: int
    n_done: int = 0
    n_failed: int = 0
    wall_seconds: float = 0.0
    failed: list[str] = field(default_factory=list)
    #: The directory held another spec before; its runs not in this one are ignored.
    spec_changed: bool = False
    #: Why the summary table could not be rebuilt (empty when it was).
    summary_error: str = ""

    @property
    def complete(self) -> bool:
        return self.n_skipped + self.n_done == self.n_planned


def default_workers() -> int:
    try:
        return len(os.sched_getaffinity(0))
    except AttributeError:  # not Linux
        return os.cpu_count() or 1


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def _manifest(spec: CampaignSpec, plan: Sequence[RunTask], previous: dict[str, Any],
              out: Path) -> dict[str, Any]:
    failures = read_failures(out)
    planned = {t.run_id for t in plan}
    return {
        "format": "rodfall-campaign",
        "format_version": 1,
        "rodfall_version": __version__,
        "created": previous.get("created", _now()),
        "spec": spec.to_dict(),
        "runs": [{"run_id": t.run_id, "l": t.point.l, "rho_l2": t.point.rho_l2,
                  "mu": t.point.mu, "realization": t.point.realization, "seed": t.seed}
                 for t in plan],
        "cut": [c._asdict() for c in spec.cut()],
        "failures": {k: v for k, v in failures.items() if k in planned},
        "sessions": list(previous.get("sessions", [])),
    }


def _failure(task: RunTask, exc: BaseException) -> RunOutcome:
    tb = "".join(traceback.format_exception(exc))
    return RunOutcome(task.run_id, False, math.nan, error=f"{type(exc).__name__}: {exc}",
                      traceback=tb)


def run_campaign(spec: CampaignSpec, out: str | Path, *, workers: int | None = None,
                 scheduler: Any = None, progress: bool = False, redo_failed: bool = True,
                 tasks: Sequence[RunTask] | None = None, summarize: bool = True,
                 on_outcome: Callable[[RunOutcome], None] | None = None) -> CampaignReport:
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
    """
    start = time.perf_counter()
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    with campaign_lock(out):
        remove_stale_temp(out)
        plan = plan_tasks(spec, out)
        todo_all = list(plan if tasks is None else tasks)
        failed_before = read_failures(out)
        todo = [t for t in todo_all if not is_finished(t.path, t.run_id)
                and (redo_failed or t.run_id not in failed_before)]
        cost = {c: run_seconds(spec, c) for c in spec.conditions()}
        todo.sort(key=lambda t: -cost.get(Condition(*t.point[:3]), 0.0))
        report = CampaignReport(out, len(todo_all), len(todo_all) - len(todo))
        try:
            previous = read_manifest(out)
        except FileNotFoundError:
            previous = {}
        report.spec_changed = bool(previous) and previous.get("spec") != spec.to_dict()
        manifest = _manifest(spec, plan, previous, out)
        n_workers = min(workers or default_workers(), max(1, len(todo)))
        backend = "dask" if scheduler is not None else ("serial" if n_workers <= 1 else "pool")
        session = {"started": _now(), "host": socket.gethostname(), "backend": backend,
                   "workers": None if backend == "dask" else n_workers, "n_todo": len(todo),
                   "status": "running"}
        manifest["sessions"].append(session)
        write_manifest(out, manifest)

        bar = tqdm(total=len(todo), unit="run", disable=not progress, dynamic_ncols=True)
        last_write = time.monotonic()

        def handle(outcome: RunOutcome) -> None:
            nonlocal last_write
            if outcome.ok:
                clear_failure(out, outcome.run_id)
                report.n_done += 1
            else:
                task = by_id[outcome.run_id]
                write_failure(out, outcome.run_id, {
                    "run_id": outcome.run_id, **task.point._asdict(), "seed": task.seed,
                    "error": outcome.error, "traceback": outcome.traceback,
                    "host": outcome.host, "pid": outcome.pid, "time": _now()})
                report.n_failed += 1
                report.failed.append(outcome.run_id)
            bar.update(1)
            bar.set_postfix(done=report.n_done, failed=report.n_failed, refresh=False)
            if on_outcome is not None:
                on_outcome(outcome)
            if time.monotonic() - last_write > MANIFEST_INTERVAL:
                report.wall_seconds = time.perf_counter() - start
                _refresh(out, manifest, session, report, "running")
                last_write = time.monotonic()

        by_id = {t.run_id: t for t in todo}
        status = "interrupted"
        try:
            if backend == "dask":
                _run_dask(todo, scheduler, handle)
            elif backend == "serial":
                for task in todo:
                    handle(execute_task(task))
            else:
                _run_pool(todo, n_workers, handle)
            status = "complete" if report.complete else "incomplete"
        finally:
            bar.close()
            # a worker killed mid-write leaves its temporary file (its pid is dead by now)
            remove_stale_temp(out)
            report.wall_seconds = time.perf_counter() - start
            _refresh(out, manifest, session, report, status)
        if summarize:
            from .campaign import write_summary

            try:
                write_summary(out)
            except Exception as exc:  # the runs are safe; `rodfall analyze` can retry
                report.summary_error = f"{type(exc).__name__}: {exc}"
        return report


def _refresh(out: Path, manifest: dict[str, Any], session: dict[str, Any],
             report: CampaignReport, status: str) -> None:
    planned = {r["run_id"] for r in manifest["runs"]}
    manifest["failures"] = {k: v for k, v in read_failures(out).items() if k in planned}
    session.update(status=status, n_done=report.n_done, n_failed=report.n_failed,
                   wall_seconds=round(report.wall_seconds, 3),
                   finished=_now() if status != "running" else None)
    write_manifest(out, manifest)


def _run_pool(todo: Iterable[RunTask], workers: int,
              handle: Callable[[RunOutcome], None]) -> None:
    """Local process pool (spawn); a pool broken by a dying worker is rebuilt."""
    pending = {t.run_id: t for t in todo}
    context = multiprocessing.get_context("spawn")
    for _attempt in range(MAX_POOL_RESTARTS + 1):
        pool = ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                   initializer=watch_parent, initargs=(os.getpid(),))
        clean = False
        try:
            futures = {pool.submit(execute_task, t): t for t in pending.values()}
            broken = False
            for fut in as_completed(futures):
                exc = fut.exception()
                if isinstance(exc, BrokenProcessPool):
                    broken = True
                    continue
                outcome = fut.result() if exc is None else _failure(futures[fut], exc)
                del pending[outcome.run_id]
                handle(outcome)
            clean = True
        finally:
            if not clean:  # interrupted: do not wait for the runs in flight
                for process in list(getattr(pool, "_processes", {}).values()):
                    process.terminate()
            pool.shutdown(wait=clean, cancel_futures=True)
        if not broken:
            return
    for task in list(pending.values()):
        handle(RunOutcome(task.run_id, False, math.nan,
                          error=f"BrokenProcessPool: a worker process died "
                                f"{MAX_POOL_RESTARTS + 1} times; run not attempted again"))


def _run_dask(todo: Sequence[RunTask], scheduler: Any,
              handle: Callable[[RunOutcome], None]) -> None:
    """Dask distributed: tasks keyed by run id; a task whose worker died is rescheduled
    by the scheduler (up to ``distributed.scheduler.allowed-failures`` times)."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    own = not isinstance(scheduler, Client)
    if own and Path(str(scheduler)).is_file():
        client = Client(scheduler_file=str(scheduler))
    else:
        client = Client(scheduler) if own else scheduler
    futures: list[Any] = []
    try:
        if not todo:
            return
        futures = client.map(execute_task, list(todo),
                             key=[f"rodfall-run-{t.run_id}" for t in todo], pure=False)
        by_key = {f.key: t for f, t in zip(futures, todo, strict=True)}
        for fut in dask_completed(futures):
            try:
                outcome = fut.result()
            except Exception as exc:
                outcome = _failure(by_key[fut.key], exc)
            fut.release()
            handle(outcome)
        futures = []
    finally:
        if futures:
            client.cancel(futures)
        if own:
            client.close()
