"""From a campaign spec to run tasks: state points, run ids (file names), seeds.

A run is identified by its canonical state point (signac style): the key-sorted JSON of
everything that determines its file's content — the full :class:`~rodfall.Params`, the
campaign seed, the realization and derived seed, the run length, the sampling and
storage intervals, the method, the initial-state spreads and the record settings. The
first 32 hex digits of its SHA-256 name the run's file, ``runs/<run_id>.h5``.
"""

from __future__ import annotations

import hashlib
import json
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..analysis import lag_window
from .seeding import run_seed
from .spec import CampaignSpec, RunPoint

__all__ = ["STATE_POINT_VERSION", "RunTask", "plan_tasks", "run_id", "spec_hash",
           "state_point"]

#: Bumped when the meaning of a state point (and hence the file content) changes.
STATE_POINT_VERSION = 1


@dataclass(frozen=True)
class RunTask:
    """Everything a worker needs for one run (plain, picklable data)."""

    run_id: str
    path: str
    point: RunPoint
    seed: int
    params: dict[str, Any]
    T: float
    sample_dt: float
    store_dt: float
    method: str
    vx_std: float
    omega_std: float | None
    coarse_dt: float
    max_lag: float
    state_point: str


def state_point(spec: CampaignSpec, point: RunPoint) -> dict[str, Any]:
    """The canonical state point of one run of ``spec``."""
    c = point.condition
    p = spec.params(c)
    return {
        "version": STATE_POINT_VERSION,
        "campaign_seed": spec.seed,
        "realization": point.realization,
        "seed": run_seed(spec.seed, point.l, point.rho_l2, point.mu, point.realization,
                         spec.seed_axes(c)),
        "params": p.to_dict(),
        "T": p.run_time,
        "sample_dt": spec.sample_dt,
        "store_dt": spec.store_dt,
        "method": spec.setting(c, "method"),
        "vx_std": spec.setting(c, "vx_std"),
        "omega_std": spec.setting(c, "omega_std"),
        "coarse_dt": spec.coarse_dt,
        "max_lag": spec.max_lag if spec.max_lag is not None else lag_window(p.l, p.run_time),
    }


def canonical_json(data: dict[str, Any]) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def run_id(point_state: dict[str, Any]) -> str:
    """32 hex digits of the SHA-256 of the canonical state point."""
    return hashlib.sha256(canonical_json(point_state).encode()).hexdigest()[:32]


def spec_hash(spec: CampaignSpec | dict[str, Any]) -> str:
    """16 hex digits of the SHA-256 of a spec's canonical JSON (:meth:`CampaignSpec.to_dict`
    without ``name`` and ``description``): campaigns with the same runs share it."""
    data = dict(spec if isinstance(spec, dict) else spec.to_dict())
    data.pop("name", None)
    data.pop("description", None)
    return hashlib.sha256(canonical_json(data).encode()).hexdigest()[:16]


def plan_tasks(spec: CampaignSpec, out: str | Path) -> list[RunTask]:
    """One task per run of ``spec``, writing under ``out/runs`` (grid order)."""
    from .storage import run_path

    out = Path(out).resolve()
    tasks = []
    for point in spec.runs():
        sp = state_point(spec, point)
        rid = run_id(sp)
        tasks.append(RunTask(
            run_id=rid, path=str(run_path(out, rid)), point=point, seed=sp["seed"],
            params=sp["params"], T=sp["T"], sample_dt=spec.sample_dt, store_dt=spec.store_dt,
            method=sp["method"], vx_std=sp["vx_std"], omega_std=sp["omega_std"],
            coarse_dt=spec.coarse_dt, max_lag=sp["max_lag"], state_point=canonical_json(sp),
        ))
    return tasks
