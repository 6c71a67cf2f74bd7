"""Numba kernels: pure functions of arrays and scalars, outputs passed last, nothing compiled at import."""
