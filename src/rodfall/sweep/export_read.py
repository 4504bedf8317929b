"""Reading a campaign export: :class:`ExportedCampaign`, a file read like a directory.

The layout and what is kept are described in :mod:`rodfall.sweep.export`; the writer is
:mod:`.export_write`.
"""

from __future__ import annotations

import json
import math
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import h5py
import numpy as np

from .._version import __version__
from ..checkpoint import EXPORT_ENDS, EXPORT_FORMAT, read_ends
from ..methods import ALGORITHM_VERSIONS
from ..trajectory import Trajectory
from .campaign import (
    SUMMARY_COLUMNS,
    Campaign,
    condition_runs,
    held_conditions,
    missing_runs,
    pattern,
    provenance,
    run_condition,
    select_runs,
    select_view,
    summary_row,
    summary_table,
)
from .condition import Condition
from .select import Selection
from .spec import CampaignSpec
from .storage import COST_FIELDS, plain_json

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["EXPORT_FORMAT", "EXPORT_VERSION", "THIN_POINTS", "ExportedCampaign",
           "thin_indices"]

#: 2: each finished run's end (``/checkpoints/<run_id>``), from which it can be
#: continued (:func:`rodfall.resume`); format 1 exports load, and cannot be continued.
EXPORT_VERSION = 2
#: Points of a thinned ``vbar_y`` (log-spaced over the coarse grid).
THIN_POINTS = 48
#: The array fields of a record (stored concatenated, with offsets).
RECORD_ARRAYS = ("t_coarse", "vbar_y", "lags", "C")


def thin_indices(n: int, points: int = THIN_POINTS) -> np.ndarray:
    """Indices kept of a thinned array of length ``n``: log-spaced, first and last in."""
    if n <= points:
        return np.arange(n)
    return np.unique(np.rint(np.geomspace(1, n, points)).astype(np.int64) - 1)


class ExportedCampaign:
    """An export file read like a campaign directory (see :class:`~.campaign.Campaign`).

    ``trajectories`` returns the stored ones only; ``records`` of thinned conditions
    have a thinned ``vbar_y`` (see the module docstring). Everything but the
    trajectories is read when the file is opened.
    """

    def __init__(self, path: str | Path) -> None:
        self.out = Path(path)
        self.selection = Selection()
        try:
            f = h5py.File(self.out, "r")
        except OSError as exc:
            raise ValueError(f"{path} is not a readable HDF5 file: {exc}") from None
        with f:
            if f.attrs.get("format") != EXPORT_FORMAT:
                raise ValueError(f"{path} is not a rodfall campaign export "
                                 f"(written by `rodfall sweep export`)")
            version = int(f.attrs.get("format_version", 0))
            if version > EXPORT_VERSION:
                raise ValueError(f"{path}: export format version {version} was written by a "
                                 f"newer rodfall ({f.attrs.get('rodfall_version', '?')}); this "
                                 f"rodfall ({__version__}) reads format version "
                                 f"{EXPORT_VERSION}: upgrade rodfall")
            self.manifest: dict[str, Any] = json.loads(f.attrs["manifest"])
            self._runs = _read_runs(f["runs"])
            self._records = _read_records(f["records"], self._runs)
            self._summary = _read_summary(f["summary"])
            self._stored = set(f["trajectories"]) if "trajectories" in f else set()
            #: the runs whose end the export keeps (none before format 2)
            self.ends = ({rid.decode() for rid in f[EXPORT_ENDS]["run_id"][()]}
                         if EXPORT_ENDS in f else set())
        self.parts = self.manifest["parts"]
        self.specs = [CampaignSpec.from_dict(p["spec"]) for p in self.parts]
        self.spec = _merged_spec(self.specs, self.manifest["name"])
        self.axes = tuple(dict.fromkeys(k for spec in self.specs for k in spec.axes))
        order = {c: i for i, c in enumerate(self.planned_conditions())}
        self._order = {r["run_id"]: (order.get(run_condition(r, self.axes), len(order)),
                                     r["realization"]) for r in self._runs}

    def __repr__(self) -> str:
        s = self.status()
        return (f"ExportedCampaign({str(self.out)!r}: {s['done']} done, {s['failed']} "
                f"failed, {s['missing']} missing of {s['planned']})")

    def refresh(self) -> None:
        """Nothing to do: an export does not change."""

    @property
    def name(self) -> str:
        return str(self.manifest["name"])

    @property
    def spec_hash(self) -> str:
        return str(self.manifest["spec_hash"])

    # -- runs --------------------------------------------------------------------------
    def runs(self, l: Any = None, rho_l2: float | None = None, mu: float | None = None,
             axes: Any = (), **where: Any) -> list[dict[str, Any]]:
        sel = select_runs(self._runs, self.axes, pattern(l, rho_l2, mu, axes, **where))
        return self._public(sel)

    def _public(self, sel: list[dict[str, Any]]) -> list[dict[str, Any]]:
        out = []
        for r in sorted(sel, key=lambda r: self._order[r["run_id"]]):
            r = dict(r)
            for key in ("part", "run_method", "algorithm_version", "rodfall_version",
                        *COST_FIELDS):
                r.pop(key)
            out.append(r)
        return out

    def _condition_runs(self, where: dict[str, Any]) -> list[dict[str, Any]]:
        return self._public(condition_runs(self._runs, self.axes, where, str(self.out)))

    def select(self, selection: Selection) -> ExportedCampaign:
        """The part of this export ``selection`` picks (:func:`.campaign.select_view`)."""
        return cast(ExportedCampaign, select_view(self, selection))

    def planned_conditions(self) -> list[Condition]:
        if len({tuple(spec.axes) for spec in self.specs}) == 1:
            return held_conditions(
                self, unique_conditions([c for spec in self.specs for c in spec.conditions()]))
        names = tuple(dict.fromkeys(k for spec in self.specs for k in spec.axes))
        return held_conditions(self, unique_conditions([Condition(c.l, c.rho_l2, c.mu,
                                  tuple((k, dict(c.axes).get(k, spec.setting(c, k)))
                                        for k in names))
                        for spec in self.specs for c in spec.conditions()]))

    def conditions(self) -> list[Condition]:
        done = {run_condition(r, self.axes) for r in self._runs if r["done"]}
        return [c for c in self.planned_conditions() if c in done]

    def records(self, l: Any, rho_l2: float | None = None, mu: float = 0.0, axes: Any = (),
                **where: Any) -> list[dict[str, Any]]:
        out = []
        for r in self._condition_runs(pattern(l, rho_l2, mu, axes, **where)):
            if r["done"]:
                rec = {k: (v.copy() if isinstance(v, np.ndarray) else v)
                       for k, v in self._records[r["run_id"]].items()}
                rec.update(realization=r["realization"], mu=r["mu"])
                rec.setdefault("left_domain", False)  # exports from before the outcome
                rec.setdefault("max_overlap", math.nan)
                out.append(rec)
        return out

    def trajectories(self, l: Any, rho_l2: float | None = None, mu: float = 0.0,
                     axes: Any = (), n: int | None = None, **where: Any) -> list[Trajectory]:
        ids = [r["run_id"] for r in self._condition_runs(pattern(l, rho_l2, mu, axes, **where))
               if r["done"] and r["run_id"] in self._stored]
        with h5py.File(self.out, "r") as f:
            return [Trajectory.from_group(f["trajectories"][rid], f"{self.out}:{rid}")
                    for rid in ids[:n]]

    def run_ends(self, run_ids: list[str]) -> dict[str, bytes]:
        """The ends the export keeps of ``run_ids`` (:func:`rodfall.checkpoint.end_bytes`),
        by run id; :func:`rodfall.resume.exported_run` reads one as a run."""
        with h5py.File(self.out, "r") as f:
            return read_ends(f, run_ids)

    def failed(self) -> dict[str, dict[str, Any]]:
        done = {r["run_id"] for r in self._runs if r["done"]}
        return {k: v for p in self.parts for k, v in p.get("failures", {}).items()
                if k not in done}

    def missing(self) -> list[dict[str, Any]]:
        return missing_runs(self.runs(), self.failed())

    def run_infos(self) -> dict[str, dict[str, Any]]:
        """Done runs: run id -> ``method, algorithm_version, rodfall_version`` and their
        cost (:data:`~.storage.COST_FIELDS`), as :meth:`.Campaign.run_infos` reads them."""
        keys = ("run_id", "algorithm_version", "rodfall_version", *COST_FIELDS)
        out = {}
        for r in self._runs:
            if r["done"]:
                rec = self._records.get(r["run_id"], {})
                out[r["run_id"]] = {"method": r["run_method"], **{k: r[k] for k in keys},
                                    "left_domain": bool(rec.get("left_domain", False)),
                                    "max_overlap": float(rec.get("max_overlap", math.nan))}
        return out

    def status(self) -> dict[str, int]:
        n_done = sum(r["done"] for r in self._runs)
        n_failed = len(self.failed())
        return {"planned": len(self._runs), "done": n_done, "failed": n_failed,
                "missing": len(self._runs) - n_done - n_failed, "temporary": 0,
                "unplanned": 0}

    def summary(self, **options: Any) -> pd.DataFrame:
        """The stored summary table (computed from the full records at export time);
        ``options`` recompute it from the records instead."""
        if options:
            return summary_table([summary_row(c, self.records(c), self._realizations(c),
                                              **options) for c in self.conditions()], self.axes)
        return self._summary.copy()

    def _realizations(self, c: Condition) -> int:
        return sum(1 for r in self._runs if run_condition(r, self.axes) == c)

    # -- provenance --------------------------------------------------------------------
    @property
    def current_version(self) -> int:
        return ALGORITHM_VERSIONS.get(self.spec.method, 0)

    def stale(self) -> list[dict[str, Any]]:
        kept = {k for p in self.parts for k in p.get("kept_stale", {})}
        out = []
        for r in self._runs:
            method = r.get("method", self.specs[r["part"]].method)  # may be an axis
            if r["done"] and (r["run_method"], r["algorithm_version"]) != (
                    method, ALGORITHM_VERSIONS.get(method, 0)):
                out.append({**{k: r[k] for k in ("run_id", "l", "rho_l2", "mu", *self.axes,
                                                 "realization", "seed", "algorithm_version")},
                            "method": r["run_method"], "done": True,
                            "kept": r["run_id"] in kept})
        return out

    def algorithm_versions(self) -> dict[str, Any]:
        return version_summary((r["run_method"], r["algorithm_version"])
                         for r in self._runs if r["done"])

    def stale_note(self) -> list[str]:
        return Campaign.stale_note(self)  # type: ignore[arg-type]

    def provenance(self) -> dict[str, Any]:
        done = [r for r in self._runs if r["done"]]
        return provenance(self.name, self.spec_hash, len(done), len(self.conditions()),
                          sorted({r["rodfall_version"] for r in done}),
                          self.algorithm_versions(), len(self.stale()))


def version_summary(pairs: Any) -> dict[str, Any]:
    """Method -> algorithm version of ``(method, version)`` pairs (a sorted list where
    they differ)."""
    found: dict[str, set[int]] = {}
    for method, version in pairs:
        found.setdefault(method or "(unknown)", set()).add(int(version))
    return {m: (min(v) if len(v) == 1 else sorted(v)) for m, v in sorted(found.items())}


def unique_conditions(conditions: list[Condition]) -> list[Condition]:
    """``conditions`` without repeats, in order."""
    return list(dict.fromkeys(conditions))


def _merged_spec(specs: list[CampaignSpec], name: str) -> CampaignSpec:
    """One spec for parts that differ only in their rod lengths (the paper grid split by
    ``l``); else the first part's spec (always for conditions listed as points)."""
    if any(spec.points for spec in specs):
        return specs[0]
    first = {k: v for k, v in specs[0].to_dict().items() if k not in ("name", "description")}
    ls: list[float] = []
    for spec in specs:
        d = {k: v for k, v in spec.to_dict().items() if k not in ("name", "description")}
        if {k: v for k, v in d.items() if k != "l"} != {k: v for k, v in first.items()
                                                         if k != "l"}:
            return specs[0]
        ls += [x for x in d["l"] if x not in ls]
    return CampaignSpec.from_dict({**first, "l": sorted(ls), "name": name,
                                   "description": f"export of {len(specs)} part(s)"})


def _read_runs(g: h5py.Group) -> list[dict[str, Any]]:
    cols = {k: ([v.decode("ascii") for v in g[k][()]] if g[k].dtype.kind == "S" else g[k][()])
            for k in g}
    n = len(cols["run_id"])
    axes = [json.loads(a) for a in cols["axes"]] if "axes" in cols else [{}] * n
    return [{"run_id": str(cols["run_id"][i]), "l": float(cols["l"][i]),
             "rho_l2": float(cols["rho_l2"][i]), "mu": float(cols["mu"][i]), **axes[i],
             "realization": int(cols["realization"][i]), "seed": int(cols["seed"][i]),
             "done": bool(cols["done"][i]), "part": int(cols["part"][i]),
             "run_method": str(cols["method"][i]),  # made with; "method" is the axis
             "algorithm_version": int(cols["algorithm_version"][i]),
             "rodfall_version": str(cols["rodfall_version"][i]),
             **{k: type(v)(cols[k][i]) if k in cols else v for k, v in COST_FIELDS.items()}}
            for i in range(n)]


def _read_records(g: h5py.Group, runs: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    rows = g["run"][()]
    scalars = {k: g[k][()] for k in g if isinstance(g[k], h5py.Dataset) and k != "run"}
    arrays = {k: (g[k]["values"][()], g[k]["offsets"][()]) for k in g
              if isinstance(g[k], h5py.Group)}
    out = {}
    for i, row in enumerate(rows):
        run = runs[int(row)]
        rec: dict[str, Any] = {k: plain_json(v[i]) for k, v in scalars.items()}
        rec.update({k: values[offsets[i]:offsets[i + 1]].copy()
                    for k, (values, offsets) in arrays.items()})
        if not rec.get("vbar_y_thinned", False):
            rec.pop("vbar_y_thinned", None)
        rec["seed"] = run["seed"]
        rec["run_id"] = run["run_id"]
        out[run["run_id"]] = rec
    return out


def _read_summary(g: h5py.Group) -> pd.DataFrame:
    """Rows rebuilt as plain values, then the table built as the directory builds it."""
    cols: dict[str, list[Any]] = {}
    for key in json.loads(g.attrs["columns"]):
        cols[key] = ([plain_json(v) for v in g[key][()]] if key in g
                     else json.loads(g.attrs[f"json:{key}"]))
    n = len(next(iter(cols.values()))) if cols else 0
    axes = [k for k in cols if k not in SUMMARY_COLUMNS]
    return summary_table([{k: v[i] for k, v in cols.items()} for i in range(n)], axes)
