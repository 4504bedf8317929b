"""The result of one run, and its HDF5 form."""

from __future__ import annotations

import json
import math
import os
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

import h5py
import numpy as np

from .checkpoint import Checkpoint
from .params import Params

#: Sampled columns, in the order the engine writes them.
COLUMNS = ("x", "y", "theta", "vx", "vy", "omega")
#: 2: the ``outcome`` attribute and the ``max_overlap`` / ``max_normal_speed`` stats;
#: 3: the checkpoint (group ``checkpoint``; older files load without one and cannot be
#: resumed).
FORMAT_VERSION = 3
#: How a run ended: at its T, by the trapping rule, or past the contact law's domain (an
#: overlap beyond half the contact distance: ``stats["exit_overlap"]`` and
#: ``["exit_normal_speed"]`` say how deep and how fast, ``t_end`` when).
OUTCOMES = ("ran_to_T", "trapped", "left_domain")

#: Elements per chunk of a stored column: a whole run's column in one chunk (fewer
#: filter calls: a T = 5000 run's 8 sample columns in 16 ms instead of 25), at most 8 MB.
CHUNK_ELEMENTS = 1 << 20


def write_compressed(group: h5py.Group, name: str, data: np.ndarray) -> None:
    """Store an array (ndim >= 1) as a shuffled, gzip-1 compressed dataset (on run
    samples gzip 1 takes half the time of gzip 4 for 1% more bytes)."""
    data = np.asarray(data)
    chunks = (max(1, min(data.shape[0], CHUNK_ELEMENTS)), *data.shape[1:])
    group.create_dataset(name, data=data, compression="gzip", compression_opts=1,
                         shuffle=True, chunks=chunks)


@dataclass
class Trajectory:
    """Samples of one run at ``t = i * sample_dt`` and its outcome.

    Attributes
    ----------
    t, x, y, theta, vx, vy, omega : ndarray, shape (n,)
        Sample times and the rod's state; ``x, y, theta`` are unwrapped.
    n_contacts : ndarray of int, shape (n,)
        Number of overlapping obstacles at each sample.
    trapped : bool
        Whether the paper's trapping rule stopped the run.
    t_trap : float
        Time at which the trapping rule was met (the run stops there); NaN if untrapped.
    y_trap : float
        Vertical displacement ``y(t_trap) - y(0)`` at trapping (the paper sets ``y = 0``
        at the start, so ``-y_trap`` is the fall distance); NaN if untrapped.
    params : Params
    seed : int or None
        Seed the run was drawn from (None when obstacles and state were supplied).
    version : str
        The ``rodfall`` version that made the run.
    algorithm_version : int
        The algorithm version of its method (:mod:`rodfall.methods`); 0 when unknown
        (files written before versions were recorded).
    stats : dict
        ``method``, the engine counters (every field of
        :data:`rodfall._kernels.records.COUNTERS`: ``steps_integrated``,
        ``steps_jumped``, ``n_jumps``, ``contact_episodes``, ``contact_steps``, the list
        builds, the fast method's ``coarse_steps`` ...), ``wall_seconds`` and
        ``cpu_seconds`` of the integration, the start's
        ``field_redraws`` and ``theta_redraws``, ``n_obstacles``, ``vx_std``,
        ``omega_std``.
    final_state : ndarray, shape (6,)
        State at the end of the run (``t_trap``, ``T``, or where it left the domain),
        unwrapped.
    outcome : str
        One of :data:`OUTCOMES`; derived from ``trapped`` when not given (and for files
        of format 1, whose ``max_overlap`` and ``max_normal_speed`` stats load as NaN).
    checkpoint : Checkpoint or None
        What continuing the run needs (:func:`rodfall.resume`); None in files written
        before checkpoints were (run file formats 1 and 2). A run still going (a periodic
        checkpoint's file) has ``t_end < checkpoint.T``: see :attr:`partial`.
    """

    t: np.ndarray
    x: np.ndarray
    y: np.ndarray
    theta: np.ndarray
    vx: np.ndarray
    vy: np.ndarray
    omega: np.ndarray
    n_contacts: np.ndarray
    trapped: bool
    t_trap: float
    y_trap: float
    params: Params
    seed: int | None = None
    sample_dt: float = 0.0
    t_end: float = 0.0
    final_state: np.ndarray = field(default_factory=lambda: np.full(6, np.nan))
    stats: dict[str, Any] = field(default_factory=dict)
    version: str = ""
    algorithm_version: int = 0
    outcome: str = ""
    checkpoint: Checkpoint | None = field(default=None, repr=False)

    def __post_init__(self) -> None:
        if not self.outcome:
            self.outcome = "trapped" if self.trapped else "ran_to_T"
        if self.outcome not in OUTCOMES:
            raise ValueError(f"outcome must be one of {OUTCOMES}, got {self.outcome!r}")

    def __len__(self) -> int:
        return int(self.t.shape[0])

    @property
    def partial(self) -> bool:
        """Whether this is a run still going: a periodic checkpoint of a run that was to
        go on to ``checkpoint.T`` (``rodfall.resume`` finishes it)."""
        c = self.checkpoint
        dt = self.params.dt
        return (c is not None and bool(c.kernel) and not self.trapped
                and round(self.t_end / dt) < round(c.T / dt))

    @property
    def fall_distance(self) -> float:
        """Downward displacement ``y(0) - y(t_end)`` at the end of the run."""
        return float(self.y[0] - self.final_state[1])

    def summary(self) -> dict[str, Any]:
        """Small dict for printing: fall distance, mean descent speed, outcome, steps."""
        s = self.stats
        total = s.get("steps_integrated", 0) + s.get("steps_jumped", 0)
        return {
            "t_end": self.t_end,
            "fall_distance": self.fall_distance,
            "mean_descent_speed": self.fall_distance / self.t_end if self.t_end > 0 else 0.0,
            "trapped": self.trapped,
            "outcome": self.outcome,
            "t_trap": self.t_trap,
            "steps_integrated": s.get("steps_integrated", 0),
            "steps_jumped": s.get("steps_jumped", 0),
            "integrated_fraction": s.get("steps_integrated", 0) / total if total else 0.0,
            "wall_seconds": s.get("wall_seconds", 0.0),
        }

    # -- HDF5 --------------------------------------------------------------------------
    def save(self, path: str | os.PathLike[str], extra: dict[str, np.ndarray] | None = None,
             ) -> Path:
        """Write to ``path`` atomically (a temporary name, renamed when complete)."""
        path = Path(path)
        tmp = path.with_name(f".{path.name}.tmp{os.getpid()}")
        try:
            with h5py.File(tmp, "w") as f:
                self.to_group(f)
                if extra:
                    e = f.create_group("extra")
                    for key, value in extra.items():
                        e.create_dataset(key, data=value)
            os.replace(tmp, path)
        finally:
            tmp.unlink(missing_ok=True)
        return path

    def to_group(self, g: h5py.Group) -> None:
        """Write the trajectory into an HDF5 file or group (what :meth:`save` writes)."""
        g.attrs["format"] = "rodfall-trajectory"
        g.attrs["format_version"] = FORMAT_VERSION
        g.attrs["rodfall_version"] = self.version
        g.attrs["method"] = str(self.stats.get("method", ""))
        g.attrs["algorithm_version"] = int(self.algorithm_version)
        g.attrs["outcome"] = self.outcome
        g.attrs["params"] = json.dumps(self.params.to_dict(), sort_keys=True)
        g.attrs["seed"] = -1 if self.seed is None else int(self.seed)
        g.attrs["stats"] = json.dumps(self.stats, sort_keys=True)
        for name in ("trapped", "t_trap", "y_trap", "sample_dt", "t_end"):
            g.attrs[name] = getattr(self, name)
        s = g.create_group("samples")
        for name in ("t", *COLUMNS, "n_contacts"):
            write_compressed(s, name, getattr(self, name))
        g.create_dataset("final_state", data=self.final_state)
        if self.checkpoint is not None:
            self.checkpoint.to_group(g.create_group("checkpoint"))

    @classmethod
    def load(cls, path: str | os.PathLike[str]) -> Trajectory:
        """Read a file written by :meth:`save`.

        Raises :class:`ValueError` (naming the file and what is wrong) for a file that is
        no HDF5 file, no rodfall run or a damaged one, :class:`FileNotFoundError` for a
        missing one.
        """
        if not Path(path).exists():
            raise FileNotFoundError(f"{path}: no such file")
        try:
            f = h5py.File(path, "r")
        except OSError as exc:
            raise ValueError(f"{path} is not a readable HDF5 file (not a rodfall run, or "
                             f"truncated): {exc}") from None
        with f:
            return cls.from_group(f, str(path))

    @classmethod
    def from_group(cls, f: h5py.Group, name: str = "") -> Trajectory:
        """Read a trajectory written by :meth:`to_group`; ``name`` labels errors."""
        name = name or f.name
        if f.attrs.get("format") != "rodfall-trajectory":
            what = f.attrs.get("format")
            raise ValueError(f"{name} is not a rodfall run file (an HDF5 file"
                             + (f" of format {what!r}" if what is not None else
                                " without rodfall's 'format' attribute") + ")")
        try:
            g = f["samples"]
            arrays = {col: g[col][()] for col in ("t", *COLUMNS, "n_contacts")}
            seed = int(f.attrs["seed"])
            stats = json.loads(f.attrs["stats"])
            if int(f.attrs.get("format_version", 1)) < 2:
                stats.setdefault("max_overlap", math.nan)
                stats.setdefault("max_normal_speed", math.nan)
            return cls(
                **arrays,
                trapped=bool(f.attrs["trapped"]),
                t_trap=float(f.attrs["t_trap"]),
                y_trap=float(f.attrs["y_trap"]),
                params=Params.from_dict(json.loads(f.attrs["params"])),
                seed=None if seed < 0 else seed,
                sample_dt=float(f.attrs["sample_dt"]),
                t_end=float(f.attrs["t_end"]),
                final_state=f["final_state"][()],
                stats=stats,
                version=str(f.attrs["rodfall_version"]),
                algorithm_version=int(f.attrs.get("algorithm_version", 0)),
                outcome=str(f.attrs.get("outcome", "")),
                checkpoint=(Checkpoint.from_group(f["checkpoint"]) if "checkpoint" in f
                            else None),
            )
        except (KeyError, OSError, ValueError, TypeError) as exc:
            raise ValueError(f"{name}: damaged rodfall run file ({type(exc).__name__}: "
                             f"{exc})") from None
