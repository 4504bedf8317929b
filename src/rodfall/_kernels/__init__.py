"""Numba kernels: small pure functions on arrays and floats.

Every kernel is compiled with the same flags (:data:`JIT`). IEEE semantics are kept
(no fastmath) so that the exact and step-every-dt methods round alike.
"""

from numba import njit

JIT = {"cache": True, "nogil": True, "error_model": "numpy"}


def jit(fn):
    """Compile ``fn`` with the package's shared numba flags."""
    return njit(**JIT)(fn)
