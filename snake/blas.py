"""Run numpy's BLAS/LAPACK single-threaded for the duration of a block (used by snake.simulate).

Why: the simulator's matrices are small (n x n, n <= ~100). OpenBLAS, which numpy ships, switches to its
thread pool from about 48 x 48, and on a 2-core machine shared with other jobs the threads wait for each
other: ``np.linalg.svd`` of a 50 x 50 matrix measured 34 ms threaded against 0.39 ms single-threaded
(``docs/bench.md``), which made the n = 50 ideal run 30x slower than the n = 40 one. Below the threshold
OpenBLAS does not thread at all, so results for the paper's n = 6 and 9 are unchanged to the bit.

The thread count is set through OpenBLAS's own C API (``*openblas_set_num_threads*``) of the library this
process has loaded (found in ``/proc/self/maps``); where that is unavailable (another BLAS, another OS) the
block runs unchanged. Not thread-safe: the setting is process-wide.
"""

from __future__ import annotations

import contextlib
import ctypes
from collections.abc import Iterator
from functools import cache

import numpy as np  # noqa: F401  (loads the BLAS before /proc/self/maps is read)

__all__ = ["single_threaded_blas", "blas_threads"]

_SET = ("scipy_openblas_set_num_threads64_", "openblas_set_num_threads64_", "openblas_set_num_threads")
_GET = ("scipy_openblas_get_num_threads64_", "openblas_get_num_threads64_", "openblas_get_num_threads")


@cache
def _openblas() -> tuple | None:
    """(set, get) C functions of the loaded OpenBLAS, or None."""
    try:
        with open("/proc/self/maps") as fh:
            paths = {line.split()[-1] for line in fh if "openblas" in line.lower() and "/" in line}
    except OSError:
        return None
    for path in sorted(paths):
        try:
            lib = ctypes.CDLL(path)
        except OSError:
            continue
        setter = next((getattr(lib, s) for s in _SET if hasattr(lib, s)), None)
        getter = next((getattr(lib, g) for g in _GET if hasattr(lib, g)), None)
        if setter is not None and getter is not None:
            setter.argtypes, setter.restype = [ctypes.c_int], None
            getter.argtypes, getter.restype = [], ctypes.c_int
            return setter, getter
    return None


def blas_threads() -> int | None:
    """OpenBLAS's current thread count, or None when it cannot be queried."""
    lib = _openblas()
    return None if lib is None else int(lib[1]())


@contextlib.contextmanager
def single_threaded_blas() -> Iterator[None]:
    """Within the block numpy's OpenBLAS uses one thread; the previous count is restored afterwards."""
    lib = _openblas()
    if lib is None:
        yield
        return
    setter, getter = lib
    previous = int(getter())
    setter(1)
    try:
        yield
    finally:
        setter(previous)
