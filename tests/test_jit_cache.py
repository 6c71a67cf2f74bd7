"""The compiled kernels are cached on disk and found again by the next process (the brief: cache compiled kernels).

A kernel written for any dimension holds the helpers it calls (``dist2[D]``, ...) in its closure, and numba keys
its cache on a pickle of the closure; with the dispatchers' random per-process uuids every run missed the cache and
compiled again (13-23 s at each run's first step). mpsflood.kernels.jit.stable_uuid names them instead."""

from __future__ import annotations

import json
import os
import subprocess
import sys

SCRIPT = r"""
import hashlib, importlib, json, pkgutil
import numpy as np
import mpsflood.kernels as K
from mpsflood.kernels.jit import DimKernel
from numba.core.serialize import dumps

keys = {}
for m in pkgutil.iter_modules(K.__path__):
    mod = importlib.import_module(f"mpsflood.kernels.{m.name}")
    for name, obj in sorted(vars(mod).items()):
        if isinstance(obj, DimKernel):
            for D in (2, 3):
                cl = obj[D].py_func.__closure__ or ()
                keys[f"{m.name}.{name}[{D}]"] = hashlib.sha256(dumps(tuple(c.cell_contents for c in cl))).hexdigest()
from mpsflood.kernels import mps, neighbours
pos = np.ascontiguousarray(np.random.default_rng(0).uniform(0, 0.2, (200, 2)))
start, nbr = neighbours.build(pos, np.ones(200, bool), 0.021)
out, count = np.zeros(200), np.zeros(200, np.int64)
k = mps.number_density[2]
k(pos, start, nbr, 0.021, np.ones(200, np.bool_), out, count)
print("RESULT", json.dumps({"keys": keys, "hits": sum(k.stats.cache_hits.values()),
                            "misses": sum(k.stats.cache_misses.values()), "n": float(out.sum())}))
"""


def _run(seed):
    env = dict(os.environ, NUMBA_NUM_THREADS="1", PYTHONHASHSEED=str(seed))
    p = subprocess.run([sys.executable, "-c", SCRIPT], capture_output=True, text=True, env=env, timeout=600)
    assert p.returncode == 0, p.stderr[-2000:]
    line = next(ln for ln in p.stdout.splitlines() if ln.startswith("RESULT "))
    return json.loads(line[7:])


def test_a_dimension_kernel_compiled_by_one_process_is_loaded_from_the_cache_by_the_next():
    """Two processes (with different string hash seeds, as any two runs have): the cache keys of every by-dimension
    kernel (the pickled closures) are the same in both, and the second process loads number_density[2] (which calls
    dist2[2] from its closure) from the disk cache the first one filled (a hit, no miss), with the same result."""
    a = _run(1)
    b = _run(2)  # another string hash seed: no set's order may enter a key
    assert a["keys"] == b["keys"] and len(a["keys"]) > 40
    assert b["hits"] >= 1 and b["misses"] == 0, b
    assert a["n"] == b["n"] > 0


def test_the_two_dimensions_of_a_kernel_compile_to_symbols_of_their_own():
    """A kernel written for any dimension is one Python function for D = 2 and 3; numba names each compiled
    variant by that function's name and a per-process counter, so two variants compiled by two processes could
    share a symbol, and a process that loaded both from the cache ran one dimension's code for the other (or
    failed: "'descr' is NULL"). Each variant carries its dimension in its name (kernel_2d, kernel_3d): every
    DimKernel's two variants have different names, and the compiled symbols of one carry them."""
    import importlib
    import pkgutil

    import mpsflood.kernels as K
    from mpsflood.kernels import mps
    from mpsflood.kernels.jit import DimKernel

    n = 0
    for m in pkgutil.iter_modules(K.__path__):
        mod = importlib.import_module(f"mpsflood.kernels.{m.name}")
        for obj in vars(mod).values():
            if isinstance(obj, DimKernel):
                a, b = obj[2].py_func.__qualname__, obj[3].py_func.__qualname__
                assert a != b and a.endswith("_2d") and b.endswith("_3d"), (a, b)
                n += 1
    assert n > 40
    for d in (2, 3):
        mps._lattice_offsets[d](2)
        ir = next(iter(mps._lattice_offsets[d].inspect_llvm().values()))
        assert f"kernel_{d}d" in ir and f"kernel_{5 - d}d" not in ir
