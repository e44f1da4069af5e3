"""CPU time of the child processes this process has waited for: the one reader of ``RUSAGE_CHILDREN``."""

from __future__ import annotations

import resource

__all__ = ["children_cpu_s"]


def children_cpu_s() -> float:
    """s, user + system CPU time of every child process waited for so far (``getrusage(RUSAGE_CHILDREN)``); the
    difference of two readings around a ``subprocess.run`` is that child's CPU time."""
    usage = resource.getrusage(resource.RUSAGE_CHILDREN)
    return usage.ru_utime + usage.ru_stime
