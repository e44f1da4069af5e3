"""The singularity-avoidance potential of eq. (11) and (15) and its analytic gradient eta = dV/dphi.

V = a det(A_r^T A_r) + b det(B_r B_r^T), where A_r, B_r are rows r of eq. (6)'s A and B. Which rows is a
decision (docs/paper-notes.md, "Which matrices V uses"): the composite law (11) uses all rows of A and the motion
rows of B (det(B B^T) of the full square B is the constant l^(2n)); the D null-space law (15) uses all rows of
both, so its B term has zero gradient.

The gradient follows Jacobi's formula d det M = tr(adj(M) dM). For M = A_r^T A_r (3 x 3, singular at the shapes
we steer away from) we use the adjugate, which stays finite at det M = 0; B_r B_r^T is always positive definite
(B is lower triangular with diagonal l, so any set of its rows is independent) and we use det(N) N^-1.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from snake.core.kinematics import constraint_matrix_derivatives

__all__ = ["PotentialWeights", "adjugate3", "potential", "potential_gradient"]


@dataclass(frozen=True, kw_only=True)
class PotentialWeights:
    """a [1/m^2] and b [1/m^(2m)] of V; the paper's a = 1/l^2, b = 0.1/l^6 (section 4)."""

    a: float
    b: float

    @classmethod
    def paper(cls, half_length: float) -> PotentialWeights:
        return cls(a=1.0 / half_length**2, b=0.1 / half_length**6)

    def __post_init__(self) -> None:
        for name in ("a", "b"):
            value = getattr(self, name)
            if not np.isfinite(value) or value < 0:
                raise ValueError(f"potential weight {name} must be finite and >= 0, got {value!r}")


def adjugate3(M: np.ndarray) -> np.ndarray:
    """Adjugate of a 3 x 3 matrix, adj(M) M = det(M) I: row k is the cross product of columns k+1 and k+2."""
    a, b, c = M[:, 0], M[:, 1], M[:, 2]
    return np.array([
        [b[1] * c[2] - b[2] * c[1], b[2] * c[0] - b[0] * c[2], b[0] * c[1] - b[1] * c[0]],
        [c[1] * a[2] - c[2] * a[1], c[2] * a[0] - c[0] * a[2], c[0] * a[1] - c[1] * a[0]],
        [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]],
    ])


def potential(A: np.ndarray, B: np.ndarray, rows_A: np.ndarray, rows_B: np.ndarray,
              weights: PotentialWeights) -> float:
    """V = a det(A_r^T A_r) + b det(B_r B_r^T) (eq. (11) text). A: (n, 3), B: (n, n); rows: 0-based indices."""
    Ar, Br = A[rows_A], B[rows_B]
    return float(weights.a * np.linalg.det(Ar.T @ Ar) + weights.b * np.linalg.det(Br @ Br.T))


def potential_gradient(omega: np.ndarray, phi: np.ndarray, half_length: float, A: np.ndarray, B: np.ndarray,
                       rows_A: np.ndarray, rows_B: np.ndarray, weights: PotentialWeights) -> np.ndarray:
    """eta = dV/dphi: (n,) [1/rad], omega held fixed, by Jacobi's formula with analytic dA/dphi, dB/dphi.

    d det(A_r^T A_r)/dphi_p = 2 sum_ik (A_r adj(A_r^T A_r))_ik dA_r[i, k, p];
    d det(B_r B_r^T)/dphi_p = 2 det(N) sum_ik (N^-1 B_r)_ik dB_r[i, k, p], N = B_r B_r^T.
    """
    dA, dB = constraint_matrix_derivatives(omega, phi, half_length)
    Ar = A[rows_A]
    G = Ar @ adjugate3(Ar.T @ Ar)  # (r, 3)
    eta = 2.0 * weights.a * np.einsum("ik,ikp->p", G, dA[rows_A])
    if weights.b > 0.0:
        Br = B[rows_B]
        N = Br @ Br.T
        X = np.linalg.solve(N, Br)  # N^-1 B_r, (r, n)
        eta += 2.0 * weights.b * np.linalg.det(N) * np.einsum("ik,ikp->p", X, dB[rows_B])
    return eta
