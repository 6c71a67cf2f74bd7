"""The one place where JIT flags live.

``jit`` and ``pjit`` wrap :func:`numba.njit` lazily: decorating compiles nothing; the first call compiles once
for its signature and caches the machine code on disk (``cache=True``), so later processes start warm.
"""

from __future__ import annotations

import numba

# fastmath as a dict, not a set: the flags go into the pickle numba keys a closure's cache on (stable_uuid), and a
# set's order changes from process to process with the string hash seed
_FLAGS = dict(cache=True, nogil=True, error_model="numpy", fastmath={"nsz": True, "arcp": True, "contract": True})


def stable_uuid(k, name: str) -> None:
    """Give the dispatcher ``k`` an identity that is the same in every process.

    A kernel that calls ``other[D]`` holds that dispatcher in its closure, and numba keys its on-disk cache on a
    pickle of the closure's contents (the pickle takes in, by value, the functions the closure holds and the
    kernels their code names); a dispatcher pickles with its uuid, by default a random one drawn per process.
    Left so (and with the fastmath flags as a set, whose order follows the process's string hash seed), every
    process missed the cache, compiled the kernels again (13-23 s at each run's first step) and
    added one more entry to the cache's index. Named by module, kernel and dimension, the pickle (and with it the
    cache key) is the same from run to run; tests/test_jit_cache.py checks it."""
    if getattr(k, "_MemoMixin__uuid", None) is None:
        k._set_uuid(f"mpsflood:{name}")


def _named(k, fn):
    """A module-level kernel gets its stable identity here (:func:`stable_uuid`); one made inside a
    :class:`DimKernel` factory gets it there, with its dimension."""
    if "<locals>" not in fn.__qualname__:
        stable_uuid(k, f"{fn.__module__}.{fn.__qualname__}")
    return k


def jit(fn):
    """Serial kernel."""
    return _named(numba.njit(**_FLAGS)(fn), fn)


def pjit(fn):
    """Parallel kernel (``numba.prange`` loops)."""
    return _named(numba.njit(parallel=True, **_FLAGS)(fn), fn)


def ijit(fn):
    """A helper inlined into the kernels that call it (numba IR inlining: the same operations as if written out)."""
    return _named(numba.njit(inline="always", **_FLAGS)(fn), fn)


prange = numba.prange
# Parallel loops over particles or rows run over CHUNKS chunks of the index range, and loop iteration s takes
# chunk spread(s) (s with its bits reversed): numba gives each of T threads a contiguous run of iterations, which
# spread turns into every T-th chunk. The work is far from uniform along the index (a scene lists its fluid first,
# walls and dummies after; only fluid rows do work in the viscosity and gradient passes): with one contiguous range
# per thread, the first of two threads got 65-90 % of a pair pass. Each row is still computed by one thread in
# one order, so results do not depend on the thread count.
CHUNK_BITS = 6
CHUNKS = 1 << CHUNK_BITS


@jit
def spread(s):
    """The chunk of loop iteration s: s with its CHUNK_BITS bits reversed."""
    r = 0
    for _ in range(CHUNK_BITS):
        r = (r << 1) | (s & 1)
        s >>= 1
    return r


@jit
def chunk_lo(n, c):
    """First index of chunk c of CHUNKS over range(n)."""
    return (n * c) // CHUNKS


@ijit
def chunk_rows(n, s):
    """The rows [i0, i1) of iteration s of a parallel pass over n rows, ``for s in prange(CHUNKS)``: chunk
    spread(s) of CHUNKS over range(n)."""
    c = spread(s)
    return chunk_lo(n, c), chunk_lo(n, c + 1)


@jit
def interleave(s, nb):
    """Block of loop iteration s of nb: the first half of the iterations take the even blocks, the second half the
    odd ones (so two threads share the blocks of every part of the range)."""
    h = (nb + 1) // 2
    return 2 * s if s < h else 2 * (s - h) + 1


def distinct_symbol(k, dim: int) -> None:
    """Give a kernel made for dimension ``dim`` a name of its own (``kernel_2d``, ``kernel_3d``) before it compiles.

    The factory's kernels for D = 2 and 3 are one Python function (the same qualified name); numba's symbol for
    each compiled variant is that name plus a counter of the process that compiled it. Two variants compiled by
    two processes (two test workers, a 2-D run and a 3-D run) and cached could get the same symbol, and a third
    process that loaded both from the cache linked the second to the first's code: "In
    'NRT_adapt_ndarray_to_python', 'descr' is NULL" (found on December 25, 2026 in a test run on a warm cache), or
    the other dimension's kernel run silently. The cache's file and its keys are unchanged by the name (numba keys
    on the code and the closure)."""
    f = getattr(k, "py_func", None)
    if f is not None and not f.__qualname__.endswith(f"_{dim}d"):
        f.__qualname__ = f"{f.__qualname__}_{dim}d"
        f.__name__ = f"{f.__name__}_{dim}d"


class DimKernel:
    """A kernel written once for any dimension: ``factory(D)`` builds the compiled kernel for D = 2 or 3, the
    dimension a compile-time constant of it (its loops over the axes unrolled, as if written out). ``k[D]`` is
    the kernel for D (for calling from other compiled code); ``k(a, ...)`` calls the one for the dimension of its
    first argument, an (N, D) array. Nothing is compiled before the first call, and each D is cached on disk
    apart (numba keys the cache on the closure's values)."""

    def __init__(self, factory):
        self.factory = factory
        self._made = {}
        self.__doc__ = factory.__doc__
        self.__name__ = factory.__name__
        self.__qualname__ = factory.__qualname__
        self.__module__ = factory.__module__

    def __getitem__(self, dim: int):
        k = self._made.get(dim)
        if k is None:
            if dim not in (2, 3):
                raise ValueError(f"{self.__name__}: dimension {dim}; allowed: 2 or 3")
            k = self._made[dim] = self.factory(dim)
            stable_uuid(k, f"{self.__module__}.{self.__qualname__}[{dim}]")
            distinct_symbol(k, dim)
        return k

    def __call__(self, *args):
        return self[args[0].shape[1]](*args)

    def __repr__(self) -> str:
        return f"<kernel {self.__module__}.{self.__name__} for any dimension>"


def by_dim(factory) -> DimKernel:
    """Decorator: ``factory(D)`` returns the kernel for dimension D (see :class:`DimKernel`)."""
    return DimKernel(factory)
