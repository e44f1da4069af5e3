"""Eq. (15): u = D^+ A v + (I - D^+ D) eps eta1, eta1 = [eta; 0], D = [B, R E].

eta = dV/dphi with V = a det(A^T A) + b det(B B^T) over all rows; the B term is constant (l^(2n)) and adds no
gradient. The paper reports (Fig. 11) that the rolls then carry most of the motion.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import Controller
from controllers.manipulability import PotentialWeights, potential_gradient
from snake.core.kinematics import drive_matrix

__all__ = ["NullSpaceController"]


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
        self.all_rows = np.arange(self.n_units)

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """Eq. (15): u = D^+ A v + (I - D^+ D) eps eta1, eta1 = [eta; 0], D = [B, R E] (eq. (7)).

        eta = dV/dphi over all rows of A and B (controllers.manipulability). omega: (3,) [m, m, rad];
        phi: (n,) rad (both for eta); v: (3,) [m/s, m/s, rad/s]; A: (n, 3) [1, 1, m]; B: (n, n) m.
        Returns u = [thetadot; gammadot]: (2n,) rad/s.
        """
        D = drive_matrix(B, self.geometry.roll_radius)
        D_pinv = self.pinv(D)
        u = D_pinv @ (A @ v)
        if self.eps != 0.0:
            eta = potential_gradient(omega, phi, self.geometry.half_length, A, B, self.all_rows,
                                     self.all_rows, self.weights)
            eta1 = np.concatenate([eta, np.zeros(self.n_units)])
            u = u + self.eps * (eta1 - D_pinv @ (D @ eta1))
        return u
