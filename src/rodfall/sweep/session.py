"""The core of a campaign session: what to run, what came back, and what it leaves on disk.

A :class:`Session` owns the plan (the spec's runs, or a selection of them), which runs
are done, stale or failed, the manifest and the report, and knows nothing of processes:
the executors (:mod:`.executors`) run units of runs and hand each run's outcome to
:meth:`Session.record`; :func:`~.execute.run_campaign` joins the two.

Only the driver writes the manifest and the failure files; workers write their own run
files, atomically (see :mod:`.storage`). Whatever is interrupted, the next session finds
the finished files by name, removes stale temporary files and runs the rest: results do
not depend on the backend, the order or the interruptions, because every run's seed and
file name follow from its state point alone.
"""

from __future__ import annotations

import dataclasses
import math
import socket
import time
import traceback
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

from .._version import __version__
from ..methods import ALGORITHM_VERSIONS, algorithm_version
from .campaign import summary_row, write_summary
from .estimate import run_seconds
from .extend import continuations
from .plan import RunTask, plan_tasks
from .select import Selection, select_tasks
from .spec import CampaignSpec
from .storage import (
    FORMAT_VERSION,
    cached_run_infos,
    clear_failure,
    read_failures,
    read_manifest,
    remove_stale_temp,
    run_info,
    write_failure,
    write_manifest,
)
from .text import describe_runs
from .worker import RunOutcome

__all__ = ["MANIFEST_INTERVAL", "STALE_CHOICES", "CampaignInterrupted", "CampaignMismatchError",
           "CampaignReport", "Session", "StaleRunsError", "StopCampaign", "failure_outcome",
           "finished_current", "open_session", "stale_message"]

#: What a session does with stale runs (made with another algorithm version).
STALE_CHOICES = ("refuse", "rerun", "keep")
#: Seconds between manifest refreshes during a session.
MANIFEST_INTERVAL = 30.0


class CampaignMismatchError(ValueError):
    """The campaign directory ``out`` holds the campaign ``held``, not ``wanted`` (a
    mistyped ``--out``, or ``replace_spec`` not given). Nothing was run or written.
    ``remedy`` words the way out; the command line passes its own flag."""

    def __init__(self, out: Path, held: str, wanted: str,
                 remedy: str = "replace_spec=True") -> None:
        super().__init__(f"{out} holds the campaign {held!r}, not {wanted!r}: give another "
                         f"directory, or {remedy} to run {wanted!r} there")
        self.out, self.held, self.wanted = out, held, wanted


class StaleRunsError(RuntimeError):
    """Finished runs of the campaign were made with another algorithm than the installed
    one; ``runs`` lists them (dicts with ``run_id, l, rho_l2, mu, realization, method,
    algorithm_version``). Nothing was run."""

    def __init__(self, message: str, runs: list[dict[str, Any]]) -> None:
        super().__init__(message)
        self.runs = runs


class StopCampaign(Exception):
    """Raised by :meth:`Session.record` to stop every backend (a storage failure)."""


@dataclass
class CampaignReport:
    """What one :func:`~.execute.run_campaign` call did."""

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
    #: Runs to do that continue a finished shorter run (a raised ``T``, :mod:`.extend`).
    n_continued: int = 0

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
    """:func:`~.execute.run_campaign` was interrupted (Ctrl-C); ``report`` says what is
    done, in flight and left. Every finished run is kept; the next call resumes."""

    def __init__(self, report: CampaignReport) -> None:
        super().__init__(f"{report.out}: interrupted: {report.progress_line()}")
        self.report = report


def _now() -> str:
    return time.strftime("%Y-%m-%dT%H:%M:%S%z")


def failure_outcome(task: RunTask, exc: BaseException) -> RunOutcome:
    """The outcome of a task whose unit raised ``exc`` in the executor."""
    tb = "".join(traceback.format_exception(exc))
    return RunOutcome(task.run_id, False, math.nan, error=f"{type(exc).__name__}: {exc}",
                      traceback=tb)


def finished_current(task: RunTask) -> bool:
    """Whether ``task``'s file is finished and made by the installed version of its method."""
    info = run_info(task.path)
    return (info is not None and info["run_id"] == task.run_id
            and (info["method"], info["algorithm_version"])
            == (task.method, algorithm_version(task.method)))


@dataclass
class Session:
    """One session of a campaign directory: its plan, what is to do, and the book of what
    came back (see the module docstring). Made by :func:`open_session`."""

    spec: CampaignSpec
    out: Path
    plan: list[RunTask]
    todo: list[RunTask]
    report: CampaignReport
    manifest: dict[str, Any]
    start: float
    on_outcome: Callable[[RunOutcome], None] | None = None
    select: Selection | None = None
    entry: dict[str, Any] = field(default_factory=dict)  # this session in the manifest
    done_here: set[str] = field(default_factory=set)
    failed_here: set[str] = field(default_factory=set)
    last_write: float = field(default_factory=time.monotonic)

    def __post_init__(self) -> None:
        self.by_id = {t.run_id: t for t in self.todo}
        self.fresh = FreshRows(self.plan, self.todo, self.spec.realizations)

    def begin(self, **about: Any) -> None:
        """Record the session in the manifest (``about``: backend, workers, lanes, ...)."""
        self.entry = {"started": _now(), "host": socket.gethostname(), **about,
                      "n_todo": len(self.todo), "status": "running"}
        if self.select:
            self.entry["select"] = self.select.to_dict()
        self.manifest["sessions"].append(self.entry)
        write_manifest(self.out, self.manifest)

    def record(self, outcome: RunOutcome) -> None:
        """Book one run's outcome: counted, its failure file written or cleared, its
        record kept for the summary; :class:`StopCampaign` when its file could not be
        written for lack of space or permission (every further run would fail too).

        A run is added to ``done_here`` / ``failed_here`` in one step before any I/O:
        a Ctrl-C landing here leaves a finished run there or on disk (counted by
        :meth:`finish`), never neither."""
        report = self.report
        if outcome.ok:
            self.done_here.add(outcome.run_id)
            report.n_done = len(self.done_here)  # this session's; n_skipped the earlier
            clear_failure(self.out, outcome.run_id)
            shorter = self.by_id[outcome.run_id].continue_from
            if shorter:  # continued: its file is the new one's beginning
                Path(shorter).unlink(missing_ok=True)
        else:
            self.failed_here.add(outcome.run_id)
            self._write_failure(self.by_id[outcome.run_id], outcome)
        self.fresh.add(self.by_id[outcome.run_id], outcome)
        if self.on_outcome is not None:
            self.on_outcome(outcome)
        if outcome.storage_errno:
            report.stopped = (
                f"cannot write run files in {self.out / 'runs'} ({outcome.error}); every "
                f"further run would fail too, so the campaign stopped")
            raise StopCampaign
        if time.monotonic() - self.last_write > MANIFEST_INTERVAL:
            self.refresh("running")
            self.last_write = time.monotonic()

    def _write_failure(self, task: RunTask, outcome: RunOutcome) -> None:
        """Count a failed run and write its failure file (kept in the report alone when
        the directory cannot be written)."""
        self.report.n_failed += 1
        self.report.failed.append(outcome.run_id)
        try:
            write_failure(self.out, outcome.run_id, {
                "run_id": outcome.run_id, **task.point._asdict(), "seed": task.seed,
                "error": outcome.error, "traceback": outcome.traceback,
                "host": outcome.host, "pid": outcome.pid, "time": _now()})
        except OSError:
            if not outcome.storage_errno:
                raise

    def refresh(self, status: str) -> None:
        """Rewrite the manifest: failures, this session's counts and ``status``."""
        report = self.report
        report.wall_seconds = time.perf_counter() - self.start
        planned = {r["run_id"] for r in self.manifest["runs"]}
        self.manifest["failures"] = {k: v for k, v in read_failures(self.out).items()
                                     if k in planned}
        self.entry.update(status=status, n_done=report.n_done, n_failed=report.n_failed,
                          wall_seconds=round(report.wall_seconds, 3),
                          finished=_now() if status != "running" else None)
        write_manifest(self.out, self.manifest)

    def finish(self, status: str, in_flight: int, paused: Callable[[], str]) -> str:
        """Close the book: the runs whose file was renamed into place before their
        outcome came (counted done), those in flight, the pause (``paused()``: why no
        more runs were started, asked only when some are left), the stale temporary
        files; the manifest rewritten. Returns the session's final status."""
        report = self.report
        late = [t for t in self.todo if status != "complete" and t.run_id not in self.done_here
                and t.run_id not in self.failed_here and finished_current(t)]
        report.n_done = len(self.done_here) + len(late)
        report.n_in_flight = max(0, in_flight - len(late))
        if status in ("complete", "incomplete"):  # the backend returned
            report.paused = paused() if report.n_left else ""
            status = ("complete" if report.complete else
                      "paused" if report.paused else "incomplete")
            if report.paused:
                self.entry["paused"] = report.paused
        # a worker killed mid-write leaves its temporary file (its pid is dead)
        remove_stale_temp(self.out)
        try:
            self.refresh(status)
        except OSError as exc:  # the runs are safe; the next call rewrites it
            report.manifest_error = f"{type(exc).__name__}: {exc}"
        return status

    def summarize(self) -> None:
        """Rebuild the summary table, from the records that came back where it can."""
        try:
            write_summary(self.out, self.fresh.rows)
        except Exception as exc:  # the runs are safe; `rodfall analyze` can retry
            self.report.summary_error = f"{type(exc).__name__}: {exc}"


def open_session(spec: CampaignSpec, out: Path, *, tasks: Sequence[RunTask] | None = None,
                 select: Selection | None = None, stale: str = "refuse",
                 redo_failed: bool = True, replace_spec: bool = False,
                 start: float | None = None) -> Session:
    """The session of ``spec`` in the campaign directory ``out`` (held locked by the
    caller): the plan, the runs to do (costliest first), the stale runs dealt with as
    ``stale`` says (:class:`StaleRunsError` for ``"refuse"``), the manifest to write.
    ``tasks`` replaces the plan's tasks to execute (tests inject faults so)."""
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
    todo, histories = _continue(spec, out, todo_all, todo, done, previous)
    cost = {c: run_seconds(spec, c) for c in spec.conditions()}
    todo.sort(key=lambda t: -cost.get(t.point.condition, 0.0))
    report = CampaignReport(out, len(todo_all), len(todo_all) - len(todo))
    report.n_stale_rerun = len(stale_runs) if stale == "rerun" else 0
    report.n_stale_kept = len(unresolved) if stale == "keep" else 0
    report.n_continued = sum(1 for t in todo if t.continue_from)
    report.spec_changed = bool(previous) and previous.get("spec") != spec.to_dict()
    history = list(previous.get("spec_history", []))
    if report.spec_changed:
        history.append({"replaced": _now(), "spec": previous.get("spec")})
    manifest = _manifest(spec, plan, {**previous, "kept_stale": kept,
                                      "spec_history": history}, out, histories)
    return Session(spec, out, plan, todo, report, manifest,
                   time.perf_counter() if start is None else start, select=select)


def _continue(spec: CampaignSpec, out: Path, tasks: list[RunTask], todo: list[RunTask],
              done: set[str], previous: dict[str, Any]
              ) -> tuple[list[RunTask], dict[str, list[float]]]:
    """The runs to do, those that continue a finished shorter run marked so
    (:func:`.extend.continuations`; :class:`~.extend.LowerTError` for a lowered ``T``),
    and the ``T`` history of those (the ``T`` of the runs it continues, then its own).
    A shorter run whose continuation is finished (a session stopped between the
    two) has its file removed."""
    found = continuations(spec, out, tasks, previous)
    for rid, c in found.items():
        if rid in done:
            Path(c.path).unlink(missing_ok=True)
    length = {t.run_id: t.T for t in tasks}
    histories = {rid: [*c.history, length[rid]] for rid, c in found.items()}
    todo = [dataclasses.replace(t, continue_from=found[t.run_id].path)
            if t.run_id in found else t for t in todo]
    return todo, histories


def _manifest(spec: CampaignSpec, plan: Sequence[RunTask], previous: dict[str, Any],
              out: Path, histories: dict[str, list[float]] | None = None) -> dict[str, Any]:
    failures = read_failures(out)
    planned = {t.run_id for t in plan}
    # each run's T history: this session's (its continuations), else the manifest's
    before = {r["run_id"]: r["T_history"] for r in previous.get("runs", [])
              if r.get("T_history")}
    histories = {**before, **(histories or {})}
    return {
        "format": "rodfall-campaign",
        "format_version": FORMAT_VERSION,
        "rodfall_version": __version__,
        "algorithm_versions": dict(ALGORITHM_VERSIONS),
        "created": previous.get("created", _now()),
        "spec": spec.to_dict(),
        "runs": [{"run_id": t.run_id, "l": t.point.l, "rho_l2": t.point.rho_l2,
                  "mu": t.point.mu, "realization": t.point.realization, "seed": t.seed,
                  "T": t.T, "T_history": histories.get(t.run_id, [t.T])}
                 for t in plan],
        "cut": [c._asdict() for c in spec.cut()],
        "failures": {k: v for k, v in failures.items() if k in planned},
        "kept_stale": {k: v for k, v in previous.get("kept_stale", {}).items()
                       if k in planned},
        "sessions": list(previous.get("sessions", [])),
        "spec_history": list(previous.get("spec_history", [])),
    }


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
    found = sorted({f"{r['method'] or '(no method)'} version {r['algorithm_version']}"
                    for r in runs})
    ids = ", ".join(r["run_id"] for r in list(runs)[:3]) + (", ..." if len(runs) > 3 else "")
    return (f"{out}: {len(runs)} finished run(s) are stale: made with {', '.join(found)}, "
            f"not the installed {current[0]} version {current[1]} (rodfall {__version__}); "
            f"in {describe_runs(runs)} (runs {ids}). Nothing was run. Use --rerun-stale to "
            f"redo them, or --keep-stale to keep them (recorded in the manifest)")


class FreshRows:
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
                self.rows[c] = summary_row(c, records, self.realizations)
