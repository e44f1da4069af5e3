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

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """Eq. (8): u = D^+ A v, D^+ = D^T (D D^T)^-1 (damped near singular D, snake.core.linalg).

        drive="joints": D = B, u = [B^+ A v; 0] (rolls held); drive="full": D = [B, R E] of eq. (7).
        omega: (3,) [m, m, rad] (unused: A, B already hold the state); phi: (n,) rad (unused);
        v: (3,) [m/s, m/s, rad/s] = omegadot_d - K (omega - omega_d); A: (n, 3) [1, 1, m]; B: (n, n) m.
        Returns u = [thetadot; gammadot]: (2n,) rad/s.
        """
        n = self.n_units
        if self.drive == "joints":
            return np.concatenate([self.pinv(B) @ (A @ v), np.zeros(n)])
        return self.pinv(drive_matrix(B, self.geometry.roll_radius)) @ (A @ v)
