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
import os
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from ..analysis import lag_window
from .condition import Condition
from .seeding import condition_words, realization_seed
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
    #: The file of a finished shorter run this run continues (:mod:`.extend`), or "".
    continue_from: str = ""
    #: Keep what continuing the run needs besides its checkpoint (``spec.extendable``).
    extendable: bool = False


def state_point(spec: CampaignSpec, point: RunPoint) -> dict[str, Any]:
    """The canonical state point of one run of ``spec``."""
    shared, words = _condition_state(spec, point.condition)
    return _with_realization(spec, shared, words, point.realization)


def _condition_state(spec: CampaignSpec, c: Condition) -> tuple[dict[str, Any], tuple[int, ...]]:
    """What a condition's runs share: their state point without the realization and seed,
    and the seed's spawn key (:func:`.seeding.condition_words`)."""
    p = spec.params(c)
    words = condition_words(c.l, c.rho_l2, c.mu, spec.seed_axes(c))
    return {
        "version": STATE_POINT_VERSION,
        "campaign_seed": spec.seed,
        "params": p.to_dict(),
        "T": p.run_time,
        "sample_dt": spec.sample_dt,
        "store_dt": spec.store_dt,
        "method": spec.setting(c, "method"),
        "vx_std": spec.setting(c, "vx_std"),
        "omega_std": spec.setting(c, "omega_std"),
        "coarse_dt": spec.coarse_dt,
        "max_lag": spec.max_lag if spec.max_lag is not None else lag_window(p.l, p.run_time),
        **({"extendable": True} if spec.extendable else {}),  # (the runs before keep ids)
    }, words


def _with_realization(spec: CampaignSpec, shared: dict[str, Any], words: tuple[int, ...],
                      realization: int) -> dict[str, Any]:
    return {**shared, "params": dict(shared["params"]), "realization": realization,
            "seed": realization_seed(spec.seed, words, realization)}


def canonical_json(data: dict[str, Any]) -> str:
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def run_id(point_state: dict[str, Any]) -> str:
    """32 hex digits of the SHA-256 of the canonical state point."""
    return _digest(canonical_json(point_state))


def _digest(canonical: str) -> str:
    return hashlib.sha256(canonical.encode()).hexdigest()[:32]


def spec_hash(spec: CampaignSpec | dict[str, Any]) -> str:
    """16 hex digits of the SHA-256 of a spec's canonical JSON (:meth:`CampaignSpec.to_dict`
    without ``name`` and ``description``): campaigns with the same runs share it."""
    data = dict(spec if isinstance(spec, dict) else spec.to_dict())
    data.pop("name", None)
    data.pop("description", None)
    return hashlib.sha256(canonical_json(data).encode()).hexdigest()[:16]


def plan_tasks(spec: CampaignSpec, out: str | Path) -> list[RunTask]:
    """One task per run of ``spec``, writing under ``out/runs`` (grid order)."""
    from .storage import runs_dir

    directory = str(runs_dir(Path(out).resolve()))
    tasks = []
    shared: dict[str, tuple[dict[str, Any], tuple[int, ...]]] = {}
    for point in spec.runs():
        c = point.condition
        key = repr(c)  # exact values: 0.0 and -0.0, 1 and True would compare equal
        if key not in shared:  # a condition's runs share all but the seed
            shared[key] = _condition_state(spec, c)
        sp = _with_realization(spec, *shared[key], point.realization)
        text = canonical_json(sp)
        rid = _digest(text)
        tasks.append(RunTask(
            run_id=rid, path=os.path.join(directory, f"{rid}.h5"), point=point, seed=sp["seed"],
            params=sp["params"], T=sp["T"], sample_dt=spec.sample_dt, store_dt=spec.store_dt,
            method=sp["method"], vx_std=sp["vx_std"], omega_std=sp["omega_std"],
            coarse_dt=spec.coarse_dt, max_lag=sp["max_lag"], state_point=text,
            extendable=spec.extendable,
        ))
    return tasks
