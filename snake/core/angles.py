"""Angles: the one wrapping rule of the package (compiled, so compiled loops use the same rule)."""

from __future__ import annotations

import numpy as np

from snake.core.jit import njit, vectorize

__all__ = ["wrap_angle", "wrap_angle_scalar"]


@njit
def wrap_angle_scalar(angle: float) -> float:
    """One angle in rad wrapped into [-pi, pi): ``(a + pi) mod 2 pi - pi`` (Python's mod: result >= 0)."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi


@vectorize(["float64(float64)"])
def _wrap(angle):
    return wrap_angle_scalar(angle)


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) in rad wrapped into [-pi, pi): ``(a + pi) mod 2 pi - pi``; same shape as ``angle``."""
    return _wrap(np.asarray(angle, dtype=np.float64))[()]
