"""Case 2 of section 4: u1 = 0 and eq. (13) alone, R u2 = xi A (omegadot_d - K (omega - omega_d)).

With the joints still, every unit's roll carries its own row of eq. (6): the snake keeps its shape and moves as
a rigid body (Fig. 8). xi = 1 makes the head follow v exactly.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import C_ROLL_RADIUS, Controller
from snake.core.jit import njit

__all__ = ["RollOnlyController", "roll_only_u", "LAW_CODE"]

LAW_CODE = 1  # controllers.compiled.law_command


@njit
def roll_only_u(v: np.ndarray, A: np.ndarray, common: np.ndarray, xi: float):
    """Eq. (13) with u1 = 0, compiled: u = [0; xi A v / R]. v: (3,) [m/s, m/s, rad/s]; A: (n, 3) [1, 1, m].
    Returns (u (2n,) rad/s, False, nan, nan)."""
    n = A.shape[0]
    u = np.zeros(2 * n)
    u2 = xi * (A @ v) / common[C_ROLL_RADIUS]
    for i in range(n):
        u[n + i] = u2[i]
    return u, False, np.nan, np.nan


@dataclass
class RollOnlyController(Controller):
    """Eq. (13) with u1 = 0. xi: share of v given to the rolls (1 = all of it)."""

    xi: float = 1.0

    def __post_init__(self) -> None:
        super().__post_init__()
        if not math.isfinite(self.xi):
            raise ValueError(f"xi must be finite, got {self.xi!r}")

    def compute(self, omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray,
                B: np.ndarray) -> np.ndarray:
        """Eq. (13) with u1 = 0: u = [0; xi A v / R], every unit's roll carries its own row of eq. (6).

        omega: (3,) [m, m, rad] and phi: (n,) rad (unused: A holds the state); v: (3,) [m/s, m/s, rad/s];
        A: (n, 3) [1, 1, m]; B: (n, n) m (unused, the joints are still). Returns u: (2n,) rad/s.
        Compiled: :func:`roll_only_u`.
        """
        return roll_only_u(v, A, self.common(), float(self.xi))[0]

    def compiled_law(self):
        empty = np.zeros(0, dtype=np.int64)
        return LAW_CODE, np.array([float(self.xi)]), empty, empty
