"""A one-line progress bar on stderr for long runs (simulation and rendering)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``with Progress(total, "fig9 kinematic") as bar: bar.update(k)``; prints at most ~10 times a second.

    Silent when ``enabled`` is False. On a non-terminal stderr it prints a line every 10 %.
    """

    def __init__(self, total: int, label: str, *, enabled: bool = True, unit: str = "steps") -> None:
        self.total = max(int(total), 1)
        self.label = label
        self.enabled = enabled
        self.unit = unit
        self.tty = sys.stderr.isatty()
        self._start = time.perf_counter()
        self._last_print = -1.0
        self._last_decile = -1

    def __enter__(self) -> Progress:
        return self

    def update(self, done: int) -> None:
        if not self.enabled:
            return
        now = time.perf_counter()
        frac = min(done / self.total, 1.0)
        if self.tty:
            if now - self._last_print < 0.1 and done < self.total:
                return
            self._last_print = now
            elapsed = now - self._start
            rate = done / elapsed if elapsed > 0 else 0.0
            eta = (self.total - done) / rate if rate > 0 else float("nan")
            bar = "#" * int(30 * frac)
            sys.stderr.write(
                f"\r{self.label} [{bar:<30}] {100 * frac:5.1f}% {rate:8.0f} {self.unit}/s ETA {eta:5.1f} s"
            )
            sys.stderr.flush()
        else:
            decile = int(10 * frac)
            if decile > self._last_decile:
                self._last_decile = decile
                sys.stderr.write(f"{self.label}: {100 * frac:.0f}%\n")

    def __exit__(self, *exc: object) -> None:
        if self.enabled and self.tty:
            sys.stderr.write(
                f"\r{self.label}: done in {time.perf_counter() - self._start:.1f} s" + " " * 40 + "\n"
            )
