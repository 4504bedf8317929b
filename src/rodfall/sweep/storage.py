"""A campaign directory on disk.

::

    DIR/manifest.json        spec, planned runs, cut conditions, failures, sessions
    DIR/runs/<run_id>.h5     one finished run (DESIGN §5), named by its state-point hash
    DIR/failed/<run_id>.json a run that raised: error and traceback (removed on success)
    DIR/summary.csv, DIR/summary.parquet   one row per condition (``rodfall analyze``)

A run file is the :class:`~rodfall.Trajectory` file (decimated to ``store_dt``) plus the
attributes ``run_id`` and ``state_point`` and a group ``/record`` holding
:func:`rodfall.analysis.run_record` of the full-resolution trajectory (scalars as
attributes, arrays as datasets). It is written under a temporary name starting with
``.`` (``.<run_id>.<host>.<pid>.part.h5``), flushed to disk, and renamed into place, so
only a complete file ever carries the name ``<run_id>.h5``; readers look at nothing else.
"""

from __future__ import annotations

import errno
import json
import math
import os
import re
import socket
import time
from collections.abc import Iterable, Iterator
from contextlib import contextmanager, suppress
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from ..trajectory import Trajectory, write_compressed

__all__ = [
    "FORMAT_VERSION", "STORAGE_ERRNOS", "CampaignBusyError", "atomic_write_text",
    "campaign_lock", "finished_ids", "is_finished", "read_failures", "read_manifest",
    "read_record", "remove_stale_temp", "run_info", "run_path", "storage_errno",
    "temp_files", "write_failure", "write_manifest", "write_run",
]

MANIFEST = "manifest.json"
RUNS = "runs"
FAILED = "failed"
SUMMARY_CSV = "summary.csv"
SUMMARY_PARQUET = "summary.parquet"
LOCK = ".lock"
#: Version of the directory layout and manifest this rodfall writes and reads; a
#: directory written by a newer one is refused (its meaning may have changed).
FORMAT_VERSION = 1
RUN_FILE = re.compile(r"^(?P<id>[0-9a-f]{32})\.h5$")
#: Temporary names: ours, and Trajectory.save's own ``.<name>.tmp<pid>`` around it.
TEMP_FILE = re.compile(r"^\.+(?P<id>[0-9a-f]{32})\.(?P<host>[A-Za-z0-9-]*)\.(?P<pid>\d+)\.")


#: Errors of writing a run file after which every further run would fail too: the disk
#: (or quota) is full, the file system is read-only, the directory may not be written.
#: A campaign stops at the first of them (:func:`~.execute.run_campaign`).
STORAGE_ERRNOS = frozenset({errno.ENOSPC, errno.EDQUOT, errno.EROFS, errno.EACCES,
                            errno.EPERM})
_ERRNO_IN_MESSAGE = re.compile(r"errno = (\d+)")


def storage_errno(exc: BaseException) -> int:
    """The errno of an :class:`OSError` (0 if none): its ``errno``, else the
    ``errno = N`` that h5py puts in the messages of HDF5's failed writes."""
    if not isinstance(exc, OSError):
        return 0
    if exc.errno:
        return int(exc.errno)
    m = _ERRNO_IN_MESSAGE.search(str(exc))
    return int(m[1]) if m else 0


class CampaignBusyError(RuntimeError):
    """Another driver holds the campaign directory."""


def _host() -> str:
    return re.sub(r"[^A-Za-z0-9-]", "-", socket.gethostname())[:64]


def runs_dir(out: Path) -> Path:
    """The directory of a campaign's run files."""
    return Path(out) / RUNS


def run_path(out: Path, run_id: str) -> Path:
    return runs_dir(out) / f"{run_id}.h5"


def _fsync(path: Path) -> None:
    fd = os.open(path, os.O_RDONLY)
    try:
        os.fsync(fd)
    finally:
        os.close(fd)


def atomic_write_text(path: Path, text: str) -> None:
    """Write ``text`` to ``path`` through a temporary name and a rename."""
    path = Path(path)
    tmp = path.with_name(f".{path.name}.{_host()}.{os.getpid()}.tmp")
    try:
        with open(tmp, "w", encoding="utf-8") as f:
            f.write(text)
            f.flush()
            os.fsync(f.fileno())
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)


# -- run files --------------------------------------------------------------------------
def write_run(path: str | Path, trajectory: Trajectory, record: dict[str, Any],
              run_id: str, state_point: str,
              fine: dict[str, np.ndarray] | None = None) -> Path:
    """Write one finished run atomically to ``path`` (``runs/<run_id>.h5``); ``fine``:
    the group ``fine`` of an extendable campaign's run (:func:`.extend.fine_samples`)."""
    path = Path(path)
    tmp = path.with_name(f".{run_id}.{_host()}.{os.getpid()}.part.h5")
    try:
        with h5py.File(tmp, "w") as f:
            trajectory.to_group(f)
            f.attrs["run_id"] = run_id
            f.attrs["state_point"] = state_point
            g = f.create_group("record")
            for key, value in record.items():
                if isinstance(value, np.ndarray):
                    write_compressed(g, key, value)
                else:
                    g.attrs[key] = value
            if fine is not None:
                g = f.create_group("fine")
                for key, value in fine.items():
                    write_compressed(g, key, value)
        _fsync(tmp)
        os.replace(tmp, path)
    finally:
        tmp.unlink(missing_ok=True)
    return path


def plain_json(value: Any) -> Any:
    if isinstance(value, np.bool_):
        return bool(value)
    if isinstance(value, np.integer):
        return int(value)
    if isinstance(value, np.floating):
        return float(value)
    return value


def stored_record(record: dict[str, Any], seed: int, run_id: str,
                  left_domain: bool = False, max_overlap: float = math.nan) -> dict[str, Any]:
    """``record`` as :func:`read_record` reads it back from the run file :func:`write_run`
    writes it to (scalars as Python numbers, plus ``seed``, ``run_id``, and from the run
    ``left_domain`` and ``max_overlap``, in d)."""
    out = {key: value if isinstance(value, np.ndarray) else plain_json(value)
           for key, value in record.items()}
    out["seed"] = int(seed)
    out["run_id"] = str(run_id)
    out["left_domain"] = bool(left_domain)
    out["max_overlap"] = float(max_overlap)
    return out


def read_record(path: str | Path) -> dict[str, Any]:
    """The run record stored in a run file (see :func:`rodfall.analysis.run_record`), with
    the run's ``left_domain`` and ``max_overlap`` (its outcome and stats)."""
    with h5py.File(path, "r") as f:
        g = f["record"]
        record = {**g.attrs, **{key: g[key][()] for key in g}}
        return stored_record(record, f.attrs["seed"], f.attrs["run_id"], **_domain(f.attrs))


#: A run's cost as a run file's ``stats`` give it, and the value where they do not:
#: the integration's wall and CPU seconds and its integrated steps (files from before
#: ``cpu_seconds`` was recorded lack it; a paused or oversubscribed worker inflates the
#: wall only).
COST_FIELDS: dict[str, Any] = {"wall_seconds": math.nan, "cpu_seconds": math.nan,
                               "steps_integrated": -1}


def run_info(path: str | Path) -> dict[str, Any] | None:
    """What a run file says of itself, from its HDF5 attributes only (cheap: no dataset
    is read): ``run_id``, ``method``, ``algorithm_version`` (0 for files from before
    versions were recorded), ``rodfall_version``, and its cost (:data:`COST_FIELDS`:
    NaN, or -1 for the step count, where the file does not say). None when ``path`` is
    no complete run file (missing, not the final name, unreadable, truncated, or without
    its record)."""
    path = Path(path)
    if not (path.is_file() and RUN_FILE.match(path.name)):
        return None
    try:
        with h5py.File(path, "r") as f:
            if "record" not in f or "samples" not in f:
                return None
            a = f.attrs
            return {"run_id": str(a.get("run_id", "")), "method": str(a.get("method", "")),
                    "algorithm_version": int(a.get("algorithm_version", 0)),
                    "rodfall_version": str(a.get("rodfall_version", "")),
                    **_cost(a.get("stats", "{}")), **_domain(a)}
    except (OSError, KeyError, ValueError, TypeError):
        return None


def _cost(stats_json: Any) -> dict[str, Any]:
    """A run file's :data:`COST_FIELDS` from its ``stats`` attribute; the defaults where it
    does not say (a cost that cannot be read never makes a finished run look unfinished)."""
    try:
        stats = json.loads(stats_json)
        return {k: type(v)(stats.get(k, v)) for k, v in COST_FIELDS.items()}
    except (TypeError, ValueError, AttributeError):
        return dict(COST_FIELDS)


def _domain(attrs: Any) -> dict[str, Any]:
    """``left_domain`` (the run ended as ``outcome == "left_domain"``) and ``max_overlap``
    (in d; NaN where the file does not say: files of format 1) of a run file's attributes."""
    try:
        overlap = float(json.loads(attrs.get("stats", "{}")).get("max_overlap", math.nan))
    except (TypeError, ValueError, AttributeError):
        overlap = math.nan
    return {"left_domain": str(attrs.get("outcome", "")) == "left_domain",
            "max_overlap": overlap}


#: What :func:`cached_run_infos` keeps in a campaign directory.
INFO_CACHE = "run_infos.json"


def cached_run_infos(out: str | Path, run_ids: Iterable[str]) -> dict[str, dict[str, Any]]:
    """:func:`run_info` of each of ``run_ids`` (None-valued runs left out), read from
    ``out/run_infos.json`` where a run file's size and modification time are those the
    cache recorded, else from the file (a few ms each: the cache makes ``sweep status``
    and a resumed ``sweep run`` of a 14304-run campaign take seconds, not minutes).

    Run files are written once under their final name, and replaced only whole (a
    rerun), so size and modification time tell a changed file. The cache is rewritten
    atomically when something was read afresh; a cache that cannot be read or written
    (corrupt, a read-only directory) is ignored.
    """
    out = Path(out)
    cache_path = out / INFO_CACHE
    try:
        cache = json.loads(cache_path.read_text(encoding="utf-8"))
        if not isinstance(cache, dict):
            cache = {}
    except (OSError, ValueError):
        cache = {}
    infos: dict[str, dict[str, Any]] = {}
    fresh: dict[str, Any] = {}
    changed = False  # something read afresh (a run gone shows in the keys)
    directory = str(runs_dir(out))
    for rid in run_ids:
        path = os.path.join(directory, f"{rid}.h5")
        try:
            st = os.stat(path)
        except OSError:
            continue
        key = [st.st_size, st.st_mtime_ns]
        entry = cache.get(rid)
        if isinstance(entry, dict) and entry.get("file") == key and isinstance(
                entry.get("info"), dict) and "left_domain" in entry["info"]:
            info = entry["info"]
        else:
            info = run_info(Path(path))
            if info is None:  # not a complete run file: nothing to keep
                continue
            changed = True
        infos[rid] = info
        fresh[rid] = {"file": key, "info": info}
    if changed or fresh.keys() != cache.keys():
        with suppress(OSError):
            atomic_write_text(cache_path, json.dumps(fresh, sort_keys=True))
    return infos


def is_finished(path: str | Path, run_id: str | None = None) -> bool:
    """A complete run file: the final name, readable, with its record and ``run_id``."""
    info = run_info(path)
    return info is not None and (run_id is None or info["run_id"] == run_id)


def finished_ids(out: str | Path) -> set[str]:
    """Run ids with a file under the final name (not opened; see :func:`is_finished`)."""
    runs = Path(out) / RUNS
    if not runs.is_dir():
        return set()
    return {m["id"] for p in runs.iterdir() if (m := RUN_FILE.match(p.name))}


def temp_files(out: str | Path) -> list[Path]:
    runs = Path(out) / RUNS
    return sorted(p for p in runs.iterdir() if TEMP_FILE.match(p.name)) if runs.is_dir() else []


def _alive(pid: int) -> bool:
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except PermissionError:
        return True
    return True


def remove_stale_temp(out: str | Path) -> int:
    """Delete temporary files left by dead processes of this host; returns how many."""
    removed = 0
    host = _host()
    for p in temp_files(out):
        m = TEMP_FILE.match(p.name)
        if m and m["host"] == host and not _alive(int(m["pid"])):
            p.unlink(missing_ok=True)
            removed += 1
    return removed


# -- failures and manifest ----------------------------------------------------------------
def write_failure(out: str | Path, run_id: str, info: dict[str, Any]) -> None:
    folder = Path(out) / FAILED
    folder.mkdir(parents=True, exist_ok=True)
    atomic_write_text(folder / f"{run_id}.json", json.dumps(info, indent=1, sort_keys=True))


def clear_failure(out: str | Path, run_id: str) -> None:
    (Path(out) / FAILED / f"{run_id}.json").unlink(missing_ok=True)


def read_failures(out: str | Path) -> dict[str, dict[str, Any]]:
    folder = Path(out) / FAILED
    failures: dict[str, dict[str, Any]] = {}
    if folder.is_dir():
        for p in sorted(folder.glob("*.json")):
            if p.name.startswith("."):
                continue
            try:
                failures[p.stem] = json.loads(p.read_text(encoding="utf-8"))
            except (OSError, ValueError):
                continue
    return failures


def write_manifest(out: str | Path, manifest: dict[str, Any]) -> None:
    manifest = {**manifest, "updated": time.strftime("%Y-%m-%dT%H:%M:%S%z")}
    atomic_write_text(Path(out) / MANIFEST, json.dumps(manifest, indent=1, sort_keys=True))


def read_manifest(out: str | Path) -> dict[str, Any]:
    path = Path(out) / MANIFEST
    if not path.is_file():
        raise FileNotFoundError(f"{out} is not a campaign directory (no {MANIFEST})")
    try:
        data = json.loads(path.read_text(encoding="utf-8"))
    except (OSError, ValueError) as exc:
        raise ValueError(f"{path}: cannot read the campaign manifest: {exc}") from None
    if not isinstance(data, dict) or data.get("format") != "rodfall-campaign":
        raise ValueError(f"{path} is not a rodfall campaign manifest")
    version = data.get("format_version", 1)
    if not isinstance(version, int) or version > FORMAT_VERSION:
        from .._version import __version__

        raise ValueError(
            f"{out}: campaign format version {version!r} was written by a newer rodfall "
            f"({data.get('rodfall_version', '?')}); this rodfall ({__version__}) reads "
            f"format version {FORMAT_VERSION}: upgrade rodfall to use this directory")
    return data


@contextmanager
def campaign_lock(out: str | Path) -> Iterator[None]:
    """Exclusive lock on a campaign directory (released when the process dies)."""
    try:
        import fcntl
    except ImportError:  # not POSIX: no lock
        yield
        return
    with open(Path(out) / LOCK, "a+") as f:
        try:
            fcntl.flock(f.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            raise CampaignBusyError(f"another `rodfall sweep run` is using {out}") from None
        try:
            yield
        finally:
            fcntl.flock(f.fileno(), fcntl.LOCK_UN)
