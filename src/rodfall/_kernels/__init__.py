"""Numba kernels: small pure functions on arrays and floats.

Every kernel is compiled with the same flags (:data:`JIT`). IEEE semantics are kept
(no fastmath) so that the exact and step-every-dt methods round alike.

Compiled kernels are cached on disk. Numba's own cache checks only the file of each
function, not the kernels it calls or the constants it imports from other files, so a
changed kernel could silently run with stale callees. The cache therefore lives in a
directory named by a hash of all kernel sources and the numba version:
``$NUMBA_CACHE_DIR`` (or ``~/.cache/rodfall/numba``) ``/<hash>``.
"""

import hashlib
import os
from pathlib import Path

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
numba.config.CACHE_DIR = os.path.join(_base, _kernel_digest())

JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


def jit(fn):
    """Compile ``fn`` with the package's shared numba flags."""
    return njit(**JIT)(fn)
