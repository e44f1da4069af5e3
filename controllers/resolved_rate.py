"""Eq. (8): u = D^+ A (omegadot_d - K (omega - omega_d)), D^+ = D^T (D D^T)^-1.

Which D reproduces Fig. 7 is a decision (docs/paper-notes.md): with ``drive="joints"`` D = B (rolls held,
the passive-wheel snake of the paper's ref. [4]), with ``drive="full"`` D = [B, R E] of eq. (7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import Controller
from snake.core.kinematics import drive_matrix

__all__ = ["ResolvedRateController"]

DRIVES = ("joints", "full")


@dataclass
class ResolvedRateController(Controller):
    """Eq. (8). drive: "joints" (D = B, u2 = 0) or "full" (D = [B, R E])."""

    drive: str = "joints"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.drive not in DRIVES:
            raise ValueError(f"drive must be one of {DRIVES}, got {self.drive!r}")

    def compute(self, omega, phi, v, A, B):
        n = self.n_units
        if self.drive == "joints":
            return np.concatenate([self.pinv(B) @ (A @ v), np.zeros(n)])
        return self.pinv(drive_matrix(B, self.geometry.roll_radius)) @ (A @ v)
