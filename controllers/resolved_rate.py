"""Eq. (8): u = D^+ A (omegadot_d - K (omega - omega_d)), D^+ = D^T (D D^T)^-1.

Which D reproduces Fig. 7 is a decision (docs/paper-notes.md): with ``drive="joints"`` D = B (rolls held,
the passive-wheel snake of the paper's ref. [4]), with ``drive="full"`` D = [B, R E] of eq. (7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import (
    C_HALF_LENGTH,
    C_LAMBDA_MAX,
    C_ROLL_RADIUS,
    C_SIGMA_THRESHOLD,
    Controller,
    tracking_command_kernel,
)
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_kernel, drive_matrix_kernel
from snake.core.linalg import damped_pinv_kernel

__all__ = ["ResolvedRateController", "resolved_rate_law", "LAW_CODE"]

DRIVES = ("joints", "full")
LAW_CODE = 0  # controllers.compiled.law_command


@njit
def resolved_rate_law(t: float, omega: np.ndarray, phi: np.ndarray, common: np.ndarray, full_drive: bool):
    """Eq. (8) compiled: u = D^+ A v with D = B (u2 = 0) or, with full_drive, D = [B, R E].

    t: s; omega: (3,) [m, m, rad]; phi: (n,) rad; common: see controllers.base.common_parameters.
    Returns (u (2n,) rad/s, damped, sigma_min of D [m], nan, A (n, 3), B (n, n)).
    """
    v = tracking_command_kernel(common, t, omega)
    A, B = constraint_matrices_kernel(omega[2], phi, common[C_HALF_LENGTH])
    n = phi.size
    Av = A @ v
    if full_drive:
        D = drive_matrix_kernel(B, common[C_ROLL_RADIUS])
        P, sigma_min, damped = damped_pinv_kernel(D, common[C_SIGMA_THRESHOLD], common[C_LAMBDA_MAX])
        u = P @ Av
    else:
        P, sigma_min, damped = damped_pinv_kernel(B, common[C_SIGMA_THRESHOLD], common[C_LAMBDA_MAX])
        u1 = P @ Av
        u = np.zeros(2 * n)
        for i in range(n):
            u[i] = u1[i]
    return u, damped, sigma_min, np.nan, A, B


@dataclass
class ResolvedRateController(Controller):
    """Eq. (8). drive: "joints" (D = B, u2 = 0) or "full" (D = [B, R E])."""

    drive: str = "joints"

    def __post_init__(self) -> None:
        super().__post_init__()
        if self.drive not in DRIVES:
            raise ValueError(f"drive must be one of {DRIVES}, got {self.drive!r}")

    def evaluate(self, t, omega, phi):
        return resolved_rate_law(t, omega, phi, self.common(), self.drive == "full")

    def compiled_law(self):
        empty = np.zeros(0, dtype=np.int64)
        return LAW_CODE, np.array([1.0 if self.drive == "full" else 0.0]), empty, empty
