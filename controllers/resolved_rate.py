"""Eq. (8): u = D^+ A (omegadot_d - K (omega - omega_d)), D^+ = D^T (D D^T)^-1.

Which D reproduces Fig. 7 is a decision (docs/paper-notes.md): with ``drive="joints"`` D = B (rolls held,
the passive-wheel snake of the paper's ref. [4]), with ``drive="full"`` D = [B, R E] of eq. (7).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from controllers.base import (
    C_LAMBDA_MAX,
    C_ROLL_RADIUS,
    C_SIGMA_THRESHOLD,
    Controller,
)
from snake.core.jit import njit
from snake.core.kinematics import drive_matrix_kernel
from snake.core.linalg import damped_pinv_kernel

__all__ = ["ResolvedRateController", "resolved_rate_u", "LAW_CODE"]

DRIVES = ("joints", "full")
LAW_CODE = 0  # controllers.compiled.law_command


@njit
def resolved_rate_u(v: np.ndarray, A: np.ndarray, B: np.ndarray, common: np.ndarray, full_drive: bool):
    """Eq. (8) compiled: u = D^+ A v with D = B (u2 = 0) or, with full_drive, D = [B, R E].

    v: (3,) [m/s, m/s, rad/s]; A: (n, 3) [1, 1, m]; B: (n, n) m; common: see common_parameters.
    Returns (u (2n,) rad/s, damped, sigma_min of D [m], nan).
    """
    n = B.shape[0]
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
    return u, damped, sigma_min, np.nan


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
        Returns u = [thetadot; gammadot]: (2n,) rad/s. Compiled: :func:`resolved_rate_u`.
        """
        u, damped, sigma_min, _ = resolved_rate_u(v, A, B, self.common(), self.drive == "full")
        self.record_solve(bool(damped), float(sigma_min))
        return u

    def compiled_law(self):
        empty = np.zeros(0, dtype=np.int64)
        return LAW_CODE, np.array([1.0 if self.drive == "full" else 0.0]), empty, empty
