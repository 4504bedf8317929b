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
from ..methods import ALGORITHM_VERSIONS, algorithm_version
from .estimate import run_seconds
from .plan import RunTask, plan_tasks
from .spec import CampaignSpec, Condition
from .storage import (
    FORMAT_VERSION,
    campaign_lock,
    clear_failure,
    read_failures,
    read_manifest,
    remove_stale_temp,
    run_info,
    write_failure,
    write_manifest,
)
from .worker import RunOutcome, execute_task, watch_parent

__all__ = ["STALE_CHOICES", "CampaignReport", "StaleRunsError", "default_workers",
           "run_campaign"]

#: What :func:`run_campaign` does with stale runs (made with another algorithm version).
STALE_CHOICES = ("refuse", "rerun", "keep")


class StaleRunsError(RuntimeError):
    """Finished runs of the campaign were made with another algorithm than the installed
    one; ``runs`` lists them (dicts with ``run_id, l, rho_l2, mu, realization, method,
    algorithm_version``). Nothing was run."""

    def __init__(self, message: str, runs: list[dict[str, Any]]) -> None:
        super().__init__(message)
        self.runs = runs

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
    #: Stale runs redone (``stale="rerun"``) or kept (``stale="keep"``) by this call.
    n_stale_rerun: int = 0
    n_stale_kept: int = 0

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
        "format_version": FORMAT_VERSION,
        "rodfall_version": __version__,
        "algorithm_versions": dict(ALGORITHM_VERSIONS),
        "created": previous.get("created", _now()),
        "spec": spec.to_dict(),
        "runs": [{"run_id": t.run_id, "l": t.point.l, "rho_l2": t.point.rho_l2,
                  "mu": t.point.mu, "realization": t.point.realization, "seed": t.seed}
                 for t in plan],
        "cut": [c._asdict() for c in spec.cut()],
        "failures": {k: v for k, v in failures.items() if k in planned},
        "kept_stale": {k: v for k, v in previous.get("kept_stale", {}).items()
                       if k in planned},
        "sessions": list(previous.get("sessions", [])),
    }


def _failure(task: RunTask, exc: BaseException) -> RunOutcome:
    tb = "".join(traceback.format_exception(exc))
    return RunOutcome(task.run_id, False, math.nan, error=f"{type(exc).__name__}: {exc}",
                      traceback=tb)


def run_campaign(spec: CampaignSpec, out: str | Path, *, workers: int | None = None,
                 scheduler: Any = None, progress: bool = False, redo_failed: bool = True,
                 tasks: Sequence[RunTask] | None = None, summarize: bool = True,
                 on_outcome: Callable[[RunOutcome], None] | None = None,
                 stale: str = "refuse") -> CampaignReport:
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
    """
    if stale not in STALE_CHOICES:
        raise ValueError(f"stale must be one of {STALE_CHOICES}, got {stale!r}")
    start = time.perf_counter()
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    with campaign_lock(out):
        remove_stale_temp(out)
        plan = plan_tasks(spec, out)
        todo_all = list(plan if tasks is None else tasks)
        failed_before = read_failures(out)
        try:
            previous = read_manifest(out)
        except FileNotFoundError:
            previous = {}
        infos = {t.run_id: run_info(t.path) for t in todo_all}
        done = {rid for rid, info in infos.items() if info and info["run_id"] == rid}
        current = (spec.method, algorithm_version(spec.method))
        stale_runs = _stale_runs(todo_all, infos, current)
        kept = dict(previous.get("kept_stale", {}))
        unresolved = [r for rid, r in stale_runs.items() if rid not in kept]
        if unresolved and stale == "refuse":
            raise StaleRunsError(stale_message(out, unresolved, current), unresolved)
        if stale == "rerun":
            done -= set(stale_runs)
            kept = {k: v for k, v in kept.items() if k not in stale_runs}
        elif stale == "keep":
            kept.update({rid: {"method": r["method"], "algorithm_version":
                               r["algorithm_version"], "kept": _now()}
                         for rid, r in stale_runs.items() if rid not in kept})
        todo = [t for t in todo_all if t.run_id not in done
                and (redo_failed or t.run_id not in failed_before)]
        cost = {c: run_seconds(spec, c) for c in spec.conditions()}
        todo.sort(key=lambda t: -cost.get(Condition(*t.point[:3]), 0.0))
        report = CampaignReport(out, len(todo_all), len(todo_all) - len(todo))
        report.n_stale_rerun = len(stale_runs) if stale == "rerun" else 0
        report.n_stale_kept = len(unresolved) if stale == "keep" else 0
        report.spec_changed = bool(previous) and previous.get("spec") != spec.to_dict()
        manifest = _manifest(spec, plan, {**previous, "kept_stale": kept}, out)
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


def _stale_runs(tasks: Sequence[RunTask], infos: dict[str, dict[str, Any] | None],
                current: tuple[str, int]) -> dict[str, dict[str, Any]]:
    """Finished tasks whose file records another ``(method, algorithm_version)``."""
    out = {}
    for t in tasks:
        info = infos.get(t.run_id)
        if info and info["run_id"] == t.run_id and (
                (info["method"], info["algorithm_version"]) != current):
            out[t.run_id] = {**t.point._asdict(), "run_id": t.run_id, "method": info["method"],
                             "algorithm_version": info["algorithm_version"]}
    return out


def stale_message(out: str | Path, runs: Sequence[dict[str, Any]],
                  current: tuple[str, int]) -> str:
    """What :class:`StaleRunsError` says: how many, which versions, which conditions, and
    the two ways on."""
    from .text import describe_runs

    found = sorted({f"{r['method'] or '(no method)'} version {r['algorithm_version']}"
                    for r in runs})
    ids = ", ".join(r["run_id"] for r in list(runs)[:3]) + (", ..." if len(runs) > 3 else "")
    return (f"{out}: {len(runs)} finished run(s) are stale: made with {', '.join(found)}, "
            f"not the installed {current[0]} version {current[1]} (rodfall {__version__}); "
            f"in {describe_runs(runs)} (runs {ids}). Nothing was run. Use --rerun-stale to "
            f"redo them, or --keep-stale to keep them (recorded in the manifest)")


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
