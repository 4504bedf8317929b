"""Reading a campaign directory: runs, records, trajectories, the summary table."""

from __future__ import annotations

import os
from pathlib import Path
from typing import TYPE_CHECKING, Any

import numpy as np

from .._version import __version__
from ..analysis import SUMMARY_KEYS, summarize_condition
from ..methods import ALGORITHM_VERSIONS
from ..trajectory import Trajectory
from .plan import spec_hash
from .spec import CampaignSpec, Condition
from .storage import (
    SUMMARY_CSV,
    SUMMARY_PARQUET,
    finished_ids,
    read_failures,
    read_manifest,
    read_record,
    run_info,
    run_path,
    temp_files,
)

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["SUMMARY_COLUMNS", "Campaign", "load_campaign", "write_summary"]

#: Columns of ``summary.csv``: the condition, then :data:`rodfall.analysis.SUMMARY_KEYS`.
SUMMARY_COLUMNS = ("l", "rho_l2", "mu", *(k for k in SUMMARY_KEYS if k not in ("l", "rho_l2")),
                   "n_planned")


def _same(a: float, b: float) -> bool:
    return bool(np.isclose(a, b, rtol=1e-9, atol=1e-12))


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
        self.manifest = read_manifest(self.out)
        self.spec = CampaignSpec.from_dict(self.manifest["spec"])
        self._runs: list[dict[str, Any]] = self.manifest["runs"]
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

    def runs(self, l: float | None = None, rho_l2: float | None = None,
             mu: float | None = None) -> list[dict[str, Any]]:
        """Planned runs (dicts with ``run_id, l, rho_l2, mu, realization, seed, done``),
        optionally of one condition, ordered by condition then realization."""
        sel = [dict(r, done=r["run_id"] in self._finished) for r in self._runs
               if (l is None or _same(r["l"], l)) and (rho_l2 is None or _same(r["rho_l2"], rho_l2))
               and (mu is None or _same(r["mu"], mu))]
        return sorted(sel, key=lambda r: (r["mu"], r["l"], r["rho_l2"], r["realization"]))

    def _condition_runs(self, l: float, rho_l2: float, mu: float) -> list[dict[str, Any]]:
        runs = self.runs(l, rho_l2, mu)
        if not runs:
            raise KeyError(f"no condition l={l:g}, rho_l2={rho_l2:g}, mu={mu:g} in {self.out}; "
                           f"planned: {self.planned_conditions()}")
        return runs

    def planned_conditions(self) -> list[Condition]:
        """Conditions of the spec (cut ones excluded), finished or not."""
        return self.spec.conditions()

    def conditions(self) -> list[Condition]:
        """Conditions with at least one finished run, in the spec's order."""
        done = {(r["l"], r["rho_l2"], r["mu"]) for r in self._runs
                if r["run_id"] in self._finished}
        return [c for c in self.spec.conditions() if (c.l, c.rho_l2, c.mu) in done]

    def records(self, l: float, rho_l2: float, mu: float = 0.0) -> list[dict[str, Any]]:
        """Run records of the finished runs of a condition, ordered by realization.

        Keys of :func:`rodfall.analysis.run_record` plus ``seed, run_id, realization, mu``.
        """
        out = []
        for r in self._condition_runs(l, rho_l2, mu):
            if r["done"]:
                rec = read_record(self.path(r["run_id"]))
                rec.update(realization=r["realization"], mu=r["mu"])
                out.append(rec)
        return out

    def trajectories(self, l: float, rho_l2: float, mu: float = 0.0,
                     n: int | None = None) -> list[Trajectory]:
        """Stored (``store_dt``-decimated) trajectories of a condition by realization;
        the first ``n`` finished ones if ``n`` is given."""
        done = [r for r in self._condition_runs(l, rho_l2, mu) if r["done"]]
        return [Trajectory.load(self.path(r["run_id"])) for r in done[:n]]

    # -- provenance ------------------------------------------------------------------------
    @property
    def current_version(self) -> int:
        """The installed algorithm version of the spec's method."""
        return ALGORITHM_VERSIONS.get(self.spec.method, 0)

    def run_infos(self) -> dict[str, dict[str, Any]]:
        """Finished planned runs: run id -> ``method, algorithm_version, rodfall_version``
        from each file's HDF5 attributes (no dataset read; cached until :meth:`refresh`)."""
        if self._infos is None:
            planned = {r["run_id"] for r in self._runs}
            infos = {rid: run_info(self.path(rid)) for rid in sorted(planned & self._finished)}
            self._infos = {rid: info for rid, info in infos.items() if info is not None}
        return self._infos

    def stale(self) -> list[dict[str, Any]]:
        """Finished runs made with another method or algorithm version than the installed
        one: planned-run dicts plus ``method``, ``algorithm_version`` and ``kept`` (kept
        with ``--keep-stale``)."""
        current = (self.spec.method, self.current_version)
        kept = self.manifest.get("kept_stale", {})
        infos = self.run_infos()
        out = []
        for r in self.runs():
            info = infos.get(r["run_id"])
            if info and (info["method"], info["algorithm_version"]) != current:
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
        failed = self.failed()
        return [dict(r, failed=r["run_id"] in failed,
                     error=failed.get(r["run_id"], {}).get("error", ""))
                for r in self.runs() if not r["done"]]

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
    def summary(self, **options: Any) -> pd.DataFrame:
        """One row per condition with finished runs: ``mu`` and the columns of
        :func:`rodfall.analysis.summarize_condition` (``options`` go to it), plus
        ``n_planned``."""

        rows = [summary_row(c, self.records(*c), self.spec.realizations, **options)
                for c in self.conditions()]
        return summary_table(rows)


def summary_row(c: Condition, records: list[dict[str, Any]], n_planned: int,
                **options: Any) -> dict[str, Any]:
    """One row of the summary table from a condition's records."""
    row = summarize_condition(records, **options)
    return {**row, "l": c.l, "rho_l2": c.rho_l2, "mu": c.mu, "n_planned": n_planned}


def summary_table(rows: list[dict[str, Any]]) -> pd.DataFrame:
    import pandas as pd

    return pd.DataFrame(rows, columns=list(SUMMARY_COLUMNS))


def provenance(name: str, hash_: str, runs: int, conditions: int, run_versions: list[str],
               algorithm_versions: dict[str, Any], stale: int) -> dict[str, Any]:
    """The provenance dict of :meth:`Campaign.provenance` (figures carry it)."""
    return {"source": f"rodfall campaign {name} (spec {hash_})", "campaign": name,
            "spec_hash": hash_, "runs": runs, "conditions": conditions,
            "rodfall_version": __version__, "run_rodfall_versions": run_versions,
            "algorithm_versions": algorithm_versions, "stale": stale}


def load_campaign(out: str | Path) -> Any:
    """Open a campaign: a directory (:class:`Campaign`) or an export file written by
    ``rodfall sweep export`` (:class:`~rodfall.sweep.export.ExportedCampaign`, read the
    same way). Several parts of one grid are combined by exporting them together
    (``rodfall sweep export DIR1 DIR2 ... OUT.h5``)."""
    path = Path(out)
    if path.is_file():
        from .export import ExportedCampaign

        return ExportedCampaign(path)
    return Campaign(path)


def write_summary(out: str | Path, **options: Any) -> pd.DataFrame:
    """Rebuild ``summary.csv`` and ``summary.parquet`` of a campaign (atomically)."""
    out = Path(out)
    table = load_campaign(out).summary(**options)
    for name, write in ((SUMMARY_CSV, lambda p: table.to_csv(p, index=False)),
                        (SUMMARY_PARQUET, lambda p: table.to_parquet(p, index=False))):
        tmp = out / f".{name}.{os.getpid()}.tmp"
        try:
            write(tmp)
            os.replace(tmp, out / name)
        finally:
            tmp.unlink(missing_ok=True)
    return table
