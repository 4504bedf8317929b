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
from typing import TYPE_CHECKING, Any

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


# -- a run's end in a campaign export -----------------------------------------------------
#: The ``format`` attribute of a campaign export (``rodfall sweep export``), whose group
#: :data:`EXPORT_ENDS` keeps each finished run's end (from export format 2 on): datasets
#: ``run_id`` and ``data/values``, ``data/offsets`` (each run's :func:`end_bytes`,
#: concatenated), a few hundred bytes a run once compressed.
EXPORT_FORMAT = "rodfall-campaign-export"
EXPORT_ENDS = "checkpoints"
#: The run file's attributes an export keeps of each run.
_END_ATTRS = ("format_version", "rodfall_version", "method", "algorithm_version", "outcome",
              "params", "seed", "stats", "trapped", "t_trap", "y_trap", "t_end", "run_id",
              "state_point")


def _plain(value: object) -> object:
    """An HDF5 attribute's value as JSON takes it."""
    return value.item() if isinstance(value, np.generic) else value


def end_bytes(run_file: h5py.Group) -> bytes:
    """What continuing the campaign run of the open ``run_file`` needs, as bytes (an
    uncompressed ``.npz``): its attributes but the samples, the run's own ``sample_dt``
    and number of samples (the record's: a campaign's file keeps every ``store_dt``-th
    sample), ``final_state`` and the checkpoint (none in a file written before them)."""
    import io
    import json

    meta = {key: _plain(run_file.attrs[key]) for key in _END_ATTRS if key in run_file.attrs}
    record = run_file["record"].attrs
    meta["sample_dt"] = float(record["sample_dt"])
    meta["n_samples"] = int(record["n_samples"])
    arrays = {"final_state": run_file["final_state"][()]}
    if "checkpoint" in run_file:
        c = Checkpoint.from_group(run_file["checkpoint"])
        meta["checkpoint"] = {"T": c.T, "start_from": c.start_from, "field_from": c.field_from,
                              "field_digest": c.field_digest, "chunk_steps": c.chunk_steps,
                              "version": CHECKPOINT_VERSION}
        arrays["start"] = c.start
        arrays.update({f"kernel.{name}": data for name, data in c.kernel.items()})
    buffer = io.BytesIO()
    np.savez(buffer, meta=np.frombuffer(json.dumps(meta, sort_keys=True).encode(), np.uint8),
             **arrays)
    return buffer.getvalue()


def read_end(data: bytes) -> tuple[dict[str, Any], np.ndarray, Checkpoint | None]:
    """``(attributes, final_state, checkpoint)`` of a run's :func:`end_bytes`."""
    import io
    import json

    with np.load(io.BytesIO(data), allow_pickle=False) as z:
        meta = json.loads(z["meta"].tobytes().decode())
        arrays = {name: z[name] for name in z.files if name != "meta"}
    c = meta.pop("checkpoint", None)
    if c is None:
        return meta, arrays["final_state"], None
    if int(c["version"]) > CHECKPOINT_VERSION:
        raise ValueError(f"checkpoint version {c['version']} is newer than this rodfall's "
                         f"({CHECKPOINT_VERSION}): upgrade rodfall")
    kernel = {name[len("kernel."):]: a for name, a in arrays.items()
              if name.startswith("kernel.")}
    return meta, arrays["final_state"], Checkpoint(
        T=float(c["T"]), start=arrays["start"], start_from=str(c["start_from"]),
        field_from=str(c["field_from"]), field_digest=str(c["field_digest"]),
        chunk_steps=int(c["chunk_steps"]), kernel=kernel)


def read_ends(f: h5py.File, run_ids: list[str]) -> dict[str, bytes]:
    """The ends (:func:`end_bytes`) kept in the open export ``f`` of those of ``run_ids``
    it holds, by run id (none from an export of format 1, which kept no ends)."""
    if EXPORT_ENDS not in f:
        return {}
    g = f[EXPORT_ENDS]
    index = {rid.decode(): i for i, rid in enumerate(g["run_id"][()])}
    offsets = g["data/offsets"][()]
    values = g["data/values"]
    return {rid: values[offsets[index[rid]]:offsets[index[rid] + 1]].tobytes()
            for rid in run_ids if rid in index}
