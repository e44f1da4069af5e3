"""The one place compiled kernels get numba from: ``from snake.core.jit import njit, vectorize``.

Every kernel is compiled with ``cache=True``, so a second process loads machine code instead of compiling it.
numba checks a cached function against its own source file only, not against the functions it calls in other
files: after an edit of ``snake/core/linalg.py`` a cached control law would still run the old pseudo-inverse.
We therefore keep the cache in a directory named after a digest of every kernel module's source
(:data:`KERNEL_MODULES`, plus the numba version): any edit of any of them starts a fresh cache, and the cache can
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

__all__ = ["njit", "vectorize", "KERNEL_MODULES", "CACHE_DIR"]

#: Modules (paths relative to the directory holding ``snake/`` and ``controllers/``) that define compiled kernels.
KERNEL_MODULES = (
    "snake/core/jit.py",
    "snake/core/angles.py",
    "snake/core/kinematics.py",
    "snake/core/linalg.py",
    "controllers/base.py",
    "controllers/manipulability.py",
    "controllers/resolved_rate.py",
    "controllers/roll_only.py",
    "controllers/composite.py",
    "controllers/null_space.py",
    "controllers/grouped.py",
    "controllers/compiled.py",
    "snake/model/coupling.py",
    "snake/backends/kinematic.py",
    "snake/backends/mujoco_kernels.py",
    "snake/backends/joint_servo.py",
    "snake/run/pipeline.py",
    "snake/run/ideal_rollout.py",
)

_ROOT = Path(__file__).resolve().parents[2]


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

njit = functools.partial(numba.njit, cache=True)
vectorize = functools.partial(numba.vectorize, cache=True)
