"""Numba kernels: small pure functions on arrays and floats, one file per concept.

==================  =============================================================
concept             file
==================  =============================================================
records             ``records.py``: parameters (NamedTuple), the rod's state,
                    counters and contact rows (structured records), a run's
                    arrays in named groups (``RunArrays``), status codes
geometry            ``geometry.py``: closest center-line point to an obstacle
contact law         ``contact.py``: the normal spring-dashpot force (paper Eq. 3)
friction            ``friction.py``: Cundall-Strack spring, Coulomb cap, history
free flight         ``flight.py``: the exact jump and the bounds that allow it
velocity Verlet     ``verlet.py``: half kick, drift, axis update (Kahan sums)
trapping rule       ``trapping.py``: the paper's rule, counted in time
sustained contacts  ``sustained.py``: the fast method's step choice and bookkeeping
implicit step       ``implicit.py``: backward Euler of sustained contacts
implicit friction   ``implicit_friction.py``: the same with Cundall-Strack friction
stepping            ``stepping.py``: the loop of steps near obstacles as named
                    phases (choose the step, kick and drift, forces,
                    book-keeping) over the packed state
neighbour lists     ``neighbors.py``: cell grid, capsule query, near list
samples             ``sampling.py``: samples, also inside a jump
run driver          ``driver.py``: jumps, stepping and lists for one chunk of a run
lanes               ``lanes.py``: contact steps of 16 runs at once (SIMD lanes)
batch driver        ``batch.py``: up to 16 runs driven together, through the lanes
workspace           ``workspace.py``: (Python) the arrays and constants of one run
==================  =============================================================

Every kernel is compiled with the same flags (:data:`JIT`). IEEE semantics are kept
(no fastmath) so that the exact and step-every-dt methods round alike.

Kernels allocate nothing (the buffers are the workspace's, grown in Python between
calls), so they are compiled without numba's reference counting (``_nrt=False``; only
the cell grid's sort, which allocates, keeps it: ``@jit(nrt=True)``). With it, numba
counts references to every array a kernel uses on some paths only or passes to another
kernel (an atomic operation, ~10 ns here, each way), as its pruning pass cannot prove
them balanced (numba issue #2350, whose workaround this is): 44% of a long rod's fast
run before the buffers stopped being reassigned in the kernels, still ~30% after, and
six operations per contact per step with friction (measured, perf).

Compiled kernels are cached on disk. Numba's own cache checks only the file of each
function, not the kernels it calls or the constants it imports from other files, so a
changed kernel could silently run with stale callees. The cache therefore lives in a
directory named by a hash of all kernel sources and the numba version:
``$NUMBA_CACHE_DIR`` (or ``~/.cache/rodfall/numba``) ``/<hash>``.
"""

import hashlib
import os
from collections.abc import Callable
from pathlib import Path
from typing import Any, Literal

import numba
from numba import njit


def _kernel_digest() -> str:
    digest = hashlib.sha256(numba.__version__.encode())
    for path in sorted(Path(__file__).parent.glob("*.py")):
        digest.update(path.name.encode())
        digest.update(path.read_bytes())
    return digest.hexdigest()[:16]


_base = os.environ.get("NUMBA_CACHE_DIR") or os.path.join(
    os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache"),
    "rodfall", "numba")
numba.config.CACHE_DIR = os.path.join(_base, _kernel_digest())  # type: ignore[attr-defined]

JIT: dict[str, Any] = {"cache": True, "nogil": True, "error_model": "numpy"}


def jit(fn: Callable[..., Any] | None = None, *, inline: Literal["never", "always"] = "never",
        nrt: bool = False) -> Any:
    """Compile ``fn`` with the package's shared numba flags.

    ``@jit(inline="always")`` marks a small helper of a hot loop: numba inlines it at
    the IR level, so the loop compiles as if written in one piece. ``@jit(nrt=True)``
    is for a kernel that allocates arrays (module docstring).
    """
    compile_with: Any = njit  # numba's stubs do not know its _nrt flag
    if fn is None:
        return lambda f: compile_with(inline=inline, _nrt=nrt, **JIT)(f)
    return compile_with(_nrt=False, **JIT)(fn)
