"""Per-run seeds derived from the campaign seed and the run's place in the grid.

``seed(run) = SeedSequence(entropy=campaign_seed,
spawn_key=(*sha256 words of the condition, realization))``, reduced to a 63-bit integer
(the engine's ``simulate(seed=...)`` derives obstacles and the initial state from it).
The seed depends only on ``(campaign_seed, l, rho_l2, mu, realization)``: not on the
order of the runs, the worker, the other conditions of the grid, or the run length, so
extending a campaign (more realizations, longer ``T``) keeps the runs already done.
"""

from __future__ import annotations

import hashlib
import json

import numpy as np

__all__ = ["condition_key", "run_seed"]


def condition_key(l: float, rho_l2: float, mu: float) -> str:
    """Canonical JSON of a condition (key-sorted, floats in shortest round-trip form)."""
    return json.dumps({"l": float(l), "mu": float(mu), "rho_l2": float(rho_l2)},
                      sort_keys=True, separators=(",", ":"))


def run_seed(campaign_seed: int, l: float, rho_l2: float, mu: float, realization: int) -> int:
    """The engine seed (``0 <= seed < 2**63``) of one run of a campaign."""
    if campaign_seed < 0 or realization < 0:
        raise ValueError("campaign_seed and realization must be >= 0")
    digest = hashlib.sha256(condition_key(l, rho_l2, mu).encode()).digest()
    words = [int(w) for w in np.frombuffer(digest, dtype="<u4")]
    seq = np.random.SeedSequence(entropy=int(campaign_seed),
                                 spawn_key=(*words, int(realization)))
    return int(seq.generate_state(1, np.uint64)[0] >> np.uint64(1))
