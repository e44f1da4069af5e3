"""Memory of a process as Linux reports it (/proc/PID/status): the one reader of resident set sizes."""

from __future__ import annotations

__all__ = ["rss_mb", "peak_rss_mb"]


def _status_mb(field: str, pid: int | str) -> float:
    with open(f"/proc/{pid}/status") as fh:
        for line in fh:
            if line.startswith(field + ":"):
                return int(line.split()[1]) / 1024.0  # the kernel reports kB
    raise RuntimeError(f"no {field} in /proc/{pid}/status")


def rss_mb(pid: int | str = "self") -> float:
    """Current resident set size [MB] of a process (``VmRSS``)."""
    return _status_mb("VmRSS", pid)


def peak_rss_mb(pid: int | str = "self") -> float:
    """Peak resident set size [MB] of a process (``VmHWM``; unlike ``ru_maxrss`` it is not inherited from the
    parent across fork + exec)."""
    return _status_mb("VmHWM", pid)
