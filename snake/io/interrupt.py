"""SIGTERM as Ctrl-C: the handler the command line installs, and whether it fired.

SIGTERM raises KeyboardInterrupt so every atomic writer removes its temporary file on the way out. A signal
that lands inside a library call may surface as that library's own error instead (a GL context half made, an
encoder pipe closed); :func:`received` lets the code that catches such an error report the interrupt.
"""

from __future__ import annotations

import signal
import threading

__all__ = ["install_sigterm_handler", "received"]

_received = threading.Event()


def _raise_interrupt(signum: int, frame: object) -> None:
    _received.set()
    raise KeyboardInterrupt(f"signal {signum}")


def install_sigterm_handler() -> None:
    """SIGTERM raises KeyboardInterrupt in the main thread from now on."""
    signal.signal(signal.SIGTERM, _raise_interrupt)


def received() -> bool:
    """True once a SIGTERM arrived in this process (after install_sigterm_handler)."""
    return _received.is_set()
