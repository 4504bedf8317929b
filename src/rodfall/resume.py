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
import math
import os

import numpy as np

from . import engine as _engine
from .checkpoint import field_digest, restore
from .methods import algorithm_version
from .obstacles import ObstacleField
from .params import ParameterError, State, is_real
from .trajectory import COLUMNS, FORMAT_VERSION, Trajectory

__all__ = ["ResumeError", "resume"]


class ResumeError(ValueError):
    """A run that cannot be continued (the message says why)."""


def _format_of(path: str | os.PathLike[str]) -> str:
    """What a run file says of its format (for the message of one without checkpoint)."""
    import h5py

    with h5py.File(path, "r") as f:
        return (f"run file format {int(f.attrs.get('format_version', 1))}, rodfall "
                f"{f.attrs.get('rodfall_version', '?')}")


def resume(run: Trajectory | str | os.PathLike[str], T: float,
           obstacles: np.ndarray | None = None, *, progress: bool = False,
           checkpoint: str | os.PathLike[str] | None = None,
           checkpoint_every: float = _engine.CHECKPOINT_EVERY) -> Trajectory:
    """Continue a run to ``T``: the whole run from ``t = 0``, equal to one run to ``T``.

    Parameters
    ----------
    run : Trajectory or path
        A run (``simulate``'s result) or its run file (``Trajectory.save``,
        ``rodfall run --out``, a campaign's run file, a periodic checkpoint's file).
    T : float
        The new end; not shorter than the run's (for a periodic checkpoint's file of a
        run still going, not before where it stopped).
    obstacles : ndarray, shape (N, 2), optional
        The run's own obstacles, for a run on obstacles the user gave (refused unless
        equal to the run's, to the last bit).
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
    traj = run if isinstance(run, Trajectory) else Trajectory.load(run)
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
