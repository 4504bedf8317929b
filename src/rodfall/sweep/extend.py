"""Campaigns that extend: a longer ``T`` continues the finished runs instead of redoing them.

A run's seed and state point depend on ``T`` only through its length (the state point's
``T``, ``params.T`` and a lag window derived from ``T``): two runs whose state points
agree but for those are the same run, one longer. When a campaign directory holds
finished runs of an earlier spec of the campaign (the manifest's ``spec`` and
``spec_history``) that are shorter versions of runs now planned, :func:`continuations`
pairs them, and the worker continues each from its end (:func:`rodfall.resume`) to the
new ``T``: the run file equals, dataset for dataset, that of one run to the new ``T``
from scratch. The run's record reads every sample of ``theta`` (``C``) and some of
``y``: a run is continued where its file keeps them, every sample kept (``store_dt ==
sample_dt``) or an extendable campaign's ``fine`` group (:func:`fine_samples`);
otherwise it runs afresh.
The shorter file is removed once its continuation is written. A shorter ``T`` than the
finished runs' is refused (:class:`LowerTError`).
"""

from __future__ import annotations

import json
import math
from collections.abc import Sequence
from dataclasses import dataclass, replace
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..analysis import coarse_indices
from ..methods import algorithm_version
from ..params import Params
from ..resume import load_run
from ..trajectory import Trajectory
from ._checks import SpecError
from .plan import RunTask, canonical_json, plan_tasks
from .spec import CampaignSpec
from .storage import read_manifest, run_info

__all__ = ["Continuation", "LowerTError", "continuation_estimate", "continuations",
           "fine_samples", "length_free_key", "shorter_run", "with_T"]


class LowerTError(ValueError):
    """The campaign's finished runs are longer than its spec's ``T`` now: refused."""


@dataclass(frozen=True)
class Continuation:
    """A finished shorter run of a planned one: its file and ``T``, and the ``T`` of the
    runs it was itself continued from (the manifest's history)."""

    run_id: str
    path: str
    T: float
    history: tuple[float, ...] = ()


def length_free_key(state_point: str) -> str:
    """A run's state point without what its length sets (``T``, ``params.T`` and
    ``max_lag``): equal for the runs that are one run cut at different ``T``."""
    sp = json.loads(state_point)
    for key in ("T", "max_lag"):
        sp.pop(key, None)
    sp["params"] = {k: v for k, v in sp["params"].items() if k != "T"}
    return canonical_json(sp)


def _continuable(path: str, task: RunTask) -> bool:
    """Whether the finished file at ``path`` can be continued to the end of ``task``:
    made by the installed algorithm of its method, every sample kept (the record reads
    them all), with a checkpoint (run file format 3), not left the contact's domain."""
    info = run_info(path)
    if info is None or (info["method"], info["algorithm_version"]) != (
            task.method, algorithm_version(task.method)):
        return False
    try:
        with h5py.File(path, "r") as f:
            every = math.isclose(task.store_dt, task.sample_dt, rel_tol=1e-12)
            return ((every or "fine" in f) and "checkpoint" in f
                    and str(f.attrs.get("outcome", "")) != "left_domain"
                    and ("kernel" in f["checkpoint"] or bool(f.attrs["trapped"])))
    except (OSError, KeyError):
        return False


def _earlier_specs(previous: dict[str, Any], spec: CampaignSpec) -> list[CampaignSpec]:
    """The campaign's earlier specs in ``out`` (newest first), those that still parse."""
    found = [previous.get("spec")] + [h.get("spec") for h in
                                      reversed(previous.get("spec_history", []))]
    out, seen = [], {canonical_json(spec.to_dict())}
    for data in found:
        if not data or canonical_json(data) in seen:
            continue
        seen.add(canonical_json(data))
        try:
            out.append(CampaignSpec.from_dict(data))
        except Exception:  # a spec this rodfall no longer reads: nothing to continue
            continue
    return out


def continuations(spec: CampaignSpec, out: Path, tasks: Sequence[RunTask],
                  previous: dict[str, Any]) -> dict[str, Continuation]:
    """The planned runs of ``tasks`` that continue a finished shorter run of an earlier
    spec of the campaign in ``out`` (whose file is still there), by run id.

    Raises
    ------
    LowerTError
        Some planned run is shorter than a finished run of an earlier spec (its ``T``
        was lowered): a finished run is not cut short.
    """
    wanted = {length_free_key(t.state_point): t for t in tasks}
    history = {r["run_id"]: tuple(r.get("T_history", ())) for r in previous.get("runs", [])}
    found: dict[str, Continuation] = {}
    longer: list[tuple[RunTask, RunTask]] = []
    for earlier in _earlier_specs(previous, spec):
        for old in plan_tasks(earlier, out):
            task = wanted.get(length_free_key(old.state_point))
            if (task is None or task.run_id in found or old.T == task.T
                    or run_info(old.path) is None):  # (a file opened only where T differs)
                continue
            if old.T > task.T:
                longer.append((old, task))
            elif old.T < task.T and _continuable(old.path, task):
                found[task.run_id] = Continuation(old.run_id, old.path, old.T,
                                                  history.get(old.run_id) or (old.T,))
    if longer:
        old, task = longer[0]
        raise LowerTError(
            f"{out}: {len(longer)} finished run(s) ran to T = {old.T:g}, longer than the "
            f"spec's T = {task.T:g} (e.g. l = {task.point.l:g}, rho_l2 = "
            f"{task.point.rho_l2:g}): lowering T is refused, a finished run is not cut "
            f"short (its record reads the whole run); give another --out, or cut the "
            f"stored samples of the runs yourself")
    return found


def with_T(spec: CampaignSpec, T: float) -> CampaignSpec:
    """``spec`` with its run length ``T`` replaced (``sweep run SPEC --T``): the same
    runs, each of length ``T``; SpecError where ``T`` is an axis or a points' key."""
    if "T" in spec.axes or (spec.points and any("T" in p for p in spec.points)):
        raise SpecError("T is an axis of this campaign: change its values in the file")
    return CampaignSpec.from_dict({**spec.to_dict(), "T": float(T)})


def continuation_estimate(spec: CampaignSpec, out: Path, tasks: Sequence[RunTask]
                          ) -> tuple[int, float, float] | None:
    """What continuing ``out``'s finished shorter runs of ``tasks`` costs: ``(runs,
    CPU seconds continuing them, CPU seconds running them afresh)`` by the cost model
    (:func:`~.estimate.run_seconds` at the new ``T`` less that at the old), or None when
    ``out`` holds none. :class:`LowerTError` where ``T`` was lowered."""
    from .estimate import run_seconds

    try:
        previous = read_manifest(out)
    except (FileNotFoundError, ValueError):
        return None
    found = continuations(spec, out, tasks, previous)
    if not found:
        return None
    fresh = again = 0.0
    for t in tasks:
        c = found.get(t.run_id)
        if c is None:
            continue
        longer = run_seconds(spec, t.point.condition)
        shorter = run_seconds(with_T(spec, c.T), t.point.condition)
        fresh += longer
        again += max(0.0, longer - shorter)
    return len(found), again, fresh


def fine_samples(traj: Trajectory, coarse_dt: float) -> dict[str, np.ndarray]:
    """What an extendable campaign's run file keeps besides its stored samples, so that
    continuing it gives the record of the one longer run (group ``fine``): ``theta`` at
    every sample (for ``C``), and ``y`` at the record's coarse grid, the first and the
    last sample (``y_index``, ``y``)."""
    n = len(traj)
    index = np.union1d(coarse_indices(n, traj.sample_dt, coarse_dt), [0, n - 1])
    return {"theta": traj.theta, "y_index": index.astype(np.int64), "y": traj.y[index]}


def shorter_run(task: RunTask) -> Trajectory:
    """The finished shorter run that ``task`` continues, at the run's own ``sample_dt``
    (:func:`rodfall.resume.load_run`), with the longer run's parameters. Where its file
    keeps every ``k``-th sample, the others are NaN but ``theta`` and the ``y`` the
    record reads (``fine``): all that the continued run's record and stored samples read
    of them."""
    return replace(load_run(task.continue_from), params=Params.from_dict(task.params))
