"""The one place where JIT flags live.

``jit`` and ``pjit`` wrap :func:`numba.njit` lazily: decorating compiles nothing; the first call compiles once
for its signature and caches the machine code on disk (``cache=True``), so later processes start warm.
"""

from __future__ import annotations

import numba

_FLAGS = dict(cache=True, nogil=True, error_model="numpy", fastmath={"nsz", "arcp", "contract"})


def jit(fn):
    """Serial kernel."""
    return numba.njit(**_FLAGS)(fn)


def pjit(fn):
    """Parallel kernel (``numba.prange`` loops)."""
    return numba.njit(parallel=True, **_FLAGS)(fn)


prange = numba.prange
