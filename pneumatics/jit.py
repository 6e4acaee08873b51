"""Compilation settings of the hot-path kernels (numba nopython).

    @kernel                      -> numba.njit(cache=True, _nrt=False)
    @kernel(inline="always")     -> the same, inlined at numba-IR level where called

_nrt=False compiles without numba's reference-counting runtime: the kernels never allocate (a kernel that
tried would fail to compile), and the atomic reference counts on every array argument cost ~10 % of a network
step (benchmarks/pneumatics.py: 11.4 -> 10.1 us). Functions that allocate or build views of 2-D arrays for
Python callers (e.g. airspring.area) use plain numba.njit.
"""
import numba as nb


def kernel(fn=None, **options):
    opts = dict(cache=True, _nrt=False)
    opts.update(options)
    return nb.njit(**opts) if fn is None else nb.njit(**opts)(fn)
