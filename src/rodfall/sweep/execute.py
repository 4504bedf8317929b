"""Run a campaign: serially, on a local process pool, or on a Dask distributed cluster.

Only the driver writes the manifest and the failure files; workers write their own run
files, atomically (see :mod:`.storage`). Whatever is interrupted, the next call of
:func:`run_campaign` finds the finished files by name, removes stale temporary files,
and runs the rest: results do not depend on the backend, the order or the interruptions,
because every run's seed and file name follow from its state point alone.
"""

from __future__ import annotations

import dataclasses
import math
import multiprocessing
import numbers
import os
import signal
import socket
import threading
import time
import traceback
from collections.abc import Callable, Iterable, Iterator, Sequence
from concurrent.futures import FIRST_COMPLETED, Future, ProcessPoolExecutor, wait
from concurrent.futures.process import BrokenProcessPool
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from tqdm import tqdm

from .._version import __version__
from ..batch import LANES, batchable
from ..methods import ALGORITHM_VERSIONS, algorithm_version
from ..params import Params
from .estimate import run_seconds
from .plan import RunTask, plan_tasks
from .select import Selection, select_points, select_tasks
from .spec import CampaignSpec
from .storage import (
    FORMAT_VERSION,
    cached_run_infos,
    campaign_lock,
    clear_failure,
    read_failures,
    read_manifest,
    remove_stale_temp,
    run_info,
    write_failure,
    write_manifest,
)
from .worker import RunOutcome, execute_batch, execute_task, init_pool_worker

__all__ = ["STALE_CHOICES", "CampaignInterrupted", "CampaignReport", "StaleRunsError",
           "default_workers", "run_campaign"]

#: What :func:`run_campaign` does with stale runs (made with another algorithm version).
STALE_CHOICES = ("refuse", "rerun", "keep")


class CampaignMismatchError(ValueError):
    """The campaign directory ``out`` holds the campaign ``held``, not ``wanted`` (a
    mistyped ``--out``, or ``replace_spec`` not given). Nothing was run or written.
    ``remedy`` words the way out; the command line passes its own flag."""

    def __init__(self, out: Path, held: str, wanted: str,
                 remedy: str = "replace_spec=True") -> None:
        super().__init__(f"{out} holds the campaign {held!r}, not {wanted!r}: give another "
                         f"directory, or {remedy} to run {wanted!r} there")
        self.out, self.held, self.wanted = out, held, wanted


class SchedulerError(RuntimeError):
    """The Dask scheduler given could not be reached; no run was started."""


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

    #: Why the campaign stopped before its end (a run file could not be written: disk
    #: full, read-only; see :data:`~.storage.STORAGE_ERRNOS`); empty otherwise.
    stopped: str = ""
    #: Runs that were executing when the campaign stopped or was interrupted (discarded;
    #: the next call redoes them).
    n_in_flight: int = 0
    #: Why the campaign stopped starting runs before its end (``time_limit`` reached or
    #: ``stop_starting`` set); the runs in flight then finished. Empty otherwise.
    paused: str = ""
    #: Why the manifest could not be updated at the end (empty when it was).
    manifest_error: str = ""

    @property
    def complete(self) -> bool:
        return self.n_skipped + self.n_done == self.n_planned

    @property
    def n_left(self) -> int:
        """Runs neither finished nor failed, the ones in flight included."""
        return self.n_planned - self.n_skipped - self.n_done - self.n_failed

    def progress_line(self) -> str:
        """Done, failed, in flight and left, in one line."""
        return (f"{self.n_skipped + self.n_done} of {self.n_planned} runs done "
                f"({self.n_done} in this session), {self.n_failed} failed, "
                f"{self.n_in_flight} in flight (discarded), "
                f"{self.n_left - self.n_in_flight} not started")


class CampaignInterrupted(KeyboardInterrupt):
    """:func:`run_campaign` was interrupted (Ctrl-C); ``report`` says what is done, in
    flight and left. Every finished run is kept; the next call resumes."""

    def __init__(self, report: CampaignReport) -> None:
        super().__init__(f"{report.out}: interrupted: {report.progress_line()}")
        self.report = report


class _StopCampaign(Exception):
    """Raised by the outcome handler to stop every backend (storage failure)."""


class _Flight:
    """How many runs were executing when a backend was stopped (set by the backend)."""

    n = 0


class _Gate:
    """Whether a backend may start another run: not once ``time_limit`` seconds have
    passed since ``start`` (``time.perf_counter``), nor once ``stop`` is set; ``reason``
    says which closed it (and stays)."""

    def __init__(self, start: float, time_limit: float | None,
                 stop: threading.Event | None) -> None:
        self.start, self.time_limit, self.stop = start, time_limit, stop
        self.reason = ""

    def open(self) -> bool:
        if self.reason:
            return False
        if self.stop is not None and self.stop.is_set():
            self.reason = "asked to start no more runs"
        elif (self.time_limit is not None
              and time.perf_counter() - self.start >= self.time_limit):
            self.reason = f"time limit of {format_duration(self.time_limit)} reached"
        return not self.reason


def format_duration(seconds: float) -> str:
    """``5400`` -> ``"1h30m"``, ``90`` -> ``"1m30s"``, ``42.5`` -> ``"42.5s"``."""
    if seconds < 60:
        return f"{seconds:g}s"
    h, rest = divmod(round(seconds), 3600)
    m, s = divmod(rest, 60)
    return "".join(f"{v}{u}" for v, u in ((h, "h"), (m, "m"), (s, "s")) if v) or "0s"


def parse_duration(text: str) -> float:
    """Seconds of a duration: ``"5400"``, ``"90s"``, ``"45m"``, ``"2h30m"``, ``"1.5h"``.

    Raises ValueError for anything else, and for a duration that is not positive.
    """
    import re

    t = text.strip().lower()
    number = r"([0-9]+(?:\.[0-9]*)?)"
    parts = re.fullmatch(rf"(?:{number}h)?(?:{number}m)?(?:{number}s?)?", t)
    # a bare number is seconds only alone: "1h30" would read as 1 h 30 s
    bare = t[-1:].isdigit() and ("h" in t or "m" in t)
    if not t or parts is None or not any(parts.groups()) or bare:
        raise ValueError(f"{text!r} is not a duration (e.g. 5400, 90s, 45m, 2h30m)")
    h, m, sec = (float(g) if g else 0.0 for g in parts.groups())
    seconds = 3600 * h + 60 * m + sec
    if seconds <= 0:
        raise ValueError(f"{text!r}: a duration must be positive")
    return seconds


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
        "spec_history": list(previous.get("spec_history", [])),
    }


def _failure(task: RunTask, exc: BaseException) -> RunOutcome:
    tb = "".join(traceback.format_exception(exc))
    return RunOutcome(task.run_id, False, math.nan, error=f"{type(exc).__name__}: {exc}",
                      traceback=tb)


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
        True (default): execute the runs in batches through :func:`rodfall.simulate_many`, whose lanes
        take the contact steps of up to ``LANES`` runs at once: the same run files, in
        about half the CPU time where contacts dominate (when every run to do uses the
        exact or velocity-Verlet method without friction; otherwise ignored). A batch is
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
    if stale not in STALE_CHOICES:
        raise ValueError(f"stale must be one of {STALE_CHOICES}, got {stale!r}")
    if workers is not None and (isinstance(workers, bool)
                                or not isinstance(workers, numbers.Integral) or workers < 1):
        raise ValueError(f"workers must be a positive integer or None, got {workers!r}")
    if time_limit is not None and not time_limit > 0:
        raise ValueError(f"time_limit must be a positive number of seconds, got {time_limit!r}")
    if select and tasks is None:
        select_points(spec, select)  # a bad selection is refused before anything is made
    start = time.perf_counter()
    gate = _Gate(start, time_limit, stop_starting)
    out = Path(out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    (out / "runs").mkdir(exist_ok=True)
    with campaign_lock(out):
        remove_stale_temp(out)
        plan = plan_tasks(spec, out)
        todo_all = list(plan if tasks is None else tasks)
        if select:
            todo_all = select_tasks(spec, select, todo_all)
        failed_before = read_failures(out)
        try:
            previous = read_manifest(out)
        except FileNotFoundError:
            previous = {}
        held = previous.get("spec", {}).get("name")
        if held and held != spec.name and not replace_spec:  # "": an unnamed campaign
            raise CampaignMismatchError(out, held, spec.name)
        found = cached_run_infos(out, [t.run_id for t in todo_all])
        infos = {t.run_id: found.get(t.run_id) for t in todo_all}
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
        todo.sort(key=lambda t: -cost.get(t.point.condition, 0.0))
        report = CampaignReport(out, len(todo_all), len(todo_all) - len(todo))
        report.n_stale_rerun = len(stale_runs) if stale == "rerun" else 0
        report.n_stale_kept = len(unresolved) if stale == "keep" else 0
        report.spec_changed = bool(previous) and previous.get("spec") != spec.to_dict()
        history = list(previous.get("spec_history", []))
        if report.spec_changed:
            history.append({"replaced": _now(), "spec": previous.get("spec")})
        manifest = _manifest(spec, plan, {**previous, "kept_stale": kept,
                                          "spec_history": history}, out)
        n_workers = min(workers or default_workers(), max(1, len(todo)))
        backend = "dask" if scheduler is not None else ("serial" if n_workers <= 1 else "pool")
        batching = None
        if lanes and todo and all(_batchable(t) for t in todo):
            batching = _lanes_for(todo, n_workers if backend == "pool" else 1, out,
                                  time_limit, start)
        session: dict[str, Any] = {
            "started": _now(), "host": socket.gethostname(), "backend": backend,
            "workers": None if backend == "dask" else n_workers, "n_todo": len(todo),
            "status": "running", "time_limit": time_limit, "lanes": batching is not None}
        if select:
            session["select"] = select.to_dict()
        manifest["sessions"].append(session)
        write_manifest(out, manifest)

        bar = tqdm(total=len(todo), unit="run", disable=not progress, dynamic_ncols=True)
        last_write = time.monotonic()
        # the runs whose outcome came, each added in one step before any I/O: a Ctrl-C
        # landing in `handle` leaves a finished run either in `done_here` or on disk
        # (counted after the loop), never neither
        done_here: set[str] = set()
        failed_here: set[str] = set()

        def handle(outcome: RunOutcome) -> None:
            nonlocal last_write
            if outcome.ok:
                done_here.add(outcome.run_id)
                report.n_done = len(done_here)  # this session's; n_skipped the earlier
                clear_failure(out, outcome.run_id)
            else:
                failed_here.add(outcome.run_id)
                _record_failure(out, by_id[outcome.run_id], outcome, report)
            fresh.add(by_id[outcome.run_id], outcome)
            bar.update(1)
            bar.set_postfix(done=report.n_done, failed=report.n_failed, refresh=False)
            if on_outcome is not None:
                on_outcome(outcome)
            if outcome.storage_errno:
                report.stopped = (
                    f"cannot write run files in {out / 'runs'} ({outcome.error}); every "
                    f"further run would fail too, so the campaign stopped")
                raise _StopCampaign
            if time.monotonic() - last_write > MANIFEST_INTERVAL:
                report.wall_seconds = time.perf_counter() - start
                _refresh(out, manifest, session, report, "running")
                last_write = time.monotonic()

        by_id = {t.run_id: t for t in todo}
        fresh = _FreshRows(plan, todo, spec.realizations)
        status = "interrupted"
        flight = _Flight()
        interrupted: KeyboardInterrupt | None = None
        try:
            if backend == "dask":
                _run_dask(todo, scheduler, handle, flight, gate, batching)
            elif backend == "serial" and batching is not None:
                for unit in batching.units(todo):
                    if not gate.open():
                        break
                    flight.n = _in_hand([unit])
                    outcomes = execute_batch(unit, batching.deadline, batching.stop_file,
                                             stop=lambda: not gate.open())
                    flight.n = 0
                    for outcome in outcomes:
                        handle(outcome)
                gate.open()  # a batch the time limit cut short: the gate says so
            elif backend == "serial":
                for task in todo:
                    if not gate.open():
                        break
                    flight.n = 1
                    outcome = execute_task(task)
                    flight.n = 0
                    handle(outcome)
            else:
                _run_pool(todo, n_workers, handle, flight, gate, batching)
            status = "complete" if report.complete else "incomplete"
        except _StopCampaign:
            status = "stopped"
        except SchedulerError:  # nothing ran: the session says why, not "interrupted"
            status = "scheduler unreachable"
            raise
        except KeyboardInterrupt as exc:
            interrupted = exc
        finally:
            with _no_sigint():  # a second Ctrl-C does not cut the clean-up short
                bar.close()
                # runs whose file was renamed into place before their outcome arrived
                # (not a stale file awaiting its rerun, nor a run whose outcome failed)
                late = [t for t in todo if status != "complete" and t.run_id not in done_here
                        and t.run_id not in failed_here and _finished_current(t)]
                report.n_done = len(done_here) + len(late)
                report.n_in_flight = max(0, flight.n - len(late))
                if status in ("complete", "incomplete"):  # the backend returned
                    report.paused = gate.reason if report.n_left else ""
                    status = ("complete" if report.complete else
                              "paused" if report.paused else "incomplete")
                    if report.paused:
                        session["paused"] = report.paused
                # a worker killed mid-write leaves its temporary file (its pid is dead)
                remove_stale_temp(out)
                if batching is not None:
                    if status in ("complete", "paused", "incomplete"):
                        Path(batching.stop_file).unlink(missing_ok=True)
                    else:  # interrupted or stopped: a batch still running stops starting
                        batching.close()
                report.wall_seconds = time.perf_counter() - start
                try:
                    _refresh(out, manifest, session, report, status)
                except OSError as exc:  # the runs are safe; the next call rewrites it
                    report.manifest_error = f"{type(exc).__name__}: {exc}"
        if interrupted is not None:
            raise CampaignInterrupted(report) from interrupted
        if summarize and not report.stopped:
            from .campaign import write_summary

            try:
                write_summary(out, fresh.rows)
            except Exception as exc:  # the runs are safe; `rodfall analyze` can retry
                report.summary_error = f"{type(exc).__name__}: {exc}"
        return report


#: The file (one per session: ``STOP_FILE-<host>-<pid>-<ns>``) a lanes session touches to
#: tell its workers to start no more runs; left behind by an interrupted session, so
#: that a Dask batch still running (cancel cannot stop it) stops starting runs too.
STOP_FILE = ".stop-starting"
#: Runs per batch of a lanes session, at most: 4 fills of the lanes, so that a batch
#: spends little of its time with lanes running dry at its end.
BATCH_RUNS = 4 * LANES


def _in_hand(units: Iterable[Sequence[RunTask]]) -> int:
    """Runs in flight in running units, counted as the report counts them: the late
    files found afterwards are subtracted, so the units' finished files are added here
    (up to ``LANES`` runs are in hand per batch)."""
    n = 0
    for unit in units:
        finished = sum(_finished_current(t) for t in unit) if len(unit) > 1 else 0
        n += min(LANES, len(unit) - finished) + finished
    return n


def _batchable(task: RunTask) -> bool:
    try:
        params = Params.from_dict(task.params)
    except Exception:  # a task that cannot run: its failure is recorded one by one
        return False
    return batchable(params, task.method)  # type: ignore[arg-type]


def _batch_size(n_runs: int, workers: int) -> int:
    """Runs per batch: a multiple of ``workers`` batches, of at most ``BATCH_RUNS``."""
    per_worker = max(1, -(-n_runs // workers))
    return -(-per_worker // -(-per_worker // BATCH_RUNS))


def _lanes_for(todo: Sequence[RunTask], workers: int, out: Path, time_limit: float | None,
               start: float) -> _Lanes:
    """Batches for ``workers``: a multiple of them, of at most ``BATCH_RUNS`` runs (fewer
    than ``MIN_BUSY`` runs per batch do not use the lanes: ``--lanes`` pays from a few
    dozen runs per worker)."""
    size = _batch_size(len(todo), workers)
    deadline = (None if time_limit is None
                else time.time() + time_limit - (time.perf_counter() - start))
    for old in out.glob(f"{STOP_FILE}*"):  # a day old: no batch of theirs still runs
        if time.time() - old.stat().st_mtime > 86400:
            old.unlink(missing_ok=True)
    stop_file = out / f"{STOP_FILE}-{socket.gethostname()}-{os.getpid()}-{time.time_ns()}"
    return _Lanes(size, deadline, str(stop_file), groups=workers)


def _finished_current(task: RunTask) -> bool:
    """Whether ``task``'s file is finished and made by the installed version of its method."""
    info = run_info(task.path)
    return (info is not None and info["run_id"] == task.run_id
            and (info["method"], info["algorithm_version"])
            == (task.method, algorithm_version(task.method)))


def _stale_runs(tasks: Sequence[RunTask], infos: dict[str, dict[str, Any] | None],
                current: tuple[str, int]) -> dict[str, dict[str, Any]]:
    """Finished tasks whose file records another ``(method, algorithm_version)`` than the
    task's (``current`` when the campaign has one method; ``method`` may be an axis)."""
    out = {}
    for t in tasks:
        info = infos.get(t.run_id)
        want = current if t.method == current[0] else (t.method, algorithm_version(t.method))
        if info and info["run_id"] == t.run_id and (
                (info["method"], info["algorithm_version"]) != want):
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


class _FreshRows:
    """Summary rows of the conditions all of whose runs ran in this session, made from
    the records the workers send back as each condition's last run returns (so the
    summary at the end rereads only earlier runs' files, ~3 ms each; the records are
    dropped once their row is made: memory is the conditions in flight)."""

    def __init__(self, plan: Sequence[RunTask], todo: Sequence[RunTask],
                 realizations: int) -> None:
        todo_ids = {t.run_id for t in todo}
        planned: dict[Any, set[str]] = {}
        for t in plan:
            planned.setdefault(t.point.condition, set()).add(t.run_id)
        self.waiting = {c: ids for c, ids in planned.items() if ids <= todo_ids}
        self.records: dict[Any, list[dict[str, Any]]] = {c: [] for c in self.waiting}
        self.realizations = realizations
        self.rows: dict[Any, dict[str, Any]] = {}

    def add(self, task: RunTask, outcome: RunOutcome) -> None:
        c = task.point.condition
        if c not in self.waiting:
            return
        self.waiting[c].discard(task.run_id)
        if outcome.ok and outcome.record is not None:
            self.records[c].append(dict(outcome.record, realization=task.point.realization,
                                        mu=task.point.mu))
        if not self.waiting[c]:
            records = sorted(self.records.pop(c), key=lambda r: r["realization"])
            del self.waiting[c]
            if records:  # a condition whose runs all failed has no row
                from .campaign import summary_row

                self.rows[c] = summary_row(c, records, self.realizations)


def _record_failure(out: Path, task: RunTask, outcome: RunOutcome,
                    report: CampaignReport) -> None:
    """Count a failed run and write its failure file (kept in the report alone when the
    directory cannot be written)."""
    report.n_failed += 1
    report.failed.append(outcome.run_id)
    try:
        write_failure(out, outcome.run_id, {
            "run_id": outcome.run_id, **task.point._asdict(), "seed": task.seed,
            "error": outcome.error, "traceback": outcome.traceback, "host": outcome.host,
            "pid": outcome.pid, "time": _now()})
    except OSError:
        if not outcome.storage_errno:
            raise


class _usr1_blocked:
    """Block SIGUSR1 inside the block (POSIX; elsewhere a no-op): processes started inside
    it (pool workers, multiprocessing's resource tracker) inherit the blocked signal, so
    that a SIGUSR1 sent to the whole process group (a batch system's warning signal)
    neither kills a worker before its initializer ignores it nor the tracker; the
    driver's own arrives as soon as the block ends."""

    def __enter__(self) -> None:
        self.previous = None
        usr1 = getattr(signal, "SIGUSR1", None)
        if usr1 is not None and hasattr(signal, "pthread_sigmask"):
            self.previous = signal.pthread_sigmask(signal.SIG_BLOCK, {usr1})

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.pthread_sigmask(signal.SIG_SETMASK, self.previous)


class _no_sigint:
    """Ignore SIGINT inside the block (main thread only; elsewhere a no-op). Processes
    started inside it inherit the ignored SIGINT, so that Ctrl-C reaches the driver
    alone, which stops its workers itself."""

    def __enter__(self) -> None:
        self.previous = None
        if threading.current_thread() is threading.main_thread():
            self.previous = signal.signal(signal.SIGINT, signal.SIG_IGN)

    def __exit__(self, *exc: object) -> None:
        if self.previous is not None:
            signal.signal(signal.SIGINT, self.previous)


def _refresh(out: Path, manifest: dict[str, Any], session: dict[str, Any],
             report: CampaignReport, status: str) -> None:
    planned = {r["run_id"] for r in manifest["runs"]}
    manifest["failures"] = {k: v for k, v in read_failures(out).items() if k in planned}
    session.update(status=status, n_done=report.n_done, n_failed=report.n_failed,
                   wall_seconds=round(report.wall_seconds, 3),
                   finished=_now() if status != "running" else None)
    write_manifest(out, manifest)


@dataclass(frozen=True)
class _Lanes:
    """How a lanes session batches its runs (see :func:`run_campaign`'s ``lanes``)."""

    size: int
    deadline: float | None
    stop_file: str
    groups: int = 1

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

    def close(self) -> None:
        """Tell the workers to start no more runs (the gate closed)."""
        Path(self.stop_file).touch()


def _submit(pool: ProcessPoolExecutor, unit: list[RunTask],
            lanes: _Lanes | None) -> Future[Any]:
    if lanes is None:
        return pool.submit(execute_task, unit[0])
    return pool.submit(execute_batch, unit, lanes.deadline, lanes.stop_file)


def _feed(pool: ProcessPoolExecutor, queue: Iterator[list[RunTask]],
          running: dict[Future[Any], list[RunTask]], workers: int, gate: _Gate,
          lanes: _Lanes | None = None) -> bool:
    """Submit units (a run, or a batch of runs in lanes) from ``queue`` until ``workers``
    are in flight, the queue is empty or ``gate`` closes; returns True if the pool turned
    out broken (a worker died since the last wait): the unit it refused stays pending
    for the rebuilt pool."""
    while len(running) < workers and gate.open():
        unit = next(queue, None)
        if unit is None:
            return False
        with _no_sigint(), _usr1_blocked():  # the workers start during a submission
            try:
                running[_submit(pool, unit, lanes)] = unit
            except BrokenProcessPool:
                return True
    return False


def _run_pool(todo: Sequence[RunTask], workers: int, handle: Callable[[RunOutcome], None],
              flight: _Flight, gate: _Gate, lanes: _Lanes | None = None) -> None:
    """Local process pool (spawn), fed one unit (a run, or with ``lanes`` a batch of
    runs) per free worker while ``gate`` is open (so that a closed gate starts nothing
    more); a pool broken by a dying worker is rebuilt, and reruns what has no file."""
    pending = {t.run_id: t for t in todo}
    context = multiprocessing.get_context("spawn")
    for _attempt in range(MAX_POOL_RESTARTS + 1):
        with _usr1_blocked():  # its queues' locks start the resource tracker
            pool = ProcessPoolExecutor(max_workers=workers, mp_context=context,
                                       initializer=init_pool_worker, initargs=(os.getpid(),))
        clean = broken = False
        running: dict[Future[Any], list[RunTask]] = {}
        if lanes is not None:  # a broken batch's finished runs: counted from their files
            for task in [t for t in pending.values() if _finished_current(t)]:
                del pending[task.run_id]
        left = list(pending.values())
        queue = iter(lanes.units(left) if lanes is not None else [[t] for t in left])
        try:
            broken = _feed(pool, queue, running, workers, gate, lanes)
            while running:
                finished, _ = wait(running, timeout=None if lanes is None else 1.0,
                                   return_when=FIRST_COMPLETED)
                if lanes is not None and not gate.open():
                    lanes.close()
                for fut in finished:
                    unit = running.pop(fut)
                    exc = fut.exception()
                    if isinstance(exc, BrokenProcessPool):
                        broken = True
                        continue
                    if exc is not None:
                        outcomes = [_failure(task, exc) for task in unit]
                    else:
                        result = fut.result()
                        outcomes = result if isinstance(result, list) else [result]
                    for outcome in outcomes:
                        del pending[outcome.run_id]
                        handle(outcome)
                if not broken:
                    broken = _feed(pool, queue, running, workers, gate, lanes)
            clean = True
        finally:
            if not clean:  # interrupted: do not wait for the runs in flight
                in_flight = [u for f, u in running.items() if f.running()]
                flight.n = (min(workers, len(in_flight)) if lanes is None
                            else _in_hand(in_flight))
                processes = list(getattr(pool, "_processes", {}).values())
                for process in processes:
                    process.terminate()
                for process in processes:  # dead before their temporary files go
                    process.join(timeout=5)
            pool.shutdown(wait=clean, cancel_futures=True)
        if not broken:
            return
    for task in list(pending.values()):
        handle(RunOutcome(task.run_id, False, math.nan,
                          error=f"BrokenProcessPool: a worker process died "
                                f"{MAX_POOL_RESTARTS + 1} times; run not attempted again"))


def _run_dask(todo: Sequence[RunTask], scheduler: Any, handle: Callable[[RunOutcome], None],
              flight: _Flight, gate: _Gate, lanes: _Lanes | None = None) -> None:
    """Dask distributed: tasks keyed by run id; a task whose worker died is rescheduled
    by the scheduler (up to ``distributed.scheduler.allowed-failures`` times). Once
    ``gate`` closes (seen at the next run's end), the runs no worker is processing yet
    are cancelled and the others finish. With ``lanes``, a task is a batch of runs; its
    workers see the time limit themselves, a closed gate at the next batch's end."""
    from distributed import Client
    from distributed import as_completed as dask_completed

    if not todo or not gate.open():
        return  # nothing to run needs no scheduler
    own = not isinstance(scheduler, Client)
    try:
        if own and Path(str(scheduler)).is_file():
            client = Client(scheduler_file=str(scheduler))
        else:
            client = Client(scheduler) if own else scheduler
    except OSError as exc:  # distributed raises OSError (TimeoutError) when unreachable
        raise SchedulerError(f"cannot reach the Dask scheduler {scheduler}: {exc}") from None
    futures: list[Any] = []
    try:
        if lanes is not None:  # a batch per worker thread at least
            threads = max(1, sum(client.nthreads().values()))
            lanes = dataclasses.replace(lanes, size=_batch_size(len(todo), threads),
                                        groups=threads)
        if lanes is None:
            units = [[t] for t in todo]
            futures = client.map(execute_task, list(todo),
                                 key=[f"rodfall-run-{t.run_id}" for t in todo], pure=False)
        else:
            units = lanes.units(todo)
            futures = client.map(execute_batch, units,
                                 key=[f"rodfall-batch-{u[0].run_id}" for u in units],
                                 pure=False, deadline=lanes.deadline,
                                 stop_file=lanes.stop_file)
        by_key = {f.key: u for f, u in zip(futures, units, strict=True)}
        closed = False
        cancelled: set[Any] = set()  # keys cancelled by the closed gate (others fail)
        for fut in dask_completed(futures):
            if fut.key in cancelled and fut.cancelled():
                continue
            try:
                result = fut.result()
                outcomes = result if isinstance(result, list) else [result]
            except Exception as exc:
                outcomes = [_failure(task, exc) for task in by_key[fut.key]]
            fut.release()
            for outcome in outcomes:
                handle(outcome)
            if not closed and not gate.open():
                closed = True
                if lanes is not None:
                    lanes.close()
                processing = {k for keys in client.processing().values() for k in keys}
                queued = [f for f in futures if not f.done() and f.key not in processing]
                cancelled.update(f.key for f in queued)
                client.cancel(queued)
        futures = []
    finally:
        if futures:
            try:
                threads = sum(client.nthreads().values())
                if lanes is None:
                    flight.n = min(threads, sum(not f.done() for f in futures))
                else:
                    units_left = [by_key[f.key] for f in futures if not f.done()]
                    flight.n = _in_hand(units_left[:threads])
            except Exception:  # the scheduler is gone: nothing to count
                pass
            client.cancel(futures)
        if own:
            client.close()
