"""Eq. (15): u = D^+ A v + (I - D^+ D) eps eta1, eta1 = [eta; 0], D = [B, R E].

eta = dV/dphi with V = a det(A^T A) + b det(B B^T) over all rows; the B term is constant (l^(2n)) and adds no
gradient. The paper reports (Fig. 11) that the rolls then carry most of the motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import (
    C_HALF_LENGTH,
    C_LAMBDA_MAX,
    C_ROLL_RADIUS,
    C_SIGMA_THRESHOLD,
    Controller,
)
from controllers.manipulability import PotentialWeights, potential_gradient_kernel
from snake.core.jit import njit
from snake.core.kinematics import drive_matrix_kernel
from snake.core.linalg import damped_pinv_kernel

__all__ = ["NullSpaceController", "null_space_u", "LAW_CODE"]

LAW_CODE = 3  # controllers.compiled.law_command


@njit
def null_space_u(omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray, B: np.ndarray,
                 common: np.ndarray, eps: float, a: float, b: float):
    """Eq. (15) compiled, from v (3,) [m/s, m/s, rad/s], A (n, 3), B (n, n) at the state (omega, phi) (for
    eta). Returns (u (2n,) rad/s, damped, sigma_min of D [m], nan)."""
    l = common[C_HALF_LENGTH]
    n = phi.size
    D = drive_matrix_kernel(B, common[C_ROLL_RADIUS])
    D_pinv, sigma_min, damped = damped_pinv_kernel(D, common[C_SIGMA_THRESHOLD], common[C_LAMBDA_MAX])
    u = D_pinv @ (A @ v)
    if eps != 0.0:
        rows = np.arange(n)
        eta1 = np.zeros(2 * n)
        eta = potential_gradient_kernel(omega[2], phi, l, A, B, rows, rows, a, b)
        for k in range(n):
            eta1[k] = eta[k]
        u = u + eps * (eta1 - D_pinv @ (D @ eta1))
    return u, damped, sigma_min, np.nan


@dataclass
class NullSpaceController(Controller):
    """Eq. (15). eps: null-space gain [rad/s per unit of eta]."""

    eps: float = 0.05
    weights: PotentialWeights | None = None

    def __post_init__(self) -> None:
        super().__post_init__()
        if not math.isfinite(self.eps):
            raise ValueError(f"eps must be finite, got {self.eps!r}")
        if self.weights is None:
            self.weights = PotentialWeights.paper(self.geometry.half_length)

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """Eq. (15): u = D^+ A v + (I - D^+ D) eps eta1, eta1 = [eta; 0], D = [B, R E] (eq. (7)).

        eta = dV/dphi over all rows of A and B (controllers.manipulability). omega: (3,) [m, m, rad];
        phi: (n,) rad (both for eta); v: (3,) [m/s, m/s, rad/s]; A: (n, 3) [1, 1, m]; B: (n, n) m.
        Returns u = [thetadot; gammadot]: (2n,) rad/s. Compiled: :func:`null_space_u`.
        """
        u, damped, sigma_min, _ = null_space_u(omega, phi, v, A, B, self.common(), float(self.eps),
                                               float(self.weights.a), float(self.weights.b))
        self.record_solve(bool(damped), float(sigma_min))
        return u

    def compiled_law(self):
        empty = np.zeros(0, dtype=np.int64)
        return LAW_CODE, np.array([self.eps, self.weights.a, self.weights.b], dtype=float), empty, empty
