"""A one-line progress bar on stderr for long runs (simulation and rendering)."""

from __future__ import annotations

import sys
import time

__all__ = ["Progress"]


class Progress:
    """``with Progress(total, "fig9 kinematic") as bar: bar.update(k)``; prints at most ~10 times a second.

    Silent when ``enabled`` is False. On a non-terminal stderr it prints a line every 10 %. On a terminal the bar
    is one line redrawn in place; leaving the ``with`` block always ends that line ("done in", or "stopped
    after" where :meth:`stop` was called or an exception leaves the block), so what is printed next (the
    one-line error of a failed command) starts on a line of its own.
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
        self._stopped = False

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

    def stop(self) -> None:
        """The work stopped before its end (a run that failed): the bar's last line says so."""
        self._stopped = True

    def __exit__(self, exc_type: object, *exc: object) -> None:
        if self.enabled and self.tty:
            how = "stopped after" if self._stopped or exc_type is not None else "done in"
            sys.stderr.write(
                f"\r{self.label}: {how} {time.perf_counter() - self._start:.1f} s" + " " * 40 + "\n"
            )
            sys.stderr.flush()
