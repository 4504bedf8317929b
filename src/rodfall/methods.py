"""The integration methods and their algorithm versions.

A method's ``algorithm_version`` is bumped whenever the trajectory that a seed gives with
it changes beyond rounding. Run files record it, and campaigns call runs made with
another version *stale* (``rodfall sweep status``), so results of two algorithms are
never mixed silently. ``tests/engine/test_checksums.py`` pins a checksum of short
trajectories per method and version: a change that moves them fails there until the
version is bumped and the new checksums are pinned. The history is in ``CHANGELOG.md``.
"""

from __future__ import annotations

from typing import Literal

Method = Literal["exact", "verlet", "fast"]
#: The methods :func:`rodfall.simulate` accepts.
METHODS: tuple[Method, ...] = ("exact", "verlet", "fast")
#: Current algorithm version of each method.
ALGORITHM_VERSIONS: dict[str, int] = {
    "exact": 2,   # free-flight jumps + velocity Verlet at dt (exact = verlet to rounding);
                  # 2: the axis rotated from a reference (no lag at rest)
    "verlet": 2,  # velocity Verlet at dt, LAMMPS order; 2: as exact 2
    "fast": 9,    # 1: explicit coarse steps, 2: signed flight bound, 3: backward Euler,
                  # 4: backward Euler with friction, 5: steps bounded by the contacts'
                  # geometry (not a fixed move), 6: straight-path check, 4096 dt, wider
                  # far list, 7: step bounds fixed (cap normal, side end, non-pushing
                  # contacts, shortened paths rechecked), 8: 7's bounds in every case,
                  # 9: 8 with exact 2's axis
}


def algorithm_version(method: str) -> int:
    """The installed algorithm version of ``method``."""
    try:
        return ALGORITHM_VERSIONS[method]
    except KeyError:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}") from None
