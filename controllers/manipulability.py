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

from snake.core.jit import njit, njit_borrowing
from snake.core.kinematics import sine_prefix_into
from snake.core.linalg import row_svd, take_rows

__all__ = ["PotentialWeights", "adjugate3", "potential", "potential_gradient", "potential_gradient_kernel",
           "potential_gradient_svd", "potential_gradient_gram", "potential_gradient_gram_into",
           "gram_inverse_from_svd"]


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


@njit
def adjugate3(M: np.ndarray) -> np.ndarray:
    """Adjugate of a 3 x 3 matrix, adj(M) M = det(M) I: row k is the cross product of columns k+1 and k+2."""
    a0, a1, a2 = M[0, 0], M[1, 0], M[2, 0]
    b0, b1, b2 = M[0, 1], M[1, 1], M[2, 1]
    c0, c1, c2 = M[0, 2], M[1, 2], M[2, 2]
    out = np.empty((3, 3))
    out[0, 0], out[0, 1], out[0, 2] = b1 * c2 - b2 * c1, b2 * c0 - b0 * c2, b0 * c1 - b1 * c0
    out[1, 0], out[1, 1], out[1, 2] = c1 * a2 - c2 * a1, c2 * a0 - c0 * a2, c0 * a1 - c1 * a0
    out[2, 0], out[2, 1], out[2, 2] = a1 * b2 - a2 * b1, a2 * b0 - a0 * b2, a0 * b1 - a1 * b0
    return out


def potential(A: np.ndarray, B: np.ndarray, rows_A: np.ndarray, rows_B: np.ndarray,
              weights: PotentialWeights) -> float:
    """V = a det(A_r^T A_r) + b det(B_r B_r^T) (eq. (11) text). A: (n, 3), B: (n, n); rows: 0-based indices."""
    Ar, Br = A[rows_A], B[rows_B]
    return float(weights.a * np.linalg.det(Ar.T @ Ar) + weights.b * np.linalg.det(Br @ Br.T))


@njit(inline="always")
def potential_gradient_kernel(theta_h: float, phi: np.ndarray, half_length: float, A: np.ndarray, B: np.ndarray,
                              rows_A: np.ndarray, rows_B: np.ndarray, a: float, b: float) -> np.ndarray:
    """Compiled :func:`potential_gradient`: theta_h rad, phi (n,) rad, l m, A (n, 3), B (n, n), rows int64
    0-based, weights a [1/m^2] and b [1/m^(2m)]. Returns eta: (n,) [1/rad]. The SVD of B_r
    (snake.core.linalg.row_svd), then :func:`potential_gradient_svd`."""
    if b > 0.0:
        W, J, s = row_svd(take_rows(B, rows_B))
    else:  # the B term is off: no SVD needed
        W, J, s = np.empty((0, phi.size)), np.empty((0, 0)), np.empty(0)
    return potential_gradient_svd(theta_h, phi, half_length, A, rows_A, rows_B, a, b, W, J, s)


@njit
def potential_gradient_svd(theta_h: float, phi: np.ndarray, half_length: float, A: np.ndarray,
                           rows_A: np.ndarray, rows_B: np.ndarray, a: float, b: float, W: np.ndarray,
                           J: np.ndarray, s: np.ndarray) -> np.ndarray:
    """eta = dV/dphi (n,) [1/rad] given the SVD B_r = J W, s = row norms of W (snake.core.linalg.row_svd) of the
    rows rows_B of B (a law that inverts the same B_r computes it once); other arguments as
    :func:`potential_gradient_kernel`.

    The contractions with dA/dphi and dB/dphi use their structure (snake.core.kinematics.
    constraint_matrix_derivatives) instead of the (n, 3, n) and (n, n, n) arrays: with P_i(q) of
    sine_prefix_kernel, sum_k X_ik dB[r_i, k, p] = -2l [p <= r_i] (P_{r_i}(p) C1_i(p) - C2_i(p)), where
    C1_i(p) = sum_{k<p} X_ik and C2_i(p) = sum_{k<p} X_ik P_{r_i}(k), so the cost is O(n^2), not O(n^3).
    N^-1 B_r and det N come from the SVD B_r = J W (snake.core.linalg.row_svd): N = J diag(s^2) J^T, so
    N^-1 B_r = J diag(1/s^2) W.
    """
    det_N, X = gram_inverse_from_svd(W, J, s, b > 0.0)
    return potential_gradient_gram(theta_h, phi, half_length, A, rows_A, rows_B, a, b, det_N, X)


@njit
def gram_inverse_from_svd(W: np.ndarray, J: np.ndarray, s: np.ndarray, wanted: bool) -> tuple[float, np.ndarray]:
    """(det N, N^-1 M (k, L)) for N = M M^T from the SVD M = J W, s = row norms of W (snake.core.linalg.row_svd):
    N = J diag(s^2) J^T, so N^-1 M = J diag(1/s^2) W. Not ``wanted``: (1, zeros)."""
    rb = s.size
    det_N = 1.0
    X = np.zeros((rb, W.shape[1]))
    if wanted:
        for i in range(rb):
            det_N *= s[i] * s[i]
        for i in range(rb):
            for k in range(rb):
                w = J[i, k] / (s[k] * s[k])
                for x in range(W.shape[1]):
                    X[i, x] += w * W[k, x]
    return det_N, X


@njit
def potential_gradient_gram(theta_h: float, phi: np.ndarray, half_length: float, A: np.ndarray,
                            rows_A: np.ndarray, rows_B: np.ndarray, a: float, b: float, det_N: float,
                            X: np.ndarray) -> np.ndarray:
    """eta = dV/dphi (n,) [1/rad] given det N [m^(2m)] and X = N^-1 B_r (m, n) [1/m], N = B_r B_r^T, of the
    rows rows_B of B (unused where b = 0); other arguments as :func:`potential_gradient_kernel`. A must be
    eq. (6)'s A at (theta_h, phi): cos psi and sin psi are read from its first two columns.
    See :func:`potential_gradient_svd` for the O(n^2) contractions; :func:`potential_gradient_gram_into` into
    new arrays."""
    n = phi.size
    eta = np.empty(n)
    potential_gradient_gram_into(theta_h, phi, half_length, A, rows_A, rows_B, a, b, det_N, X, np.empty(n),
                                 np.empty(n), np.empty((n, n)), eta)
    return eta


@njit_borrowing
def potential_gradient_gram_into(theta_h: float, phi: np.ndarray, half_length: float, A: np.ndarray,
                                 rows_A: np.ndarray, rows_B: np.ndarray, a: float, b: float, det_N: float,
                                 X: np.ndarray, c: np.ndarray, sn: np.ndarray, P: np.ndarray,
                                 eta: np.ndarray) -> None:
    """eta (n,) [1/rad] <- :func:`potential_gradient_gram` of the same arguments, with its workspace given (a
    compiled loop's buffers, no allocation): c, sn (n,) <- cos psi, sin psi read from A; P (n, n) <- the sine
    prefixes (snake.core.kinematics.sine_prefix_into)."""
    n = phi.size
    l = half_length
    for k in range(n):  # cos psi, sin psi from A's first two columns [sin psi_i, -cos psi_i] (eq. (6))
        c[k] = -A[k, 1]
        sn[k] = A[k, 0]
        eta[k] = 0.0
    ch = np.cos(theta_h)
    sh = np.sin(theta_h)
    sine_prefix_into(c, sn, P)
    r = rows_A.size
    m00 = 0.0  # M = A_r^T A_r (symmetric: m10 = m01 etc. to the bit)
    m01 = 0.0
    m02 = 0.0
    m11 = 0.0
    m12 = 0.0
    m22 = 0.0
    for i in range(r):
        ri = rows_A[i]
        m00 += A[ri, 0] * A[ri, 0]
        m01 += A[ri, 0] * A[ri, 1]
        m02 += A[ri, 0] * A[ri, 2]
        m11 += A[ri, 1] * A[ri, 1]
        m12 += A[ri, 1] * A[ri, 2]
        m22 += A[ri, 2] * A[ri, 2]
    # adj(M) as adjugate3 computes it (row k: cross product of columns k+1 and k+2), M symmetric
    j00, j01, j02 = m11 * m22 - m12 * m12, m12 * m02 - m01 * m22, m01 * m12 - m11 * m02
    j10, j11, j12 = m12 * m02 - m22 * m01, m22 * m00 - m02 * m02, m02 * m01 - m12 * m00
    j20, j21, j22 = m01 * m12 - m02 * m11, m02 * m01 - m00 * m12, m00 * m11 - m01 * m01
    for i in range(r):
        ri = rows_A[i]
        g0 = A[ri, 0] * j00 + A[ri, 1] * j10 + A[ri, 2] * j20  # G = A_r adj(A_r^T A_r)
        g1 = A[ri, 0] * j01 + A[ri, 1] * j11 + A[ri, 2] * j21
        g2 = A[ri, 0] * j02 + A[ri, 1] * j12 + A[ri, 2] * j22
        base = g0 * c[ri] + g1 * sn[ri] - g2 * 2.0 * l * (sh * c[ri] - ch * sn[ri])  # sin(theta_h - psi_i)
        for p in range(ri + 1):
            eta[p] += 2.0 * a * (base + g2 * 2.0 * l * P[ri, p])
    if b > 0.0:
        rb = rows_B.size
        scale = 2.0 * b * det_N * (-2.0 * l)
        for i in range(rb):
            ri = rows_B[i]
            c1 = 0.0
            c2 = 0.0
            for p in range(ri + 1):
                eta[p] += scale * (P[ri, p] * c1 - c2)  # sums over k < p
                c1 += X[i, p]
                c2 += X[i, p] * P[ri, p]


def potential_gradient(omega: np.ndarray, phi: np.ndarray, half_length: float, A: np.ndarray, B: np.ndarray,
                       rows_A: np.ndarray, rows_B: np.ndarray, weights: PotentialWeights) -> np.ndarray:
    """eta = dV/dphi: (n,) [1/rad], omega held fixed, by Jacobi's formula with analytic dA/dphi, dB/dphi.

    d det(A_r^T A_r)/dphi_p = 2 sum_ik (A_r adj(A_r^T A_r))_ik dA_r[i, k, p];
    d det(B_r B_r^T)/dphi_p = 2 det(N) sum_ik (N^-1 B_r)_ik dB_r[i, k, p], N = B_r B_r^T.
    Compiled: :func:`potential_gradient_kernel`.
    """
    return potential_gradient_kernel(
        float(np.asarray(omega, dtype=float)[2]), np.ascontiguousarray(phi, dtype=np.float64), float(half_length),
        np.ascontiguousarray(A, dtype=np.float64), np.ascontiguousarray(B, dtype=np.float64),
        np.asarray(rows_A, dtype=np.int64), np.asarray(rows_B, dtype=np.int64), float(weights.a), float(weights.b))
