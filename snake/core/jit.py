"""The one place compiled kernels get numba from: ``from snake.core.jit import njit, vectorize``.

Every kernel is compiled with ``cache=True``, so a second process loads machine code instead of compiling it.
numba checks a cached function against its own source file only, not against the functions it calls in other
files: after an edit of ``snake/core/linalg.py`` a cached control law would still run the old pseudo-inverse.
We therefore keep the cache in a directory named after a digest of every kernel module's source
(:func:`kernel_modules`: every module of ``snake/`` and ``controllers/`` that imports this one, found by reading
the sources, so a new law's module is covered without a list to keep; plus the numba version): any edit of any of them starts a fresh cache, and the cache can
never be stale. The directory is ``.jit-cache/<digest>/`` beside the ``snake`` package (the clone for an editable
install, the venv's site-packages otherwise), never a home directory; ``NUMBA_CACHE_DIR``, where set, replaces
``.jit-cache``. Older digests are removed when a new one is made.
"""

from __future__ import annotations

import functools
import hashlib
import os
import shutil
from pathlib import Path

import numba

__all__ = ["njit", "njit_borrowing", "vectorize", "ERROR_MODEL", "kernel_modules", "KERNEL_MODULES", "CACHE_DIR"]

_ROOT = Path(__file__).resolve().parents[2]
_MARKERS = ("from snake.core.jit import", "import snake.core.jit", "from numba", "import numba")


def kernel_modules() -> tuple[str, ...]:
    """Paths (relative to the directory holding ``snake/`` and ``controllers/``, sorted) of the modules that
    define or shape compiled kernels: this module and every module of those packages that imports it or numba."""
    found = {"snake/core/jit.py"}
    for package in ("snake", "controllers"):
        for path in (_ROOT / package).rglob("*.py"):
            text = path.read_text(encoding="utf-8")
            if any(marker in text for marker in _MARKERS):
                found.add(path.relative_to(_ROOT).as_posix())
    return tuple(sorted(found))


#: the modules of :func:`kernel_modules` when this process started
KERNEL_MODULES = kernel_modules()


def _digest() -> str:
    h = hashlib.sha256(numba.__version__.encode())
    for rel in KERNEL_MODULES:
        h.update(rel.encode())
        h.update((_ROOT / rel).read_bytes())
    return h.hexdigest()[:16]


def _cache_dir() -> Path:
    user = os.environ.get("NUMBA_CACHE_DIR_BASE")
    base = Path(user) if user else _ROOT / ".jit-cache"
    path = base / _digest()
    if not path.exists():
        path.mkdir(parents=True, exist_ok=True)
        for old in base.iterdir():  # caches of sources that no longer exist
            if old.is_dir() and old != path:
                shutil.rmtree(old, ignore_errors=True)
    return path


CACHE_DIR = _cache_dir()
os.environ["NUMBA_CACHE_DIR"] = str(CACHE_DIR)  # survives numba re-reading its environment
numba.config.CACHE_DIR = str(CACHE_DIR)

#: numba's numpy error model: a division by zero gives inf or nan as in NumPy instead of raising
#: ZeroDivisionError, so a float division compiles without its test and branch (the ideal loop 5-9 % faster,
#: the same bits: docs/compiled.md, "The error model"). Every loop checks its output for non-finite values, which
#: is where such a value shows.
ERROR_MODEL = "numpy"

# _nrt=True is numba's default, given explicitly: a kernel without it inherits the setting of the kernel that
# first calls it, so one called from a borrowing kernel (below) would lose its reference counting and could not
# allocate
njit = functools.partial(numba.njit, cache=True, _nrt=True, error_model=ERROR_MODEL)

njit_borrowing = functools.partial(numba.njit, cache=True, _nrt=False, error_model=ERROR_MODEL)
"""A kernel of the hot loops that only borrows arrays: compiled without numba's reference counting (NRT).

numba counts references to every array a compiled function receives: each array argument (a tuple of buffers
counts each member) costs an atomic increment on entry and a decrement on exit, calls to two out-of-line
functions each. In the ideal loop's law, limits and model kernels (n = 6, ~10 array arguments per call) these
were about half of the compiled time (docs/compiled.md, "Reference counting"). A kernel made with this decorator
emits none. The rule that keeps that safe: it allocates nothing (numba refuses to compile np.empty and the like
without NRT), **returns no array** and stores none anywhere (a caller with NRT would count a reference that was
never taken), and passes arrays on only to kernels of the same kind or to kernels that return no array
(``tests/test_borrowing_kernels.py`` checks the return statements and counts allocations against frees over
whole runs). Its callers keep the arrays alive for the duration of the call, as they do anyway. It is called from
compiled code only, never from Python: arrays unboxed for it carry no memory record of numba's, and a counting
kernel it hands them to can then free a Python object twice (measured: a crash at interpreter exit).
"""
vectorize = functools.partial(numba.vectorize, cache=True)
