"""Angles: the one wrapping rule of the package."""

from __future__ import annotations

import numpy as np

__all__ = ["wrap_angle"]


def wrap_angle(angle: np.ndarray | float) -> np.ndarray | float:
    """Angle(s) in rad wrapped into [-pi, pi): ``(a + pi) mod 2 pi - pi``; same shape as ``angle``."""
    return (angle + np.pi) % (2.0 * np.pi) - np.pi
