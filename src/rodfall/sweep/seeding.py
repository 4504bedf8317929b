"""Per-run seeds derived from the campaign seed and the run's place in the grid.

``seed(run) = SeedSequence(entropy=campaign_seed,
spawn_key=(*sha256 words of the condition key, realization))``, reduced to a 63-bit
integer (the engine's ``simulate(seed=...)`` derives obstacles and the initial state from
it). The condition key is the key-sorted JSON of ``l, rho_l2, mu`` and of every other
grid axis whose value differs from its default (:data:`rodfall.sweep.spec.AXIS_DEFAULTS`):
a campaign over ``(l, rho_l2, mu)`` only, or one that adds an axis at its default value
(``eps = [0.7, 0.9]``: the ``eps = 0.7`` runs), keeps the seeds it had before campaigns
could take other axes. The seed depends on nothing else: not on the order of the runs,
the worker, the other conditions of the grid, or the run length (unless ``T`` is an axis),
so extending a campaign (more realizations, more values) keeps the runs already done.
"""

from __future__ import annotations

import hashlib
import json
from collections.abc import Iterable, Mapping
from typing import Any

import numpy as np

__all__ = ["condition_key", "condition_words", "realization_seed", "run_seed"]

Extra = Mapping[str, Any] | Iterable[tuple[str, Any]] | None


def _json_value(v: Any) -> Any:
    return v if isinstance(v, str) or v is None else float(v)


def condition_key(l: float, rho_l2: float, mu: float, extra: Extra = None) -> str:
    """Canonical JSON of a condition (key-sorted, floats in shortest round-trip form);
    ``extra``: the other axes that enter the key (those not at their default)."""
    items = dict(extra.items() if isinstance(extra, Mapping) else (extra or ()))
    clash = set(items) & {"l", "rho_l2", "mu"}
    if clash:
        raise ValueError(f"extra axes must not repeat {sorted(clash)}")
    data = {"l": float(l), "mu": float(mu), "rho_l2": float(rho_l2),
            **{k: _json_value(v) for k, v in items.items()}}
    return json.dumps(data, sort_keys=True, separators=(",", ":"))


def run_seed(campaign_seed: int, l: float, rho_l2: float, mu: float, realization: int,
             extra: Extra = None) -> int:
    """The engine seed (``0 <= seed < 2**63``) of one run of a campaign."""
    return realization_seed(campaign_seed, condition_words(l, rho_l2, mu, extra), realization)


def condition_words(l: float, rho_l2: float, mu: float, extra: Extra = None) -> tuple[int, ...]:
    """The eight 32-bit words of the SHA-256 of :func:`condition_key`: the spawn key of
    a condition's runs, before the realization."""
    digest = hashlib.sha256(condition_key(l, rho_l2, mu, extra).encode()).digest()
    return tuple(int(w) for w in np.frombuffer(digest, dtype="<u4"))


def realization_seed(campaign_seed: int, words: tuple[int, ...], realization: int) -> int:
    """:func:`run_seed` from the condition's :func:`condition_words` (a campaign's
    planner computes those once per condition, not once per run)."""
    if campaign_seed < 0 or realization < 0:
        raise ValueError("campaign_seed and realization must be >= 0")
    seq = np.random.SeedSequence(entropy=int(campaign_seed),
                                 spawn_key=(*words, int(realization)))
    return int(seq.generate_state(1, np.uint64)[0] >> np.uint64(1))
