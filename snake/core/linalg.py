"""Damped least-squares solves used wherever the paper writes a pseudo-inverse.

Near a singular shape the plain pseudo-inverse of eq. (8), (11) or (15) (and the head-velocity solve of the
ideal backend) blows up. We use the variable-damping pseudo-inverse of Nakamura & Hanafusa (1986):

    M^+ = V diag(s_k / (s_k^2 + lambda^2)) U^T,  lambda^2 = lambda_max^2 (1 - (s_min / s_0)^2) if s_min < s_0,

so the solve is exact (lambda = 0) whenever the smallest singular value s_min is at least s_0, and the gain of
the weakest direction is bounded by 1 / (2 lambda) otherwise. ``s_0`` and ``lambda_max`` are in the units of M.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from numba import njit

__all__ = ["DampedSolve", "damped_pinv", "damped_pinv_kernel"]


@dataclass(frozen=True)
class DampedSolve:
    """Result of :func:`damped_pinv`: the (damped) pseudo-inverse and what the damping did."""

    pinv: np.ndarray  # (cols, rows)
    sigma_min: float  # smallest singular value of M, units of M
    damped: bool  # True where lambda > 0


@njit(cache=True)
def damped_pinv_kernel(M: np.ndarray, sigma_threshold: float, lambda_max: float) -> tuple[np.ndarray, float, bool]:
    """Compiled variable-damping pseudo-inverse: M (r, c) float64 -> (M^+ (c, r), sigma_min, damped).

    sigma_min is the smallest singular value of M (units of M; 0 for an empty M); damped is True where
    lambda > 0. See :func:`damped_pinv`.
    """
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    k = s.size
    sigma_min = s[k - 1] if k > 0 else 0.0
    if sigma_min >= sigma_threshold:
        lam2 = 0.0
    else:
        lam2 = lambda_max**2 * (1.0 - (sigma_min / sigma_threshold) ** 2)
    gain = np.empty(k)
    for i in range(k):
        if lam2 > 0.0:
            g = s[i] / (s[i] ** 2 + lam2) if s[i] > 0.0 else 0.0
        else:
            g = 1.0 / s[i] if s[i] != 0.0 else np.inf
        # exactly rank-deficient and undamped (threshold 0): drop those directions
        gain[i] = g if np.isfinite(g) else 0.0
    scaled = np.ascontiguousarray(Vt.T) * gain  # (c, k): column i of V times gain i
    return scaled @ np.ascontiguousarray(U.T), sigma_min, lam2 > 0.0


def damped_pinv(M: np.ndarray, sigma_threshold: float, lambda_max: float) -> DampedSolve:
    """Variable-damping pseudo-inverse of M: (r, c) -> (c, r); exact where sigma_min >= sigma_threshold.

    The number of singular values is min(r, c); for a wide M this is the row space (the minimum-norm
    solution D^+ = D^T (D D^T)^-1 of eq. (8)), for a tall M the least-squares solution. Compiled:
    :func:`damped_pinv_kernel`.
    """
    pinv, sigma_min, damped = damped_pinv_kernel(np.ascontiguousarray(M, dtype=np.float64), float(sigma_threshold),
                                                 float(lambda_max))
    return DampedSolve(pinv=pinv, sigma_min=float(sigma_min), damped=bool(damped))
