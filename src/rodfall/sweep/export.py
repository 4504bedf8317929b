"""One compact, self-describing HDF5 file for a campaign's results (``rodfall sweep export``).

An export holds what the figures and the summary rest on, a few MB where the run files
take a GB: the provenance of every part (spec, spec hash, rodfall and algorithm
versions, counts, failures), the planned runs, the summary table, every finished run's
record, and the stored trajectories the figures draw (Fig. 2's conditions, Fig. 1's
pick; ``trajectories=N`` adds the first ``N`` of every condition). :func:`load_campaign`
reads it as it reads a directory, so ``rodfall figure N OUT.h5`` draws the same figure.

Several parts of one grid (``campaigns/paper-exact-*.toml``, split by rod length) are
combined by exporting them together: ``rodfall sweep export DIR1 DIR2 ... OUT.h5``; a
source may itself be an export, so parts exported on different machines combine the
same way. Parts that plan the same condition with different runs are refused.

Records: scalars and ``lags, C`` are kept exactly. ``vbar_y`` and ``t_coarse`` are kept
exactly for the conditions whose trajectories are kept (those Fig. 2 draws) and, with
``full_records=True``, for all; otherwise they are thinned to :data:`THIN_POINTS`
log-spaced points of the coarse grid (the first and last included), and such records
carry ``vbar_y_thinned = True``. The summary table is computed from the full records.

Layout::

    /                      attrs format, format_version, rodfall_version, created,
                           manifest (JSON: name, spec_hash, counts, algorithm_versions,
                           parts [{name, spec, spec_hash, rodfall_version, counts, cut,
                           failures, kept_stale, source}], trajectories, records)
    /runs/<column>         every planned run: run_id, part, l, rho_l2, mu, realization,
                           seed, done, method, algorithm_version, rodfall_version, axes
                           (JSON of the other axes' values, ``{}`` without other axes)
    /records/run           row in /runs of each record (finished runs)
    /records/<key>         scalar record fields, one value per record
    /records/<key>/values, /offsets   array fields, concatenated (offsets: n + 1)
    /summary/<column>      the summary table (SUMMARY_COLUMNS)
    /trajectories/<run_id> a stored trajectory (Trajectory.to_group)
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Sequence
from dataclasses import dataclass
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from .._version import __version__
from ..methods import ALGORITHM_VERSIONS
from ..trajectory import Trajectory
from .campaign import (
    SUMMARY_COLUMNS,
    Campaign,
    condition_runs,
    pattern,
    provenance,
    run_condition,
    select_runs,
    summary_row,
    summary_table,
)
from .condition import Condition, same_value
from .plan import canonical_json
from .spec import CampaignSpec
from .storage import _plain

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["EXPORT_FORMAT", "THIN_POINTS", "ExportReport", "ExportedCampaign",
           "export_campaign"]

EXPORT_FORMAT = "rodfall-campaign-export"
EXPORT_VERSION = 1
#: Points of a thinned ``vbar_y`` (log-spaced over the coarse grid).
THIN_POINTS = 48
_ARRAYS = ("t_coarse", "vbar_y", "lags", "C")
_GZIP = {"compression": "gzip", "compression_opts": 9, "shuffle": True}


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
            for key in ("part", "method", "algorithm_version", "rodfall_version"):
                r.pop(key)
            out.append(r)
        return out

    def _condition_runs(self, where: dict[str, Any]) -> list[dict[str, Any]]:
        return self._public(condition_runs(self._runs, self.axes, where, str(self.out)))

    def planned_conditions(self) -> list[Condition]:
        if len({tuple(spec.axes) for spec in self.specs}) == 1:
            return _unique([c for spec in self.specs for c in spec.conditions()])
        names = tuple(dict.fromkeys(k for spec in self.specs for k in spec.axes))
        return _unique([Condition(c.l, c.rho_l2, c.mu,
                                  tuple((k, dict(c.axes).get(k, spec.setting(c, k)))
                                        for k in names))
                        for spec in self.specs for c in spec.conditions()])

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
                out.append(rec)
        return out

    def trajectories(self, l: Any, rho_l2: float | None = None, mu: float = 0.0,
                     axes: Any = (), n: int | None = None, **where: Any) -> list[Trajectory]:
        ids = [r["run_id"] for r in self._condition_runs(pattern(l, rho_l2, mu, axes, **where))
               if r["done"] and r["run_id"] in self._stored]
        with h5py.File(self.out, "r") as f:
            return [Trajectory.from_group(f["trajectories"][rid], f"{self.out}:{rid}")
                    for rid in ids[:n]]

    def failed(self) -> dict[str, dict[str, Any]]:
        done = {r["run_id"] for r in self._runs if r["done"]}
        return {k: v for p in self.parts for k, v in p.get("failures", {}).items()
                if k not in done}

    def missing(self) -> list[dict[str, Any]]:
        failed = self.failed()
        return [dict(r, failed=r["run_id"] in failed,
                     error=failed.get(r["run_id"], {}).get("error", ""))
                for r in self.runs() if not r["done"]]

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
            method = self.specs[r["part"]].method
            if r["done"] and (r["method"], r["algorithm_version"]) != (
                    method, ALGORITHM_VERSIONS.get(method, 0)):
                out.append({**{k: r[k] for k in ("run_id", "l", "rho_l2", "mu", *self.axes,
                                                 "realization", "seed", "method",
                                                 "algorithm_version")},
                            "done": True, "kept": r["run_id"] in kept})
        return out

    def algorithm_versions(self) -> dict[str, Any]:
        return _versions((r["method"], r["algorithm_version"]) for r in self._runs if r["done"])

    def stale_note(self) -> list[str]:
        return Campaign.stale_note(self)  # type: ignore[arg-type]

    def provenance(self) -> dict[str, Any]:
        done = [r for r in self._runs if r["done"]]
        return provenance(self.name, self.spec_hash, len(done), len(self.conditions()),
                          sorted({r["rodfall_version"] for r in done}),
                          self.algorithm_versions(), len(self.stale()))


def _versions(pairs: Any) -> dict[str, Any]:
    found: dict[str, set[int]] = {}
    for method, version in pairs:
        found.setdefault(method or "(unknown)", set()).add(int(version))
    return {m: (min(v) if len(v) == 1 else sorted(v)) for m, v in sorted(found.items())}


def _unique(conditions: list[Condition]) -> list[Condition]:
    return list(dict.fromkeys(conditions))


def _merged_spec(specs: list[CampaignSpec], name: str) -> CampaignSpec:
    """One spec for parts that differ only in their rod lengths (the paper grid split by
    ``l``); else the first part's spec."""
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


# -- reading ----------------------------------------------------------------------------
def _read_runs(g: h5py.Group) -> list[dict[str, Any]]:
    cols = {k: ([v.decode("ascii") for v in g[k][()]] if g[k].dtype.kind == "S" else g[k][()])
            for k in g}
    n = len(cols["run_id"])
    axes = [json.loads(a) for a in cols["axes"]] if "axes" in cols else [{}] * n
    return [{"run_id": str(cols["run_id"][i]), "l": float(cols["l"][i]),
             "rho_l2": float(cols["rho_l2"][i]), "mu": float(cols["mu"][i]), **axes[i],
             "realization": int(cols["realization"][i]), "seed": int(cols["seed"][i]),
             "done": bool(cols["done"][i]), "part": int(cols["part"][i]),
             "method": str(cols["method"][i]),
             "algorithm_version": int(cols["algorithm_version"][i]),
             "rodfall_version": str(cols["rodfall_version"][i])} for i in range(n)]


def _read_records(g: h5py.Group, runs: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    rows = g["run"][()]
    scalars = {k: g[k][()] for k in g if isinstance(g[k], h5py.Dataset) and k != "run"}
    arrays = {k: (g[k]["values"][()], g[k]["offsets"][()]) for k in g
              if isinstance(g[k], h5py.Group)}
    out = {}
    for i, row in enumerate(rows):
        run = runs[int(row)]
        rec: dict[str, Any] = {k: _plain(v[i]) for k, v in scalars.items()}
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
        cols[key] = ([_plain(v) for v in g[key][()]] if key in g
                     else json.loads(g.attrs[f"json:{key}"]))
    n = len(next(iter(cols.values()))) if cols else 0
    axes = [k for k in cols if k not in SUMMARY_COLUMNS]
    return summary_table([{k: v[i] for k, v in cols.items()} for i in range(n)], axes)


# -- writing ----------------------------------------------------------------------------
@dataclass
class ExportReport:
    """What :func:`export_campaign` wrote."""

    path: Path
    bytes: int
    parts: int
    runs: int
    records: int
    conditions: int
    trajectories: int
    thinned: int


def _source(path: str | Path) -> Any:
    from .campaign import load_campaign

    return load_campaign(path)


def _figure_conditions(available: Sequence[Condition]) -> tuple[list[Condition],
                                                                list[Condition]]:
    """``(trajectory conditions, full-record conditions)`` the figures draw."""
    from ..figures import export_needs

    return export_needs(available)


def export_campaign(sources: Sequence[str | Path] | str | Path, out: str | Path, *,
                    trajectories: int = 0, full_records: bool = False,
                    name: str | None = None) -> ExportReport:
    """Write the campaigns ``sources`` (directories or exports) into one export ``out``.

    Parameters
    ----------
    trajectories : int
        Store the first ``trajectories`` stored trajectories of every condition, besides
        those the figures draw.
    full_records : bool
        Keep every record's ``vbar_y`` exactly (else thinned outside Fig. 2's conditions).
    name : str, optional
        The export's campaign name (default: the parts' names joined by ``+``).
    """
    if isinstance(sources, (str, Path)):
        sources = [sources]
    if not sources:
        raise ValueError("nothing to export: give at least one campaign directory or export")
    campaigns = [_source(s) for s in sources]
    parts: list[dict[str, Any]] = []
    runs: list[dict[str, Any]] = []
    by_condition: dict[Condition, tuple[int, set[str]]] = {}
    all_axes = tuple(dict.fromkeys(k for src in campaigns for k in src.axes))
    run_index: dict[str, int] = {}
    for src in campaigns:
        src_parts = src.parts if isinstance(src, ExportedCampaign) else [None]
        base = len(parts)
        for info in src_parts:
            parts.append(info if info is not None else _part_info(src))
        infos = src.run_infos() if isinstance(src, Campaign) else None
        for r in (src._runs if isinstance(src, ExportedCampaign) else src.runs()):
            key = run_condition(r, src.axes)
            part = base + (r["part"] if isinstance(src, ExportedCampaign) else 0)
            prev = by_condition.setdefault(key, (part, set()))
            if prev[0] != part and r["run_id"] not in by_condition[key][1] \
                    and r["run_id"] not in run_index:
                raise ValueError(
                    f"two parts plan the condition {key.label(sep=', ')} with different runs "
                    f"(parts {parts[prev[0]]['name']!r} and {parts[part]['name']!r}); "
                    f"export them separately")
            if r["run_id"] in run_index:
                continue
            by_condition[key][1].add(r["run_id"])
            if infos is not None:
                info = infos.get(r["run_id"], {})
                row = {**{k: r[k] for k in ("run_id", "l", "rho_l2", "mu", *src.axes,
                                            "realization", "seed", "done")},
                       "part": part, "method": info.get("method", ""),
                       "algorithm_version": info.get("algorithm_version", 0),
                       "rodfall_version": info.get("rodfall_version", "")}
            else:
                row = {**r, "part": part}
            run_index[r["run_id"]] = len(runs)
            runs.append(row)

    conditions = _unique([c for src in campaigns for c in src.conditions()])
    traj_conds, full_conds = _figure_conditions(conditions)
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    n_traj = n_thin = 0
    summary_rows: list[pd.DataFrame] = []
    scalars: dict[str, list[Any]] = {}
    arrays: dict[str, list[np.ndarray]] = {k: [] for k in _ARRAYS}
    record_rows: list[int] = []
    try:
        with h5py.File(tmp, "w") as f:
            tg = f.create_group("trajectories")
            seen: set[Condition] = set()
            for src in campaigns:
                src_summary = src.summary() if isinstance(src, ExportedCampaign) else None
                for c in src.conditions():
                    if c in seen:
                        continue
                    seen.add(c)
                    recs = src.records(c)
                    if src_summary is None:
                        summary_rows.append(summary_table(
                            [summary_row(c, recs, src.spec.realizations)], all_axes))
                    else:
                        summary_rows.append(_rows_of(src_summary, c))
                    full = full_records or any(_same_cond(c, x) for x in full_conds)
                    for rec in recs:
                        n_thin += _add_record(rec, full, scalars, arrays)
                        record_rows.append(run_index[rec["run_id"]])
                    n = trajectories + (1 if any(_same_cond(c, x) for x in traj_conds) else 0)
                    if n:
                        for tr, rid in zip(src.trajectories(c, n=n),
                                           _done_ids(src, c), strict=False):
                            tr.to_group(tg.create_group(rid))
                            n_traj += 1
            _write_runs(f.create_group("runs"), runs, all_axes)
            _write_records(f.create_group("records"), record_rows, scalars, arrays)
            _write_summary(f.create_group("summary"), _concat(summary_rows, all_axes))
            counts = {"planned": len(runs), "done": sum(r["done"] for r in runs),
                      "records": len(record_rows), "conditions": len(conditions),
                      "trajectories": n_traj, "thinned_records": n_thin}
            export_name = name or "+".join(str(p["name"]) for p in parts)
            manifest = {
                "name": export_name,
                "spec_hash": parts[0]["spec_hash"] if len(parts) == 1 else
                _hash([p["spec_hash"] for p in parts]),
                "rodfall_version": __version__,
                "installed_algorithm_versions": dict(ALGORITHM_VERSIONS),
                "algorithm_versions": _versions((r["method"], r["algorithm_version"])
                                                for r in runs if r["done"]),
                "counts": counts,
                "parts": parts,
                "trajectories": {"per_condition": trajectories,
                                 "figure_conditions": [_plain_condition(c)
                                                       for c in traj_conds]},
                "records": {"thin_points": THIN_POINTS, "full_records": full_records,
                            "full_conditions": [_plain_condition(c) for c in full_conds]},
            }
            f.attrs["format"] = EXPORT_FORMAT
            f.attrs["format_version"] = EXPORT_VERSION
            f.attrs["rodfall_version"] = __version__
            f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
            f.attrs["manifest"] = json.dumps(manifest, sort_keys=True)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    return ExportReport(out, out.stat().st_size, len(parts), len(runs), len(record_rows),
                        len(conditions), n_traj, n_thin)


def _hash(items: list[str]) -> str:
    import hashlib

    return hashlib.sha256(canonical_json({"parts": items}).encode()).hexdigest()[:16]


def _plain_condition(c: Any) -> list[Any]:
    """A condition as JSON: ``[l, rho_l2, mu]``, then ``{axis: value}`` if it has others."""
    c = Condition(*c) if not isinstance(c, Condition) else c
    return [c.l, c.rho_l2, c.mu, *([dict(c.axes)] if c.axes else [])]


def _same_cond(a: Any, b: Any) -> bool:
    a = a if isinstance(a, Condition) else Condition(*a)
    return a.matches(b)


def _done_ids(src: Any, c: Condition) -> list[str]:
    ids = [r["run_id"] for r in src.runs(c) if r["done"]]
    if isinstance(src, ExportedCampaign):
        ids = [i for i in ids if i in src._stored]
    return ids


def _rows_of(table: pd.DataFrame, c: Condition) -> pd.DataFrame:
    values = c.values()
    keep = [all(same_value(row[k], v) for k, v in values.items())
            for row in table.to_dict("records")]
    return table[keep]


def _concat(frames: list[pd.DataFrame], axes: tuple[str, ...] = ()) -> pd.DataFrame:
    import pandas as pd

    frames = [summary_table(f.to_dict("records"), axes) for f in frames if len(f)]
    return pd.concat(frames, ignore_index=True) if frames else summary_table([], axes)


def _part_info(c: Campaign) -> dict[str, Any]:
    s = c.status()
    m = c.manifest
    return {"name": c.name, "spec": c.spec.to_dict(), "spec_hash": c.spec_hash,
            "source": str(c.out.resolve()), "rodfall_version": m.get("rodfall_version", ""),
            "created": m.get("created", ""), "updated": m.get("updated", ""),
            "algorithm_versions": c.algorithm_versions(),
            "counts": {k: s[k] for k in ("planned", "done", "failed", "missing")}
            | {"stale": len(c.stale())},
            "cut": m.get("cut", []),
            "failures": {k: {"error": v.get("error", ""), "host": v.get("host", ""),
                             "time": v.get("time", "")} for k, v in c.failed().items()},
            "kept_stale": m.get("kept_stale", {})}


def _add_record(rec: dict[str, Any], full: bool, scalars: dict[str, list[Any]],
                arrays: dict[str, list[np.ndarray]]) -> int:
    """Append one record; returns 1 if its ``vbar_y`` was thinned."""
    thinned = bool(rec.get("vbar_y_thinned", False))
    values = {k: np.asarray(rec[k], dtype=float) for k in _ARRAYS}
    if not full and not thinned and values["vbar_y"].size > THIN_POINTS:
        keep = thin_indices(values["vbar_y"].size)
        values["vbar_y"], values["t_coarse"] = values["vbar_y"][keep], values["t_coarse"][keep]
        thinned = True
    for k in _ARRAYS:
        arrays[k].append(values[k])
    n = len(arrays["C"]) - 1  # records before this one
    skip = {*_ARRAYS, "seed", "run_id", "realization", "mu"}
    fields = {k: v for k, v in rec.items() if k not in skip}
    fields["vbar_y_thinned"] = thinned
    for k, v in fields.items():
        scalars.setdefault(k, [None] * n).append(v)
    for col in scalars.values():  # a key this record lacks
        if len(col) < n + 1:
            col.append(None)
    return int(thinned)


def _write_runs(g: h5py.Group, runs: list[dict[str, Any]], axes: tuple[str, ...] = ()) -> None:
    runs = [dict(r, axes=json.dumps({k: r.get(k) for k in axes}, sort_keys=True))
            for r in runs]
    str_cols = ("run_id", "method", "rodfall_version", "axes")
    for key in ("run_id", "part", "l", "rho_l2", "mu", "realization", "seed", "done",
                "method", "algorithm_version", "rodfall_version", "axes"):
        values = [r[key] for r in runs]
        if key in str_cols:  # fixed-length ASCII: compressed, unlike variable-length strings
            data = np.array([str(v).encode("ascii", "replace") for v in values] or [b""])
            g.create_dataset(key, data=data[:len(values)], **_GZIP)
        elif key == "seed":
            g.create_dataset(key, data=np.array(values, dtype=np.uint64), **_GZIP)
        else:
            g.create_dataset(key, data=np.array(values), **_GZIP)


def _write_records(g: h5py.Group, rows: list[int], scalars: dict[str, list[Any]],
                   arrays: dict[str, list[np.ndarray]]) -> None:
    g.create_dataset("run", data=np.array(rows, dtype=np.int64), **_GZIP)
    for key, col in scalars.items():
        if any(v is None for v in col):
            raise ValueError(f"records differ in their keys ({key!r} is missing in some)")
        g.create_dataset(key, data=np.array(col), **_GZIP)
    for key, parts in arrays.items():
        a = g.create_group(key)
        offsets = np.concatenate([[0], np.cumsum([p.size for p in parts])]).astype(np.int64)
        a.create_dataset("values", data=np.concatenate(parts) if parts else np.zeros(0),
                         **_GZIP)
        a.create_dataset("offsets", data=offsets, **_GZIP)


def _write_summary(g: h5py.Group, table: pd.DataFrame) -> None:
    g.attrs["columns"] = json.dumps(list(table.columns))
    for key in table.columns:
        col = table[key]
        if col.dtype.kind in "fiub":
            g.create_dataset(key, data=col.to_numpy(), **_GZIP)
        else:
            g.attrs[f"json:{key}"] = json.dumps([None if v is None or v != v else v
                                                 for v in col.tolist()])
