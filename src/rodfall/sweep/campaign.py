"""Reading a campaign directory: runs, records, trajectories, the summary table."""

from __future__ import annotations

import copy
import math
import os
from collections.abc import Callable
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

from .._version import __version__
from ..analysis import SUMMARY_KEYS, summarize_condition
from ..methods import ALGORITHM_VERSIONS
from ..trajectory import Trajectory
from .condition import CORE_AXES, Condition, as_condition, run_condition, same_value
from .plan import spec_hash
from .select import Selection, known_keys, spec_keys
from .spec import CampaignSpec
from .storage import (
    SUMMARY_CSV,
    SUMMARY_PARQUET,
    cached_run_infos,
    finished_ids,
    read_failures,
    read_manifest,
    read_record,
    run_path,
    temp_files,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SUMMARY_COLUMNS", "Campaign", "run_condition", "select_runs", "select_view",
           "summary_columns", "write_summary"]

#: Columns of ``summary.csv`` of a campaign over ``l, rho_l2, mu``: the condition, then
#: :data:`rodfall.analysis.SUMMARY_KEYS`, ``n_planned`` and the runs that left the
#: contact's domain (:func:`summary_row`); other axes come after ``mu``
#: (:func:`summary_columns`).
SUMMARY_COLUMNS = ("l", "rho_l2", "mu", *(k for k in SUMMARY_KEYS if k not in ("l", "rho_l2")),
                   "n_planned", "n_left_domain", "frac_left_domain", "max_overlap")


def summary_columns(axes: tuple[str, ...] | list[str] = ()) -> tuple[str, ...]:
    """:data:`SUMMARY_COLUMNS` with a column per other axis after ``mu``."""
    return (*SUMMARY_COLUMNS[:3], *axes, *SUMMARY_COLUMNS[3:])


def pattern(l: Any = None, rho_l2: float | None = None, mu: float | None = None,
            axes: Any = (), **named: Any) -> dict[str, Any]:
    """Axis values to select by: a :class:`Condition` (or tuple) as ``l``, or values."""
    if isinstance(l, tuple):
        return as_condition(l).values()
    values = {"l": l, "rho_l2": rho_l2, "mu": mu, **dict(axes), **named}
    return {k: v for k, v in values.items() if v is not None}


def select_runs(runs: list[dict[str, Any]], axes: tuple[str, ...], where: dict[str, Any]
                ) -> list[dict[str, Any]]:
    """The runs whose axis values agree with ``where`` (unknown axis names refused)."""
    unknown = set(where) - {*CORE_AXES, *axes}
    if unknown:
        raise KeyError(f"no axis {sorted(unknown)[0]!r} in this campaign "
                       f"(axes: {', '.join((*CORE_AXES, *axes))})")
    return [r for r in runs if all(same_value(r.get(k), v) for k, v in where.items())]


def condition_runs(runs: list[dict[str, Any]], axes: tuple[str, ...], where: dict[str, Any],
                   source: str) -> list[dict[str, Any]]:
    """The runs of exactly one condition, or a KeyError saying why not."""
    sel = select_runs(runs, axes, where)
    conds = list(dict.fromkeys(run_condition(r, axes) for r in sel))
    text = " ".join(f"{k}={v:g}" if isinstance(v, float) else f"{k}={v}"
                    for k, v in where.items())
    if not conds:
        raise KeyError(f"no condition {text} in {source}")
    if len(conds) > 1:
        raise KeyError(f"{len(conds)} conditions match {text} in {source} (its axes: "
                       f"{', '.join((*CORE_AXES, *axes))}): pass a Condition from "
                       f"conditions() or the other axes' values by name")
    return sel


def missing_runs(runs: list[dict[str, Any]], failed: dict[str, dict[str, Any]],
                 ) -> list[dict[str, Any]]:
    """The runs not done, each flagged ``failed`` with its ``error`` (from ``failed``)."""
    return [dict(r, failed=r["run_id"] in failed,
                 error=failed.get(r["run_id"], {}).get("error", ""))
            for r in runs if not r["done"]]


def held_conditions(campaign: Any, conditions: list[Condition]) -> list[Condition]:
    """``conditions``, or of a selected view those its runs hold."""
    if not campaign.selection:
        return conditions
    held = {run_condition(r, campaign.axes) for r in campaign._runs}
    return [c for c in conditions if c in held]


def select_view(campaign: Any, selection: Selection) -> Any:
    """A view of a campaign (a directory or an export) holding only the runs
    ``selection`` picks, in plan order (:mod:`.select`): its ``runs``, ``status``,
    ``conditions``, ``records`` and ``summary`` are the selected part's;
    :class:`~.select.SelectionError` for an unknown key or a selection of no run."""
    if not selection:
        return campaign
    keys = spec_keys(campaign.spec)
    ordered = sorted(campaign._runs, key=lambda r: campaign._order[r["run_id"]])
    view = copy.copy(campaign)
    view._runs = selection.apply(ordered, lambda r: keys(run_condition(r, campaign.axes)),
                                 known_keys(campaign.axes), str(campaign.out))
    view.selection = selection
    if hasattr(view, "_infos"):
        view._infos = None
    return view


class Campaign:
    """A campaign directory as written by :func:`~rodfall.sweep.run_campaign`.

    Attributes
    ----------
    out : Path
        The directory.
    spec : CampaignSpec
        The spec of the latest ``run`` into it.
    manifest : dict
        The parsed ``manifest.json``.
    """

    def __init__(self, out: str | Path) -> None:
        self.out = Path(out)
        self.selection = Selection()
        self.manifest = read_manifest(self.out)
        self.spec = CampaignSpec.from_dict(self.manifest["spec"])
        self._runs: list[dict[str, Any]] = [dict(r) for r in self.manifest["runs"]]
        self.axes = tuple(self.spec.axes)
        if self.axes and not all(k in r for r in self._runs for k in self.axes):
            from .plan import plan_tasks

            by_id = {t.run_id: dict(t.point.axes) for t in plan_tasks(self.spec, self.out)}
            for r in self._runs:
                r.update(by_id.get(r["run_id"], dict.fromkeys(self.axes)))
        order = {c: i for i, c in enumerate(self.spec.all_conditions())}
        self._order = {r["run_id"]: (order.get(run_condition(r, self.axes), len(order)),
                                     r["realization"]) for r in self._runs}
        self.refresh()

    def refresh(self) -> None:
        """Look at the directory again (runs finished since loading)."""
        self._finished = finished_ids(self.out)
        self._infos: dict[str, dict[str, Any]] | None = None

    def __repr__(self) -> str:
        s = self.status()
        return (f"Campaign({str(self.out)!r}: {s['done']} done, {s['failed']} failed, "
                f"{s['missing']} missing of {s['planned']})")

    # -- runs ------------------------------------------------------------------------------
    def path(self, run_id: str) -> Path:
        return run_path(self.out, run_id)

    def runs(self, l: Any = None, rho_l2: float | None = None, mu: float | None = None,
             axes: Any = (), **where: Any) -> list[dict[str, Any]]:
        """Planned runs (dicts with ``run_id, l, rho_l2, mu``, the other axes' values,
        ``realization, seed, done``), optionally those with the given axis values (a
        :class:`~rodfall.sweep.Condition` as ``l``, or values by name), ordered by
        condition (the spec's order) then realization."""
        sel = select_runs(self._runs, self.axes, pattern(l, rho_l2, mu, axes, **where))
        return [dict(r, done=r["run_id"] in self._finished)
                for r in sorted(sel, key=lambda r: self._order[r["run_id"]])]

    def _condition_runs(self, where: dict[str, Any]) -> list[dict[str, Any]]:
        sel = condition_runs(self._runs, self.axes, where, str(self.out))
        return [dict(r, done=r["run_id"] in self._finished)
                for r in sorted(sel, key=lambda r: self._order[r["run_id"]])]

    def planned_conditions(self) -> list[Condition]:
        """Conditions of the spec (cut ones excluded), finished or not (those of the
        selection of a :func:`select_view`)."""
        return held_conditions(self, self.spec.conditions())

    def select(self, selection: Selection) -> Campaign:
        """The part of this campaign ``selection`` picks (:func:`select_view`)."""
        return cast(Campaign, select_view(self, selection))

    def conditions(self) -> list[Condition]:
        """Conditions with at least one finished run, in the spec's order."""
        done = {run_condition(r, self.axes) for r in self._runs
                if r["run_id"] in self._finished}
        return [c for c in self.spec.conditions() if c in done]

    def records(self, l: Any, rho_l2: float | None = None, mu: float = 0.0, axes: Any = (),
                **where: Any) -> list[dict[str, Any]]:
        """Run records of the finished runs of a condition, ordered by realization.

        The condition: a :class:`~rodfall.sweep.Condition` (from :meth:`conditions`), or
        ``l, rho_l2, mu`` and the other axes' values by name (``eps=0.9``); a KeyError
        when no condition or several match. Keys of :func:`rodfall.analysis.run_record`
        plus ``seed, run_id, realization, mu``.
        """
        out = []
        for r in self._condition_runs(pattern(l, rho_l2, mu, axes, **where)):
            if r["done"]:
                rec = read_record(self.path(r["run_id"]))
                rec.update(realization=r["realization"], mu=r["mu"])
                out.append(rec)
        return out

    def trajectories(self, l: Any, rho_l2: float | None = None, mu: float = 0.0,
                     axes: Any = (), n: int | None = None, **where: Any) -> list[Trajectory]:
        """Stored (``store_dt``-decimated) trajectories of a condition (as in
        :meth:`records`) by realization; the first ``n`` finished ones if ``n`` is given."""
        done = [r for r in self._condition_runs(pattern(l, rho_l2, mu, axes, **where))
                if r["done"]]
        return [Trajectory.load(self.path(r["run_id"])) for r in done[:n]]

    # -- provenance ------------------------------------------------------------------------
    @property
    def current_version(self) -> int:
        """The installed algorithm version of the spec's method."""
        return ALGORITHM_VERSIONS.get(self.spec.method, 0)

    def run_infos(self) -> dict[str, dict[str, Any]]:
        """Finished planned runs: run id -> ``method, algorithm_version, rodfall_version``
        and cost, from each file's HDF5 attributes (no dataset read; kept in memory until
        :meth:`refresh`, and on disk, keyed by each file's size and modification time, by
        :func:`.storage.cached_run_infos`)."""
        if self._infos is None:
            planned = {r["run_id"] for r in self._runs}
            self._infos = cached_run_infos(self.out, sorted(planned & self._finished))
        return self._infos

    def stale(self) -> list[dict[str, Any]]:
        """Finished runs made with another method or algorithm version than the installed
        one: planned-run dicts plus ``method``, ``algorithm_version`` and ``kept`` (kept
        with ``--keep-stale``)."""
        kept = self.manifest.get("kept_stale", {})
        infos = self.run_infos()
        out = []
        for r in self.runs():
            info = infos.get(r["run_id"])
            method = r.get("method", self.spec.method)  # ``method`` may be an axis
            if info and (info["method"], info["algorithm_version"]) != (
                    method, ALGORITHM_VERSIONS.get(method, 0)):
                out.append(dict(r, method=info["method"],
                                algorithm_version=info["algorithm_version"],
                                kept=r["run_id"] in kept))
        return out

    def algorithm_versions(self) -> dict[str, Any]:
        """Method -> algorithm version of the finished runs (a sorted list when they
        differ), e.g. ``{"exact": 1}``."""
        found: dict[str, set[int]] = {}
        for info in self.run_infos().values():
            found.setdefault(info["method"] or "(unknown)", set()).add(info["algorithm_version"])
        return {m: (min(v) if len(v) == 1 else sorted(v)) for m, v in sorted(found.items())}

    @property
    def name(self) -> str:
        """The campaign's name (its spec's, else the directory's)."""
        return self.spec.name or self.out.name

    @property
    def spec_hash(self) -> str:
        """:func:`~rodfall.sweep.plan.spec_hash` of the spec."""
        return spec_hash(self.spec)

    def provenance(self) -> dict[str, Any]:
        """What results drawn from this campaign rest on: ``source`` (name and spec hash),
        ``campaign``, ``spec_hash``, ``runs`` (finished), ``conditions``, ``rodfall_version``
        (installed), ``run_rodfall_versions`` (that made the runs), ``algorithm_versions``
        (method -> version of the runs) and ``stale`` (count)."""
        return provenance(self.name, self.spec_hash, len(self.run_infos()), len(self.conditions()),
                          sorted({i["rodfall_version"] for i in self.run_infos().values()}),
                          self.algorithm_versions(), len(self.stale()))

    def stale_note(self) -> list[str]:
        """A note for readers of the results (``analyze``, ``figure``) when some are stale."""
        from .text import describe_stale

        text = describe_stale(self)
        return [f"{text}; results mix algorithms (`rodfall sweep status` lists them)"] if text \
            else []

    def failed(self) -> dict[str, dict[str, Any]]:
        """Failed planned runs without a result: run id -> error info (with traceback)."""
        planned = {r["run_id"] for r in self._runs}
        return {k: v for k, v in read_failures(self.out).items()
                if k in planned and k not in self._finished}

    def missing(self) -> list[dict[str, Any]]:
        """Planned runs without a finished file (failed ones flagged with their error)."""
        return missing_runs(self.runs(), self.failed())

    def status(self) -> dict[str, int]:
        """Counts: planned, done, failed, missing (neither), temp files, unplanned files."""
        planned = {r["run_id"] for r in self._runs}
        n_failed = len(self.failed())
        n_done = len(planned & self._finished)
        return {"planned": len(planned), "done": n_done, "failed": n_failed,
                "missing": len(planned) - n_done - n_failed,
                "temporary": len(temp_files(self.out)),
                "unplanned": len(self._finished - planned)}

    # -- summary ---------------------------------------------------------------------------
    def summary(self, known: dict[Condition, dict[str, Any]] | None = None,
                **options: Any) -> pd.DataFrame:
        """One row per condition with finished runs: ``mu``, a column per other axis, the
        columns of :func:`rodfall.analysis.summarize_condition` (``options`` go to it),
        and ``n_planned``. ``known``: rows already made (:func:`summary_row` of every
        finished run of their condition, default ``options``), used instead of reading
        those conditions' records again."""
        known = known or {}
        rows = [known[c] if c in known and not options
                else summary_row(c, self.records(c), self.spec.realizations, **options)
                for c in self.conditions()]
        return summary_table(rows, self.axes)


def summary_row(c: Condition, records: list[dict[str, Any]], n_planned: int,
                **options: Any) -> dict[str, Any]:
    """One row of the summary table from a condition's records.

    A run that left the soft contact's domain (``left_domain``: an overlap past half
    the contact distance, where the contact law no longer holds) is a finished run, but
    the observables (:func:`rodfall.analysis.summarize_condition`; ``n_runs`` among them)
    are read from the other runs; ``n_left_domain``, ``frac_left_domain`` (of the
    finished runs) and ``max_overlap`` (the largest overlap of any run, in d) say how
    many left and how deep the contacts went."""
    inside = [r for r in records if not r.get("left_domain", False)]
    if inside:
        row = summarize_condition(inside, **options)
    else:  # every run left the domain: nothing to read the observables from
        row = {k: math.nan for k in SUMMARY_KEYS} | {"n_runs": 0, "n_trapped": 0,
                                                     "n_plateau": 0, "tau_rot_reason": ""}
    overlaps = [float(r.get("max_overlap", math.nan)) for r in records]
    finite = [x for x in overlaps if math.isfinite(x)]
    n_left = len(records) - len(inside)
    return {**row, **as_condition(c).values(), "n_planned": n_planned,
            "n_left_domain": n_left,
            "frac_left_domain": n_left / len(records) if records else math.nan,
            "max_overlap": max(finite) if finite else math.nan}


def summary_table(rows: list[dict[str, Any]], axes: tuple[str, ...] | list[str] = ()
                  ) -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame(rows, columns=list(summary_columns(axes)))


def provenance(name: str, hash_: str, runs: int, conditions: int, run_versions: list[str],
               algorithm_versions: dict[str, Any], stale: int) -> dict[str, Any]:
    """The provenance dict of :meth:`Campaign.provenance` (figures carry it)."""
    return {"source": f"rodfall campaign {name} (spec {hash_})", "campaign": name,
            "spec_hash": hash_, "runs": runs, "conditions": conditions,
            "rodfall_version": __version__, "run_rodfall_versions": run_versions,
            "algorithm_versions": algorithm_versions, "stale": stale}


def write_summary(out: str | Path, known: dict[Condition, dict[str, Any]] | None = None,
                  **options: Any) -> pd.DataFrame:
    """Rebuild ``summary.csv`` and ``summary.parquet`` of a campaign directory
    (atomically); ``known`` as for :meth:`Campaign.summary`."""
    out = Path(out)
    table = Campaign(out).summary(known, **options)
    writers: tuple[tuple[str, Callable[[Path], object]], ...] = (
        (SUMMARY_CSV, lambda p: table.to_csv(p, index=False)),
        (SUMMARY_PARQUET, lambda p: table.to_parquet(p, index=False)))
    for name, write in writers:
        tmp = out / f".{name}.{os.getpid()}.tmp"
        try:
            write(tmp)
            os.replace(tmp, out / name)
        finally:
            tmp.unlink(missing_ok=True)
    return table
