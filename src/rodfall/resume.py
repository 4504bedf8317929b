"""`resume`: continue a run to a longer ``T``, to the last bit the run of that ``T``.

A run is deterministic, so a continued run can be the same run: :func:`resume` puts the
kernel's arrays of the run's :class:`~rodfall.checkpoint.Checkpoint` back (the rod's
state with its compensated sums and axis reference, the trap timer, the counters, the
neighbour lists and the mode the driver was in, the Cundall-Strack springs, the fast
method's contacts) into a run set up as :func:`rodfall.simulate` sets it up, and drives
the kernels on with the chunk boundaries where one run to the new ``T`` has them. The
last jump of free flight, which the shorter run cut at its end, is redone from the
state before it (the checkpoint's anchor), with the samples after it.
"""

from __future__ import annotations

import dataclasses
import json
import math
import os
from typing import Any

import h5py
import numpy as np

from . import engine as _engine
from .checkpoint import (
    EXPORT_ENDS,
    EXPORT_FORMAT,
    Checkpoint,
    field_digest,
    read_end,
    read_ends,
    restore,
)
from .methods import algorithm_version
from .obstacles import ObstacleField
from .params import ParameterError, Params, State, is_real
from .trajectory import COLUMNS, FORMAT_VERSION, Trajectory

__all__ = ["ResumeError", "exported_run", "is_export", "load_run", "resume"]


class ResumeError(ValueError):
    """A run that cannot be continued (the message says why)."""


def _format_of(path: str | os.PathLike[str]) -> str:
    """What a run file says of its format (for the message of one without checkpoint)."""
    import h5py

    with h5py.File(path, "r") as f:
        return (f"run file format {int(f.attrs.get('format_version', 1))}, rodfall "
                f"{f.attrs.get('rodfall_version', '?')}")


def load_run(path: str | os.PathLike[str]) -> Trajectory:
    """A run file as :func:`resume` continues it: at the run's own ``sample_dt``.

    A campaign's run file keeps every ``k``-th sample (its ``store_dt``) and the record
    of the run at ``sample_dt``; here its samples are put on the ``sample_dt`` grid, the
    others NaN, but for those an extendable campaign's file keeps too (group ``fine``:
    every ``theta``, and ``y`` on the record's coarse grid). Any other run file is
    :meth:`Trajectory.load`'s.
    """
    stored = Trajectory.load(path)
    with h5py.File(path, "r") as f:
        if "record" not in f or "sample_dt" not in f["record"].attrs:
            return stored
        sample_dt = float(f["record"].attrs["sample_dt"])
        k = round(stored.sample_dt / sample_dt)
        if k <= 1:
            return stored
        n = int(f["record"].attrs["n_samples"])
        fine = {key: f["fine"][key][()] for key in f["fine"]} if "fine" in f else {}
    full: dict[str, Any] = {}
    for col in (*COLUMNS, "n_contacts"):
        values = getattr(stored, col)
        full[col] = np.zeros(n, values.dtype) if col == "n_contacts" else np.full(n, np.nan)
        full[col][::k] = values
    if fine:
        full["theta"] = fine["theta"]
        full["y"][fine["y_index"]] = fine["y"]
    return dataclasses.replace(stored, t=np.arange(n) * sample_dt, sample_dt=sample_dt,
                               **full)


def is_export(path: str | os.PathLike[str]) -> bool:
    """Whether ``path`` is a campaign export (``rodfall sweep export``), not a run file."""
    try:
        with h5py.File(path, "r") as f:
            return bool(f.attrs.get("format") == EXPORT_FORMAT)
    except OSError:
        return False


def exported_run(export: str | os.PathLike[str], run_id: str) -> Trajectory:
    """The run ``run_id`` of a campaign export, as far as the export keeps it: its
    parameters, seed, outcome, ``final_state``, ``stats`` and checkpoint, and NaN samples
    (an export keeps none of them; the samples' grid is the run's ``sample_dt``).

    :func:`resume` continues it: the samples after the export's end are the one run's.

    Raises
    ------
    ResumeError
        The export keeps no end of that run (an export of format 1, made before exports
        kept them; a run not in it or not finished).
    """
    with h5py.File(export, "r") as f:
        if f.attrs.get("format") != EXPORT_FORMAT:
            raise ResumeError(f"{export} is not a campaign export")
        version = int(f.attrs.get("format_version", 1))
        if EXPORT_ENDS not in f:
            raise ResumeError(
                f"{export} keeps no run ends (export format {version}, written by rodfall "
                f"{f.attrs.get('rodfall_version', '?')}, before exports kept each run's "
                f"checkpoint): its runs cannot be continued from it; resume the campaign's "
                f"run files instead, or export it again from them")
        ends = read_ends(f, [run_id])
        if not ends:
            ids = {i.decode() for i in f["runs"]["run_id"][()]}
            why = "is not finished there" if run_id in ids else "is not one of its runs"
            raise ResumeError(f"{export}: the run {run_id!r} {why} "
                              f"({len(f[EXPORT_ENDS]['run_id'])} runs can be continued; "
                              f"rodfall.sweep.load_campaign(export).runs() lists them)")
    a, final_state, c = read_end(ends[run_id])
    sample_dt = float(a["sample_dt"])
    n = int(c.kernel["state"][0]["next_sample"]) if c and c.kernel else int(a["n_samples"])
    nan = np.full(n, np.nan)
    seed = int(a["seed"])
    return Trajectory(
        t=np.arange(n) * sample_dt, **{col: nan.copy() for col in COLUMNS},
        n_contacts=np.zeros(n, dtype=np.int32), trapped=bool(a["trapped"]),
        t_trap=float(a["t_trap"]), y_trap=float(a["y_trap"]),
        params=Params.from_dict(json.loads(str(a["params"]))),
        seed=None if seed < 0 else seed, sample_dt=sample_dt,
        t_end=float(a["t_end"]),
        final_state=final_state, stats=json.loads(str(a["stats"])),
        version=str(a["rodfall_version"]),
        algorithm_version=int(a.get("algorithm_version", 0)),
        outcome=str(a.get("outcome", "")), checkpoint=c)


def _refuse_another_make(traj: Trajectory, c: Checkpoint, name: str, method: str,
                         obstacles: np.ndarray | None) -> None:
    """ResumeError where the run was made otherwise than this rodfall continues it:
    another algorithm version or chunk length, or obstacles not given again or other."""
    if traj.algorithm_version != algorithm_version(method):
        raise ResumeError(
            f"{name} was made with algorithm version {traj.algorithm_version} of the "
            f"{method} method, this rodfall has version {algorithm_version(method)}: the "
            f"continued run would mix two algorithms; simulate it again")
    if c.chunk_steps != _engine.CHUNK_STEPS:
        raise ResumeError(f"{name} was made with chunks of {c.chunk_steps} steps, this "
                          f"engine's are {_engine.CHUNK_STEPS}: it cannot be continued "
                          f"exactly")
    if obstacles is not None:
        given = field_digest(ObstacleField(np.asarray(obstacles, dtype=float),
                                           traj.params.box).xy)
        if given != c.field_digest:
            raise ResumeError(f"obstacles: they differ from {name}'s ({len(obstacles)} "
                              f"given, digest {given[:12]}, the run's {c.field_digest[:12]}"
                              f"; {traj.stats.get('n_obstacles', '?')} obstacles)")
    elif c.field_from == "obstacles":
        raise ResumeError(f"{name} ran on obstacles that were given, not drawn from its "
                          f"seed: pass them again (obstacles=...)")


def resume(run: Trajectory | str | os.PathLike[str], T: float,
           obstacles: np.ndarray | None = None, *, run_id: str | None = None,
           progress: bool = False,
           checkpoint: str | os.PathLike[str] | None = None,
           checkpoint_every: float = _engine.CHECKPOINT_EVERY) -> Trajectory:
    """Continue a run to ``T``: the whole run from ``t = 0``, equal to one run to ``T``.

    Parameters
    ----------
    run : Trajectory or path
        A run (``simulate``'s result) or its run file (``Trajectory.save``,
        ``rodfall run --out``, a campaign's run file, a periodic checkpoint's file), or a
        campaign export (``rodfall sweep export``) with ``run_id``. A campaign's run file
        is continued at the run's own ``sample_dt`` (:func:`load_run`): the samples
        before its end that the file does not keep are NaN in the result.
    T : float
        The new end; not shorter than the run's (for a periodic checkpoint's file of a
        run still going, not before where it stopped).
    obstacles : ndarray, shape (N, 2), optional
        The run's own obstacles, for a run on obstacles the user gave (refused unless
        equal to the run's, to the last bit).
    run_id : str, optional
        With an export: which of its runs (:func:`exported_run`); the samples before the
        export's end are NaN in the result (the export keeps none), the rest as one run.
    progress, checkpoint, checkpoint_every
        As in :func:`rodfall.simulate` (``checkpoint``: a run file that holds the run so
        far while it goes, and the whole run at the end).

    Returns
    -------
    Trajectory
        Equal to ``simulate`` of the same parameters, seed (or obstacles and start),
        ``sample_dt`` and method to ``T`` in one go: every sample, ``final_state``,
        ``trapped``, ``t_trap``, ``y_trap`` and the counters in ``stats``;
        ``wall_seconds`` and ``cpu_seconds`` add the run's own. A run that trapped is
        returned as it was (a longer run traps there too).

    Raises
    ------
    ResumeError
        A run without a checkpoint (a file of run file format 1), one that left the
        contact's domain, whose ``T`` was off its sample grid, made with another
        algorithm version or chunk length, or whose obstacles are not given or differ.
    ParameterError
        ``T`` shorter than the run's, or not a multiple of ``dt``.
    """
    name = "the run" if isinstance(run, Trajectory) else str(run)
    if run_id is not None or (not isinstance(run, Trajectory) and is_export(run)):
        if isinstance(run, Trajectory) or run_id is None:
            raise ResumeError(f"{name}: run_id goes with a campaign export, and an export "
                              f"needs one (which run to continue)")
        traj, name = exported_run(run, run_id), f"{run}:{run_id}"
        run = traj  # (a run file written before checkpoints: "written before checkpoints")
    else:
        traj = run if isinstance(run, Trajectory) else load_run(run)
    c = traj.checkpoint
    if c is None:
        what = "written before checkpoints" if isinstance(run, Trajectory) else _format_of(run)
        raise ResumeError(f"{name} carries no checkpoint ({what}; checkpoints came with "
                          f"run file format {FORMAT_VERSION}): it loads, but cannot be "
                          f"resumed; simulate it again to the longer T")
    if not is_real(T) or not math.isfinite(T) or T <= 0:
        raise ParameterError(f"T must be a finite real number > 0, got {T!r}")
    T = float(T)
    dt = traj.params.dt
    run_T = traj.t_end if traj.partial else c.T
    if round(T / dt) < round(run_T / dt):
        which = (f"stopped at t = {run_T:g}" if traj.partial else f"ran to T = {run_T:g}")
        raise ParameterError(f"T = {T:g} is shorter than the run's: {name} {which}; a "
                             f"resumed run goes on from there (cut the samples instead)")
    if traj.trapped:  # a run that trapped stays what it was
        return dataclasses.replace(traj, checkpoint=dataclasses.replace(c, T=max(T, c.T)))
    if getattr(traj, "outcome", None) == "left_domain":
        raise ResumeError(f"{name} left the contact's domain at t = {traj.t_end:g}: there "
                          f"is nothing to continue")
    if not c.kernel:
        raise ResumeError(
            f"{name} ran to T = {c.T:g}, not a multiple of its sample_dt = "
            f"{traj.sample_dt:g}: its last steps were cut to that end, so it cannot be "
            f"continued exactly; simulate it again to the longer T")
    method = str(traj.stats.get("method", ""))
    _refuse_another_make(traj, c, name, method, obstacles)

    stats = traj.stats
    prepared = _engine.prepare_run(
        traj.params, traj.seed, obstacles if c.field_from == "obstacles" else None,
        State(*(float(v) for v in c.start)) if c.start_from == "state" else None, T,
        traj.sample_dt, method, float(stats["vx_std"]), float(stats["omega_std"]))  # type: ignore[arg-type]
    if field_digest(prepared.field.xy) != c.field_digest or not np.array_equal(
            np.array(prepared.state.as_tuple()), c.start):
        raise ResumeError(f"{name}'s field or start, drawn again from seed {traj.seed}, "
                          f"differ from the run's: this rodfall draws them otherwise")
    ws = prepared.ws
    restore(ws, c.kernel)
    n = int(ws.state[0]["next_sample"])
    if n > len(traj) or n > ws.n_samples:
        raise ResumeError(f"{name}: its checkpoint is at sample {n}, the run has "
                          f"{len(traj)}: damaged")
    for j, column in enumerate(COLUMNS):
        ws.out[:n, j] = getattr(traj, column)[:n]
    ws.out_nc[:n] = traj.n_contacts[:n]
    prepared.seconds = (float(stats.get("wall_seconds", 0.0)),
                        float(stats.get("cpu_seconds", 0.0)))
    return _engine.run_to_end(prepared, progress, checkpoint, checkpoint_every)
