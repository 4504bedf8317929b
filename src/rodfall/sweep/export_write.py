"""Writing a campaign export: :func:`export_campaign` (``rodfall sweep export``).

The layout and what is kept are described in :mod:`rodfall.sweep.export`; the reader is
:mod:`.export_read`.
"""

from __future__ import annotations

import json
import os
import time
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from pathlib import Path
from typing import TYPE_CHECKING, Any

import h5py
import numpy as np

from .._version import __version__
from ..checkpoint import EXPORT_ENDS, end_bytes
from ..methods import ALGORITHM_VERSIONS
from .campaign import Campaign, run_condition, select_view, summary_row, summary_table
from .condition import Condition, same_value
from .export_read import (
    EXPORT_FORMAT,
    EXPORT_VERSION,
    RECORD_ARRAYS,
    THIN_POINTS,
    ExportedCampaign,
    thin_indices,
    unique_conditions,
    version_summary,
)
from .plan import canonical_json
from .select import Selection
from .storage import COST_FIELDS, run_path

if TYPE_CHECKING:
    import pandas as pd

__all__ = ["ExportReport", "Needs", "export_campaign", "part_note"]

_GZIP = {"compression": "gzip", "compression_opts": 9, "shuffle": True}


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
    #: finished runs whose end (checkpoint) the export keeps, to be continued from
    ends: int = 0
    #: planned conditions the export holds no runs of, where it holds complete ones only
    left_out: int = 0
    #: which part of its campaign each incomplete source holds (:func:`part_note`)
    notes: list[str] = field(default_factory=list)


def _source(path: str | Path) -> Any:
    from .load import load_campaign

    return load_campaign(path)


#: What the figures need of an export: ``needs(conditions held) -> (trajectory
#: conditions, full-record conditions)``; :func:`rodfall.figures.export_needs` is one.
Needs = Callable[[Sequence[Condition]], tuple[list[Any], list[Any]]]


def export_campaign(sources: Sequence[str | Path] | str | Path, out: str | Path, *,
                    trajectories: int = 0, full_records: bool = False,
                    name: str | None = None, complete_only: bool = False,
                    select: Selection | None = None,
                    needs: Needs | None = None) -> ExportReport:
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
    complete_only : bool
        Export the runs of complete conditions only (every planned realization done), for
        a campaign still running: the other conditions' runs are listed as planned and
        not done, and the manifest's ``complete_only`` says how many planned conditions
        the export holds no runs of, so it never compares or plots a condition on part
        of its ensemble. A run one source lists as not done and a later one finished
        (a campaign's rest exported beside such an export) counts as done, the later
        source's.
    select : Selection, optional
        Export only the runs a ``--where`` / ``--shard`` selection picks of each source
        (:mod:`.select`).
    needs : callable, optional
        What the figures draw, kept exactly: ``needs(conditions) -> (trajectory
        conditions, full-record conditions)`` among the conditions exported (the first
        stored trajectory of each of the former is kept, and every record of the latter
        unthinned). ``rodfall sweep export`` passes :func:`rodfall.figures.export_needs`,
        so that the figures draw from the export as from the directory; None keeps
        neither (the sweep knows nothing of the figures).

    Sources holding parts of one campaign (run with ``--where`` / ``--shard`` into
    separate directories) combine: a condition's finished runs are gathered from every
    source by run id (the same run id is the same file), and its summary row is made
    from them all (which needs the full records: a condition split over exports with
    thinned records is refused, naming it). The report's ``notes`` say which part of its
    campaign each incomplete source holds.
    """
    if isinstance(sources, (str, Path)):
        sources = [sources]
    if not sources:
        raise ValueError("nothing to export: give at least one campaign directory or export")
    campaigns = [_source(s) for s in sources]
    notes = [note for src in campaigns if (note := part_note(src))]
    if select:
        campaigns = [select_view(src, select) for src in campaigns]
    # per source, its conditions exported (all with finished runs, or the complete ones)
    chosen = [_exported_conditions(src, complete_only) for src in campaigns]
    # partial: some condition left out now, or by an export given as a source
    partial = complete_only or any((getattr(src, "manifest", None) or {}).get("complete_only")
                                   for src in campaigns if isinstance(src, ExportedCampaign))
    if complete_only:
        _refuse_shared_conditions(campaigns)
    table = _run_table(campaigns, chosen)
    conditions = unique_conditions([c for kept in chosen for c in kept])
    # complete only (asked for, or what a partial export combined with others gives): the
    # planned conditions it holds no runs of; an export holding part of an ensemble is not
    held = set(conditions)
    only_complete = partial and all(r["done"] for r, key in zip(table.runs, table.keys,
                                                                strict=True) if key in held)
    left_out = len(set(table.by_condition) - held) if only_complete else 0
    traj_conds, full_conds = needs(conditions) if needs is not None else ([], [])
    out = Path(out)
    out.parent.mkdir(parents=True, exist_ok=True)
    tmp = out.with_name(f".{out.name}.{os.getpid()}.tmp")
    try:
        with h5py.File(tmp, "w") as f:
            body = _write_conditions(f, campaigns, chosen, table, trajectories, full_records,
                                     traj_conds, full_conds)
            counts = {"planned": len(table.runs), "done": sum(r["done"] for r in table.runs),
                      "records": body.records, "ends": body.ends,
                      "conditions": len(conditions),
                      "trajectories": body.trajectories, "thinned_records": body.thinned}
            parts = table.parts
            manifest = {
                "name": name or "+".join(str(p["name"]) for p in parts),
                "spec_hash": parts[0]["spec_hash"] if len(parts) == 1 else
                _hash([p["spec_hash"] for p in parts]),
                "rodfall_version": __version__,
                "installed_algorithm_versions": dict(ALGORITHM_VERSIONS),
                "algorithm_versions": version_summary((r["run_method"], r["algorithm_version"])
                                                for r in table.runs if r["done"]),
                "counts": counts,
                "parts": parts,
                "trajectories": {"per_condition": trajectories,
                                 "figure_conditions": [_plain_condition(c)
                                                       for c in traj_conds]},
                "complete_only": {"conditions_left_out": left_out}
                if only_complete and (complete_only or left_out) else None,
                "records": {"thin_points": THIN_POINTS, "full_records": full_records,
                            "full_conditions": [_plain_condition(c) for c in full_conds]},
                **({"select": select.to_dict()} if select else {}),
            }
            f.attrs["format"] = EXPORT_FORMAT
            f.attrs["format_version"] = EXPORT_VERSION
            f.attrs["rodfall_version"] = __version__
            f.attrs["created"] = time.strftime("%Y-%m-%dT%H:%M:%S%z")
            f.attrs["manifest"] = json.dumps(manifest, sort_keys=True)
        os.replace(tmp, out)
    finally:
        tmp.unlink(missing_ok=True)
    if body.left_domain:
        notes.append(f"{body.left_domain} condition(s) hold runs that left the contact's "
                     f"domain: the summary's frac_left_domain and max_overlap say how many "
                     f"and how deep; their observables are read from the other runs")
    return ExportReport(out, out.stat().st_size, len(table.parts), len(table.runs),
                        body.records, len(conditions), body.trajectories, body.thinned,
                        body.ends, left_out, notes)


def part_note(src: Any) -> str:
    """Which part of its campaign ``src`` holds, when not all of it is done: the runs and
    conditions done, and the selections its sessions ran (``--where``, ``--shard``);
    empty for a complete source."""
    s = src.status()
    if s["done"] >= s["planned"]:
        return ""
    done = [r for r in src.runs() if r["done"]]
    conditions = {run_condition(r, src.axes) for r in done}
    complete = sum(1 for c in conditions if all(r["done"] for r in src.runs(c)))
    manifest = getattr(src, "manifest", None) or {}
    ran = list(dict.fromkeys(str(Selection.from_dict(x["select"]))
                             for x in manifest.get("sessions", []) if x.get("select")))
    return (f"{src.out} holds part of the campaign {src.name!r}: {s['done']} of "
            f"{s['planned']} runs done, in {len(conditions)} of "
            f"{len(src.planned_conditions())} conditions ({complete} complete)"
            + (f"; run there: {'; '.join(ran)}" if ran else ""))


@dataclass
class _RunTable:
    """Every source's planned runs as the export's ``/runs`` rows."""

    parts: list[dict[str, Any]] = field(default_factory=list)
    runs: list[dict[str, Any]] = field(default_factory=list)
    keys: list[Condition] = field(default_factory=list)  # each row's condition
    index: dict[str, int] = field(default_factory=dict)  # run id -> row
    by_condition: dict[Condition, tuple[int, set[str]]] = field(default_factory=dict)


def _run_table(campaigns: list[Any], chosen: list[list[Condition]]) -> _RunTable:
    """The planned runs of all sources, each once (done if any source finished it in a
    condition it exports); parts planning one condition with different runs refused."""
    t = _RunTable()
    for src, kept in zip(campaigns, chosen, strict=True):
        kept_set = set(kept)
        exported = isinstance(src, ExportedCampaign)
        base = len(t.parts)
        t.parts.extend(src.parts if exported else [_part_info(src)])
        infos = None if exported else src.run_infos()
        for r in (src._runs if exported else src.runs()):
            key = run_condition(r, src.axes)
            part = base + (r["part"] if exported else 0)
            prev = t.by_condition.setdefault(key, (part, set()))
            if prev[0] != part and r["run_id"] not in prev[1] and r["run_id"] not in t.index:
                raise ValueError(
                    f"two parts plan the condition {key.label(sep=', ')} with different runs "
                    f"(parts {t.parts[prev[0]]['name']!r} and {t.parts[part]['name']!r}); "
                    f"export them separately")
            done = bool(r["done"]) and key in kept_set  # an incomplete condition: not done
            i = t.index.get(r["run_id"])
            if i is not None and (t.runs[i]["done"] or not done):
                continue
            # (i set: an earlier source lists this run as not done and this one finished
            # it, e.g. another part of the campaign, or its rest: its row wins)
            prev[1].add(r["run_id"])
            if r["done"] != done:
                r = {**r, "done": False}
            row = _run_row(r, part, src.axes, infos) if infos is not None else {**r, "part": part}
            if i is None:
                t.index[r["run_id"]] = len(t.runs)
                t.runs.append(row)
                t.keys.append(key)
            else:
                t.runs[i] = row
    return t


def _run_row(r: dict[str, Any], part: int, axes: tuple[str, ...],
             infos: dict[str, dict[str, Any]]) -> dict[str, Any]:
    info = infos.get(r["run_id"], {})
    return {**{k: r[k] for k in ("run_id", "l", "rho_l2", "mu", *axes, "realization", "seed",
                                 "done")},
            "part": part, "run_method": info.get("method", ""),
            "algorithm_version": info.get("algorithm_version", 0),
            "rodfall_version": info.get("rodfall_version", ""),
            **{k: info.get(k, v) for k, v in COST_FIELDS.items()}}


@dataclass
class _Written:
    records: int = 0
    trajectories: int = 0
    thinned: int = 0
    ends: int = 0
    left_domain: int = 0  # conditions with runs that left the contact's domain


def _gather(campaigns: list[Any], chosen: list[list[Condition]]
            ) -> dict[Condition, list[tuple[Any, list[dict[str, Any]]]]]:
    """Per exported condition (in the sources' order), the sources holding finished runs
    of it with the records of those runs no earlier source gave."""
    found: dict[Condition, list[tuple[Any, list[dict[str, Any]]]]] = {}
    seen: dict[Condition, set[str]] = {}
    for src, kept in zip(campaigns, chosen, strict=True):
        for c in kept:
            have = seen.setdefault(c, set())
            ids = {r["run_id"] for r in src.runs(c) if r["done"]}
            if ids <= have:
                continue
            recs = [rec for rec in src.records(c) if rec["run_id"] not in have]
            have.update(rec["run_id"] for rec in recs)
            found.setdefault(c, []).append((src, recs))
    return found


def _summary_of(c: Condition, held: list[tuple[Any, list[dict[str, Any]]]],
                records: list[dict[str, Any]], axes: tuple[str, ...]) -> pd.DataFrame:
    """The summary row of ``c``: its one source's (an export's stored row), or made from
    the records of all its sources (full records needed)."""
    src = held[0][0]
    if len(held) == 1 and isinstance(src, ExportedCampaign):
        return _rows_of(src.summary(), c)
    if len(held) > 1 and any(rec.get("vbar_y_thinned") for rec in records):
        raise ValueError(
            f"the condition {c.label(sep=', ')} has finished runs in several sources, and "
            f"some of its records are thinned (an export without --full-records): export "
            f"the directories together, or the parts with --full-records")
    return summary_table([summary_row(c, records, src.spec.realizations)], axes)


def _write_conditions(f: h5py.File, campaigns: list[Any], chosen: list[list[Condition]],
                      table: _RunTable, trajectories: int, full_records: bool,
                      traj_conds: list[Condition], full_conds: list[Condition]) -> _Written:
    """Write ``/trajectories``, ``/runs``, ``/records`` and ``/summary``."""
    axes = tuple(dict.fromkeys(k for src in campaigns for k in src.axes))
    tg = f.create_group("trajectories")
    ends: dict[str, bytes] = {}
    written = _Written()
    summary_rows: list[pd.DataFrame] = []
    scalars: dict[str, list[Any]] = {}
    arrays: dict[str, list[np.ndarray]] = {k: [] for k in RECORD_ARRAYS}
    record_rows: list[int] = []
    for c, held in _gather(campaigns, chosen).items():
        recs = sorted((rec for _, part in held for rec in part),
                      key=lambda rec: table.runs[table.index[rec["run_id"]]]["realization"])
        summary_rows.append(_summary_of(c, held, recs, axes))
        full = full_records or any(_same_cond(c, x) for x in full_conds)
        for rec in recs:
            written.thinned += _add_record(rec, full, scalars, arrays)
            record_rows.append(table.index[rec["run_id"]])
        n = trajectories + (1 if any(_same_cond(c, x) for x in traj_conds) else 0)
        stored: set[str] = set()
        for src, _ in held:
            if len(stored) >= n:
                break
            for tr, rid in zip(src.trajectories(c, n=n), _done_ids(src, c), strict=False):
                if rid not in stored and len(stored) < n:
                    tr.to_group(tg.create_group(rid))
                    stored.add(rid)
        written.trajectories += len(stored)
        for src, part in held:
            ends.update(_run_ends(src, [rec["run_id"] for rec in part]))
    written.records = len(record_rows)
    written.ends = len(ends)
    _write_ends(f.create_group(EXPORT_ENDS), ends)
    _write_runs(f.create_group("runs"), table.runs, axes)
    _write_records(f.create_group("records"), record_rows, scalars, arrays)
    summary = _concat(summary_rows, axes)
    _write_summary(f.create_group("summary"), summary)
    written.left_domain = int((summary["n_left_domain"].fillna(0) > 0).sum())
    return written


def _run_ends(src: Any, run_ids: list[str]) -> dict[str, bytes]:
    """Each run's end (:func:`rodfall.checkpoint.end_bytes`: its checkpoint and what
    continuing it needs), from its run file or the source export (one of format 1 keeps
    none; a run file written before checkpoints gives its end without one)."""
    if isinstance(src, ExportedCampaign):
        return src.run_ends([rid for rid in run_ids if rid in src.ends])
    ends = {}
    for rid in run_ids:
        with h5py.File(run_path(src.out, rid), "r") as f:
            ends[rid] = end_bytes(f)
    return ends


def _write_ends(g: h5py.Group, ends: dict[str, bytes]) -> None:
    """``run_id`` and the ends concatenated (``data/values``, ``data/offsets``)."""
    ids = list(ends)
    data = np.array([rid.encode("ascii") for rid in ids] or [b""])
    g.create_dataset("run_id", data=data[:len(ids)], **_GZIP)
    blobs = [np.frombuffer(ends[rid], np.uint8) for rid in ids]
    offsets = np.concatenate([[0], np.cumsum([b.size for b in blobs])]).astype(np.int64)
    d = g.create_group("data")
    d.create_dataset("values", data=np.concatenate(blobs) if blobs else np.zeros(0, np.uint8),
                     compression="gzip", compression_opts=9)
    d.create_dataset("offsets", data=offsets, **_GZIP)


def _exported_conditions(src: Any, complete_only: bool) -> list[Condition]:
    """The conditions of ``src`` with finished runs, or (``complete_only``) those whose
    every planned run is done with the installed algorithm (a failed or stale run leaves
    its condition out too; runs kept with ``--keep-stale`` count), in ``src``'s order."""
    if not complete_only:
        return list(src.conditions())
    undone = {run_condition(r, src.axes) for r in src.runs() if not r["done"]}
    # a stale run (another algorithm version, not kept with --keep-stale) is not done
    undone |= {run_condition(r, src.axes) for r in src.stale() if not r["kept"]}
    return [c for c in src.conditions() if c not in undone]


def _refuse_shared_conditions(campaigns: list[Any]) -> None:
    """``complete_only`` decides per source: a condition two sources finished runs of (an
    export and the directory that went on running) could be complete in one and not the
    other. (A part's export lists its rest's runs as planned only: not shared.)"""
    seen: dict[Condition, int] = {}
    for i, src in enumerate(campaigns):
        for c in {run_condition(r, src.axes) for r in src.runs() if r["done"]}:
            if seen.setdefault(c, i) != i:
                raise ValueError(
                    f"--complete-only: the condition {c.label(sep=', ')} is in two sources "
                    f"({campaigns[seen[c]].out} and {src.out}); export the newer one alone")


def _hash(items: list[str]) -> str:
    import hashlib

    return hashlib.sha256(canonical_json({"parts": items}).encode()).hexdigest()[:16]


def _plain_condition(c: Any) -> list[Any]:
    """A condition as JSON: ``[l, rho_l2, mu]``, then ``{axis: value}`` if it has others."""
    c = Condition(*c) if not isinstance(c, Condition) else c
    return [c.l, c.rho_l2, c.mu, *([dict(c.axes)] if c.axes else [])]


def _same_cond(a: Any, b: Any) -> bool:
    a = a if isinstance(a, Condition) else Condition(*a)
    return bool(a.matches(b))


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
    values = {k: np.asarray(rec[k], dtype=float) for k in RECORD_ARRAYS}
    if not full and not thinned and values["vbar_y"].size > THIN_POINTS:
        keep = thin_indices(values["vbar_y"].size)
        values["vbar_y"], values["t_coarse"] = values["vbar_y"][keep], values["t_coarse"][keep]
        thinned = True
    for k in RECORD_ARRAYS:
        arrays[k].append(values[k])
    n = len(arrays["C"]) - 1  # records before this one
    skip = {*RECORD_ARRAYS, "seed", "run_id", "realization", "mu"}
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
                "method", "algorithm_version", "rodfall_version", "axes", *COST_FIELDS):
        # the dataset "method" is the method a run was made with (a run dict's
        # "run_method"; its "method", where an axis, is in "axes")
        values = [r.get("run_method" if key == "method" else key, COST_FIELDS.get(key))
                  for r in runs]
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
