"""Checkpoints: what continuing a run exactly needs, in memory and in its run file.

A run's kernel state between two kernel calls is packed in a few arrays (the rod's
state record, the counters, the neighbour lists, the friction springs, the fast
method's contacts, see :mod:`rodfall._kernels.workspace`); a :class:`Checkpoint` holds
a copy of them at one step of the run, with what rebuilds the rest (the start, where
the field came from and a digest of it). :func:`rodfall.resume` continues from it.

Which step: the end of a run that ran to its ``T`` would do, but for the last jump of
free flight, which the run cut at ``T`` where a longer run jumps on; the checkpoint is
then the state just before that jump (the *anchor*, ``step < T / dt``), and resuming
redoes the jump, and every sample after it, as the longer run does. A periodic
checkpoint of a run still going (``simulate(..., checkpoint=...)``) is taken between
two kernel chunks, where every run rebuilds its lists anyway.
"""

from __future__ import annotations

import hashlib
from dataclasses import dataclass, field
from typing import TYPE_CHECKING

import h5py
import numpy as np

if TYPE_CHECKING:
    from ._kernels.workspace import Workspace

#: Version of the checkpoint group's layout in run files.
CHECKPOINT_VERSION = 1

#: The workspace arrays a checkpoint copies, and the state field that says how many of
#: their first entries are in use (the rest is never read before it is written).
KERNEL_ARRAYS = {
    "far_x": "n_far", "far_y": "n_far", "far_id": "n_far",
    "near_x": "n_near", "near_y": "n_near", "near_id": "n_near", "near_touch": "n_near",
    "hist_id": "n_hist", "hist_xi": "n_hist", "hist_seen": "n_hist",
    "contacts": "n_con", "contact_ids": "n_touch",
}


def field_digest(xy: np.ndarray) -> str:
    """A digest of obstacle positions (shape and every bit of each coordinate)."""
    xy = np.ascontiguousarray(xy, dtype=np.float64)
    digest = hashlib.sha256(repr(xy.shape).encode())
    digest.update(xy.data)  # the buffer itself, not a copy
    return digest.hexdigest()[:32]


@dataclass
class Checkpoint:
    """What continuing one run needs (:func:`rodfall.resume`).

    Attributes
    ----------
    T : float
        The run length the run was asked for (its end, or where a run still going is
        headed).
    start : ndarray, shape (6,)
        The initial state ``(x, y, theta, vx, vy, omega)``.
    start_from, field_from : {"seed", "state"}, {"seed", "obstacles"}
        Whether the initial state and the field were drawn from the seed or given.
    field_digest : str
        :func:`field_digest` of the field's positions.
    chunk_steps : int
        The engine's steps per kernel call when the run was made (``engine.CHUNK_STEPS``).
    kernel : dict of str to ndarray
        The kernel's arrays at one step: ``state`` and ``counters`` (records of length
        1), and the used part of each of :data:`KERNEL_ARRAYS`; empty when there is
        nothing to continue (a run that trapped, or whose ``T`` is no multiple of its
        ``sample_dt``).
    """

    T: float
    start: np.ndarray
    start_from: str
    field_from: str
    field_digest: str
    chunk_steps: int
    kernel: dict[str, np.ndarray] = field(default_factory=dict)

    @property
    def step(self) -> int:
        """The step the kernel state is at (-1 when there is none)."""
        return int(self.kernel["state"][0]["step"]) if self.kernel else -1

    def to_group(self, g: h5py.Group) -> None:
        """Write into an HDF5 group (a few hundred bytes plus the lists)."""
        g.attrs["checkpoint_version"] = CHECKPOINT_VERSION
        g.attrs["T"] = self.T
        g.attrs["start_from"] = self.start_from
        g.attrs["field_from"] = self.field_from
        g.attrs["field_digest"] = self.field_digest
        g.attrs["chunk_steps"] = self.chunk_steps
        g.create_dataset("start", data=np.asarray(self.start, dtype=np.float64))
        if self.kernel:
            k = g.create_group("kernel")
            for name, data in self.kernel.items():
                k.create_dataset(name, data=data)

    @classmethod
    def from_group(cls, g: h5py.Group) -> Checkpoint:
        """Read what :meth:`to_group` wrote."""
        version = int(g.attrs["checkpoint_version"])
        if version > CHECKPOINT_VERSION:
            raise ValueError(f"checkpoint version {version} is newer than this rodfall's "
                             f"({CHECKPOINT_VERSION}): upgrade rodfall")
        kernel = {name: data[()] for name, data in g["kernel"].items()} if "kernel" in g else {}
        return cls(T=float(g.attrs["T"]), start=g["start"][()],
                   start_from=str(g.attrs["start_from"]), field_from=str(g.attrs["field_from"]),
                   field_digest=str(g.attrs["field_digest"]),
                   chunk_steps=int(g.attrs["chunk_steps"]), kernel=kernel)


def capture(ws: Workspace, state: np.ndarray, counters: np.ndarray) -> dict[str, np.ndarray]:
    """A copy of the kernel's arrays: ``state`` and ``counters`` (the run's records, the
    workspace's or a batch lane's) and the used part of ``ws``'s buffers."""
    rod = state[0]
    kernel = {"state": state[:1].copy(), "counters": counters[:1].copy()}
    # how the run was driven, not where it is: the lanes' step limit (set afresh whenever
    # a run enters them) and their step count, so that a run's checkpoint is the same
    # whether it ran alone or in lanes
    kernel["state"]["n_limit"] = 0
    kernel["counters"]["lane_steps"] = 0
    for name, count in KERNEL_ARRAYS.items():
        buffer = getattr(ws, name)
        kernel[name] = buffer[:min(int(rod[count]), buffer.shape[0])].copy()
    return kernel


def restore(ws: Workspace, kernel: dict[str, np.ndarray]) -> None:
    """Put the arrays of :func:`capture` back into a fresh workspace of the same run.

    Raises ValueError when the state record lacks a field the kernels now keep (a
    checkpoint of another rodfall's kernels)."""
    saved = kernel["state"]
    names = ws.state.dtype.names or ()
    missing = [name for name in names if name not in (saved.dtype.names or ())]
    if missing:
        raise ValueError(f"the checkpoint's kernel state lacks {missing}: it was written by "
                         "a rodfall whose kernels kept another state")
    for name in names:
        ws.state[0][name] = saved[0][name]
    for name in ws.counters.dtype.names or ():
        ws.counters[0][name] = kernel["counters"][0][name] \
            if name in (kernel["counters"].dtype.names or ()) else 0
    rod = ws.state[0]
    if int(rod["n_far"]) > ws.far_x.shape[0]:
        ws.grow_lists(int(rod["n_far"]))
    for name in KERNEL_ARRAYS:
        data = kernel[name]
        getattr(ws, name)[:data.shape[0]] = data
