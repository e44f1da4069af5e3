"""Damped least-squares solves used wherever the paper writes a pseudo-inverse.

Near a singular shape the plain pseudo-inverse of eq. (8), (11) or (15) (and the head-velocity solve of the
ideal backend) blows up. We use the variable-damping pseudo-inverse of Nakamura & Hanafusa (1986):

    M^+ = V diag(s_k / (s_k^2 + lambda^2)) U^T,  lambda^2 = lambda_max^2 (1 - (s_min / s_0)^2) if s_min < s_0,

so the solve is exact (lambda = 0) whenever the smallest singular value s_min is at least s_0, and the gain of
the weakest direction is bounded by 1 / (2 lambda) otherwise. ``s_0`` and ``lambda_max`` are in the units of M.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from snake.core.jit import njit, njit_borrowing

__all__ = ["DampedSolve", "damped_pinv", "damped_pinv_kernel", "jacobi_rows", "row_svd", "gram_det3", "JACOBI_MAX_ROWS",
           "damped_pinv_from_svd", "matvec", "matvec_into", "take_rows", "take_rows_into", "transpose", "all_finite",
           "wide3_gram_inverse", "wide3_gram_inverse_into",
           "GRAM_MIN_RATIO", "JacobiSVD", "AnySVD", "chosen_svd", "is_jacobi_choice",
           "rows_pinv_from_inverse", "ROWS_PINV_MAX_COND", "gram_rows", "largest_eigenvalue_psd", "cholesky_lower",
           "cholesky_solve", "cholesky_solve_in_place"]


@njit
def all_finite(x: np.ndarray) -> bool:
    """Whether every entry of the 1-d array x is finite (np.isfinite(x).all() without its two temporaries)."""
    for i in range(x.shape[0]):
        if not math.isfinite(x[i]):
            return False
    return True


@dataclass(frozen=True)
class DampedSolve:
    """Result of :func:`damped_pinv`: the (damped) pseudo-inverse and what the damping did."""

    pinv: np.ndarray  # (cols, rows)
    sigma_min: float  # smallest singular value of M, units of M
    damped: bool  # True where lambda > 0


# Small dense helpers for the compiled laws. Element loops, not numpy's ``@``, fancy indexing or ``.T`` copies:
# at these sizes (n = 3..50) a loop is faster than a BLAS call, and numba compiles each numpy construct into every
# caller at a cost of about 0.4-0.5 s per construct and caller (docs/compiled.md).
@njit
def matvec(M: np.ndarray, x: np.ndarray) -> np.ndarray:
    """M @ x for M (r, c) and x (c,): (r,), summed over the columns in order."""
    out = np.empty(M.shape[0])
    matvec_into(M, x, out)
    return out


@njit_borrowing
def matvec_into(M: np.ndarray, x: np.ndarray, out: np.ndarray) -> None:
    """out (r,) <- :func:`matvec` (M, x) (a compiled loop's buffer)."""
    r, c = M.shape
    for i in range(r):
        acc = 0.0
        for j in range(c):
            acc += M[i, j] * x[j]
        out[i] = acc


@njit
def take_rows(M: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """M[rows] for M (r, c) and int64 rows (k,): a (k, c) copy."""
    out = np.empty((rows.size, M.shape[1]))
    take_rows_into(M, rows, out)
    return out


@njit_borrowing
def take_rows_into(M: np.ndarray, rows: np.ndarray, out: np.ndarray) -> None:
    """out (k, c) <- :func:`take_rows` (M, rows) (a compiled loop's buffer)."""
    c = M.shape[1]
    for i in range(rows.size):
        for j in range(c):
            out[i, j] = M[rows[i], j]


@njit
def transpose(M: np.ndarray) -> np.ndarray:
    """M.T as a C-contiguous copy: (c, r) for M (r, c)."""
    r, c = M.shape
    out = np.empty((c, r))
    for i in range(r):
        for j in range(c):
            out[j, i] = M[i, j]
    return out


@njit
def gram_det3(M: np.ndarray) -> float:
    """det(M^T M) of a matrix with 3 columns, M: (r, 3) -> units of M^6; the 3 x 3 Gram matrix's determinant by
    cofactor expansion (r = 0 gives 0)."""
    g = np.zeros((3, 3))
    for i in range(M.shape[0]):
        for x in range(3):
            for y in range(3):
                g[x, y] += M[i, x] * M[i, y]
    return (g[0, 0] * (g[1, 1] * g[2, 2] - g[1, 2] * g[2, 1])
            - g[0, 1] * (g[1, 0] * g[2, 2] - g[1, 2] * g[2, 0])
            + g[0, 2] * (g[1, 0] * g[2, 1] - g[1, 1] * g[2, 0]))


_JACOBI_SWEEPS = 60  # one-sided Jacobi converges quadratically; small matrices need < 10 sweeps
_JACOBI_TOL = 1e-15  # rotate a pair while |w_i . w_j| > tol |w_i| |w_j| (about machine epsilon)


@njit
def jacobi_rows(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """One-sided Jacobi (Hestenes) orthogonalisation of the rows of M (k, L), k <= L.

    Returns (W (k, L), J (k, k), s (k,)) with M = J W, J orthogonal and the rows of W mutually orthogonal, so
    s_i = |W_i| are the singular values of M (unsorted) and M = J diag(s) (W / s)^T is its SVD. Jacobi keeps
    the small singular values to high relative accuracy (Demmel & Veselic 1992). Cost O(k^2 L) per sweep.
    """
    k, L = M.shape
    W = M.copy()
    J = np.zeros((k, k))
    for i in range(k):
        J[i, i] = 1.0
    for _ in range(_JACOBI_SWEEPS):
        rotated = False
        for i in range(k - 1):
            for j in range(i + 1, k):
                alpha = 0.0
                beta = 0.0
                gamma = 0.0
                for x in range(L):
                    alpha += W[i, x] * W[i, x]
                    beta += W[j, x] * W[j, x]
                    gamma += W[i, x] * W[j, x]
                if gamma == 0.0 or abs(gamma) <= _JACOBI_TOL * np.sqrt(alpha * beta):
                    continue
                rotated = True
                zeta = (beta - alpha) / (2.0 * gamma)
                t = (1.0 if zeta >= 0.0 else -1.0) / (abs(zeta) + np.sqrt(1.0 + zeta * zeta))
                c = 1.0 / np.sqrt(1.0 + t * t)
                sn = c * t
                for x in range(L):
                    wi = W[i, x]
                    wj = W[j, x]
                    W[i, x] = c * wi - sn * wj
                    W[j, x] = sn * wi + c * wj
                for x in range(k):  # M = J W stays true: J <- J R^T for W <- R W
                    ji = J[x, i]
                    jj = J[x, j]
                    J[x, i] = c * ji - sn * jj
                    J[x, j] = sn * ji + c * jj
        if not rotated:
            break
    s = np.empty(k)
    for i in range(k):
        acc = 0.0
        for x in range(L):
            acc += W[i, x] * W[i, x]
        s[i] = np.sqrt(acc)
    return W, J, s


JACOBI_MAX_ROWS = 8  # row_svd: Jacobi up to this many rows (no LAPACK call overhead), LAPACK gesdd above


@njit(inline="always")
def row_svd(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """SVD of M (k, L), k <= L, in the form of :func:`jacobi_rows`: (W (k, L), J (k, k), s (k,)) with M = J W,
    J orthogonal, the rows of W orthogonal with norms s. Jacobi for k <= JACOBI_MAX_ROWS (a few hundred flops,
    no library call), LAPACK's divide and conquer (np.linalg.svd, O(k^2 L) with a small constant) above, where
    Jacobi's sweeps cost several times more (n = 50: ~4 ms against ~0.4 ms per call here)."""
    if M.shape[0] <= JACOBI_MAX_ROWS:
        return jacobi_rows(M)
    U, s, Vt = np.linalg.svd(M, full_matrices=False)
    W = np.empty_like(Vt)
    for i in range(s.size):
        for x in range(Vt.shape[1]):
            W[i, x] = s[i] * Vt[i, x]
    return W, U, s


class JacobiSVD(NamedTuple):
    """Compile-time choice for :func:`chosen_svd`: :func:`jacobi_rows` only (for at most JACOBI_MAX_ROWS rows),
    so a caller that never decomposes more rows does not compile LAPACK's SVD (about 1.5 s of a cold start)."""

    rows: int = JACOBI_MAX_ROWS


class AnySVD(NamedTuple):
    """Compile-time choice for :func:`chosen_svd`: :func:`row_svd` (Jacobi up to JACOBI_MAX_ROWS rows, LAPACK
    above)."""

    rows: int = -1


def is_jacobi_choice(choice) -> bool:
    """Whether the numba type ``choice`` (of an overload's argument) is :class:`JacobiSVD`: the typing-time test of
    the overloads that compile one branch per choice (:func:`chosen_svd`, the composite law's solver)."""
    return isinstance(choice, types.BaseNamedTuple) and choice.instance_class is JacobiSVD


def chosen_svd(choice, M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """:func:`row_svd` of M (k, L), k <= L, by the algorithm of ``choice`` (JacobiSVD or AnySVD, resolved when
    the compiled caller is compiled; Jacobi for any k under JacobiSVD). Compiled callers only."""
    raise NotImplementedError("chosen_svd is called from compiled code only")


@overload(chosen_svd, inline="always")
def _chosen_svd(choice, M):
    if is_jacobi_choice(choice):
        def impl(choice, M):
            return jacobi_rows(M)
    else:
        def impl(choice, M):
            return row_svd(M)
    return impl


@njit(inline="always")
def damped_pinv_kernel(M: np.ndarray, sigma_threshold: float, lambda_max: float) -> tuple[np.ndarray, float, bool]:
    """Compiled variable-damping pseudo-inverse: M (r, c) float64 -> (M^+ (c, r), sigma_min, damped).

    sigma_min is the smallest singular value of M (units of M; 0 for an empty M); damped is True where
    lambda > 0. The SVD of :func:`row_svd` (on M for a wide M, on M^T for a tall one), then
    :func:`damped_pinv_from_svd`. See :func:`damped_pinv`.
    """
    r, c = M.shape
    tall = r > c
    W, J, s = row_svd(transpose(M) if tall else M)
    return damped_pinv_from_svd(W, J, s, tall, sigma_threshold, lambda_max)


@njit
def damped_pinv_from_svd(W: np.ndarray, J: np.ndarray, s: np.ndarray, tall: bool, sigma_threshold: float,
                         lambda_max: float) -> tuple[np.ndarray, float, bool]:
    """The variable-damping pseudo-inverse from the SVD (W (k, L), J (k, k), s (k,)) of :func:`row_svd` of M
    (wide, k <= L) or of M^T (``tall``): (M^+, sigma_min, damped) as :func:`damped_pinv_kernel`. With
    M = J diag(s) Q^T, W = diag(s) Q^T: M^+ = Q diag(s / (s^2 + lambda^2)) J^T = W^T diag(1 / (s^2 + lambda^2)) J^T
    (a law that needs the same SVD for something else, as eq. (11)'s B_m, computes it once)."""
    k = s.size
    sigma_min = s[0] if k > 0 else 0.0
    for i in range(1, k):
        if s[i] < sigma_min or s[i] != s[i]:  # a nan propagates, as in numpy's min
            sigma_min = s[i]
    if sigma_min >= sigma_threshold:
        lam2 = 0.0
    else:
        lam2 = lambda_max**2 * (1.0 - (sigma_min / sigma_threshold) ** 2)
    weight = np.empty(k)
    for i in range(k):
        d = s[i] * s[i] + lam2
        # exactly rank-deficient and undamped (threshold 0): drop those directions
        weight[i] = 1.0 / d if d > 0.0 else 0.0
    L = W.shape[1]
    P = np.zeros((L, k))  # pinv of the Jacobi-decomposed matrix: W^T diag(weight) J^T
    for x in range(L):
        for y in range(k):
            acc = 0.0
            for i in range(k):
                acc += W[i, x] * weight[i] * J[y, i]
            P[x, y] = acc
    return (transpose(P) if tall else P), sigma_min, lam2 > 0.0


GRAM_MIN_RATIO = 1e-4
""":func:`wide3_gram_inverse` declines where its lower bound of lambda_min(M M^T) is below this share of the
trace: cond(M M^T) <= 1e4 where it answers, so its results differ from the SVD's by ~1e4 eps relative."""

_THRESHOLD_MARGIN = 1e-6  # relative: answer only where sigma_min clears sigma_threshold by this


@njit
def wide3_gram_inverse(M: np.ndarray, sigma_threshold: float) -> tuple[bool, np.ndarray, float, float]:
    """For M (3, L), L >= 3, the exact (undamped) pseudo-inverse by the Gram matrix N = M M^T, where that is
    safe: (ok, X = N^-1 M (3, L), det N [units of M^6], sigma_min [units of M]); M^+ = X^T.

    ok is False (the rest unspecified: take the SVD path, :func:`row_svd`) unless lambda_min(N) >= det N / e2(N)
    (e2: the sum of N's principal 2 x 2 minors) is at least sigma_threshold^2 (so the damped solve would not
    damp) and GRAM_MIN_RATIO tr N. N^-1 = adj(N) / det N; sigma_min = sqrt of N's smallest eigenvalue by the
    closed form of a symmetric 3 x 3 (Smith 1961: q + 2 p cos(acos(r) / 3 + 2 pi / 3)).
    """
    X = np.empty((3, M.shape[1]))
    ok, det, sigma_min = wide3_gram_inverse_into(M, sigma_threshold, X)
    return ok, X, det, sigma_min


@njit_borrowing
def wide3_gram_inverse_into(M: np.ndarray, sigma_threshold: float, X: np.ndarray) -> tuple[bool, float, float]:
    """:func:`wide3_gram_inverse` with X (3, L) given (a compiled loop's buffer): (ok, det N, sigma_min)."""
    L = M.shape[1]
    n00 = 0.0
    n01 = 0.0
    n02 = 0.0
    n11 = 0.0
    n12 = 0.0
    n22 = 0.0
    for x in range(L):
        a = M[0, x]
        b = M[1, x]
        c = M[2, x]
        n00 += a * a
        n01 += a * b
        n02 += a * c
        n11 += b * b
        n12 += b * c
        n22 += c * c
    c00 = n11 * n22 - n12 * n12  # cofactors of the symmetric N: adj(N)
    c01 = n02 * n12 - n01 * n22
    c02 = n01 * n12 - n02 * n11
    c11 = n00 * n22 - n02 * n02
    c12 = n01 * n02 - n00 * n12
    c22 = n00 * n11 - n01 * n01
    det = n00 * c00 + n01 * c01 + n02 * c02
    trace = n00 + n11 + n22
    lower = det / (c00 + c11 + c22)  # nan or inf where N is singular: declined below
    if not (lower >= sigma_threshold * sigma_threshold * (1.0 + _THRESHOLD_MARGIN) and lower >= GRAM_MIN_RATIO * trace):
        return False, det, 0.0
    for x in range(L):
        a = M[0, x]
        b = M[1, x]
        c = M[2, x]
        X[0, x] = (c00 * a + c01 * b + c02 * c) / det
        X[1, x] = (c01 * a + c11 * b + c12 * c) / det
        X[2, x] = (c02 * a + c12 * b + c22 * c) / det
    q = trace / 3.0
    off = n01 * n01 + n02 * n02 + n12 * n12
    p2 = (n00 - q) ** 2 + (n11 - q) ** 2 + (n22 - q) ** 2 + 2.0 * off
    if p2 <= 0.0:  # N = q I
        return True, det, math.sqrt(q)
    p = math.sqrt(p2 / 6.0)
    b00 = (n00 - q) / p
    b11 = (n11 - q) / p
    b22 = (n22 - q) / p
    b01 = n01 / p
    b02 = n02 / p
    b12 = n12 / p
    r = 0.5 * (b00 * (b11 * b22 - b12 * b12) - b01 * (b01 * b22 - b12 * b02) + b02 * (b01 * b12 - b11 * b02))
    angle = math.acos(min(1.0, max(-1.0, r))) / 3.0
    smallest = q + 2.0 * p * math.cos(angle + 2.0 * math.pi / 3.0)
    return True, det, math.sqrt(max(smallest, 0.0))


def damped_pinv(M: np.ndarray, sigma_threshold: float, lambda_max: float) -> DampedSolve:
    """Variable-damping pseudo-inverse of M: (r, c) -> (c, r); exact where sigma_min >= sigma_threshold.

    The number of singular values is min(r, c); for a wide M this is the row space (the minimum-norm
    solution D^+ = D^T (D D^T)^-1 of eq. (8)), for a tall M the least-squares solution. Compiled:
    :func:`damped_pinv_kernel`.
    """
    pinv, sigma_min, damped = damped_pinv_kernel(np.ascontiguousarray(M, dtype=np.float64), float(sigma_threshold),
                                                 float(lambda_max))
    return DampedSolve(pinv=pinv, sigma_min=float(sigma_min), damped=bool(damped))


ROWS_PINV_MAX_COND = 1e4
""":func:`rows_pinv_from_inverse` declines where its bound of cond(C) exceeds this: the projection off span(C)
then keeps ~1e4 eps relative accuracy (1e-12), as the Gram paths above."""


@njit
def rows_pinv_from_inverse(Minv: np.ndarray, rows: np.ndarray, others: np.ndarray,
                           max_cond: float) -> tuple[bool, np.ndarray, float]:
    """The pseudo-inverse of the rows M_r = M[rows] (r, n) of an invertible M (n, n), given Minv = M^-1, without
    an SVD: (ok, X = (M_r^+)^T = (M_r M_r^T)^-1 M_r (r, n), det(M_r M_r^T) / det(M)^2). ``others`` (k,) are the
    rows not in ``rows`` (r + k = n), both int64.

    With C = Minv[:, others] (n, k): M_r C = 0 and C has rank k, so C spans the null space of M_r, and
    M_r Minv[:, rows] = I_r. The minimum-norm solution of M_r x = e_i is therefore column rows[i] of Minv with
    its component in span(C) removed: X_i = (I - Q Q^T) Minv[:, rows[i]], Q R = C by modified Gram-Schmidt twice
    (orthogonal to working precision). Jacobi's complementary-minor identity for the pair M M^T, (M M^T)^-1 =
    Minv^T Minv gives det(M_r M_r^T) = det(M M^T) det(C^T C) = det(M)^2 prod_i R_ii^2. Cost O(n^2 k).

    ok is False (X unspecified: take the SVD) where ||R||_F ||R^-1||_F, a bound of cond(C), exceeds max_cond.
    """
    n = Minv.shape[0]
    r = rows.size
    k = others.size
    X = np.empty((r, n))
    Q = np.empty((k, n))  # rows: orthonormal basis of span(C)
    Rm = np.zeros((k, k))
    for a in range(k):
        for x in range(n):
            Q[a, x] = Minv[x, others[a]]
        for _ in range(2):  # modified Gram-Schmidt, applied twice ("twice is enough", Giraud et al. 2005)
            for b in range(a):
                dot = 0.0
                for x in range(n):
                    dot += Q[b, x] * Q[a, x]
                Rm[b, a] += dot
                for x in range(n):
                    Q[a, x] -= dot * Q[b, x]
        norm = 0.0
        for x in range(n):
            norm += Q[a, x] * Q[a, x]
        norm = math.sqrt(norm)
        Rm[a, a] = norm
        if not norm > 0.0:
            return False, X, 0.0
        for x in range(n):
            Q[a, x] /= norm
    # cond(C) = cond(R) <= ||R||_F ||R^-1||_F; R^-1 by back substitution, column by column
    Rinv = np.zeros((k, k))
    frob_r = 0.0
    frob_inv = 0.0
    for j in range(k):
        Rinv[j, j] = 1.0 / Rm[j, j]
        for i in range(j - 1, -1, -1):
            acc = 0.0
            for p in range(i + 1, j + 1):
                acc += Rm[i, p] * Rinv[p, j]
            Rinv[i, j] = -acc / Rm[i, i]
        for i in range(j + 1):
            frob_r += Rm[i, j] * Rm[i, j]
            frob_inv += Rinv[i, j] * Rinv[i, j]
    if not math.sqrt(frob_r * frob_inv) <= max_cond:
        return False, X, 0.0
    det_ratio = 1.0
    for a in range(k):
        det_ratio *= Rm[a, a] * Rm[a, a]
    w = np.empty(k)
    for i in range(r):
        col = rows[i]
        for a in range(k):
            dot = 0.0
            for x in range(n):
                dot += Q[a, x] * Minv[x, col]
            w[a] = dot
        for x in range(n):
            acc = Minv[x, col]
            for a in range(k):
                acc -= Q[a, x] * w[a]
            X[i, x] = acc
    return True, X, det_ratio


_POWER_ITERATIONS = 500  # power iteration's cap; converged runs need 15-60 at the ratios met here
_POWER_TOL = 1e-14  # relative change of the Rayleigh quotient between iterations


@njit
def gram_rows(X: np.ndarray) -> np.ndarray:
    """G = X X^T (r, r) for X (r, c), symmetric to the bit (each pair summed once, over the columns in order)."""
    r, c = X.shape
    G = np.empty((r, r))
    for i in range(r):
        for j in range(i + 1):
            acc = 0.0
            for x in range(c):
                acc += X[i, x] * X[j, x]
            G[i, j] = acc
            G[j, i] = acc
    return G


@njit
def largest_eigenvalue_psd(G: np.ndarray) -> tuple[float, bool]:
    """The largest eigenvalue of a symmetric positive semi-definite G (r, r) by power iteration: (value,
    converged). Starts from the column of G with the largest diagonal entry; the Rayleigh quotient
    v^T G v / v^T v rises monotonically to the value (it is a lower bound at every step) and its error falls as
    (lambda_2 / lambda_1)^(2 k). converged: its relative change fell below _POWER_TOL within _POWER_ITERATIONS
    (a cluster at the top converges slowly: the caller takes another path where it does not)."""
    r = G.shape[0]
    if r == 0:
        return 0.0, True
    best = 0
    for i in range(1, r):
        if G[i, i] > G[best, best]:
            best = i
    v = np.empty(r)
    for i in range(r):
        v[i] = G[i, best]
    w = np.empty(r)
    value = 0.0
    for _ in range(_POWER_ITERATIONS):
        vv = 0.0
        vw = 0.0
        for i in range(r):
            acc = 0.0
            for j in range(r):
                acc += G[i, j] * v[j]
            w[i] = acc
            vv += v[i] * v[i]
            vw += v[i] * acc
        if not vv > 0.0:
            return 0.0, True
        new = vw / vv
        scale = 0.0
        for i in range(r):
            scale = max(scale, abs(w[i]))
        if not scale > 0.0:
            return 0.0, True
        for i in range(r):
            v[i] = w[i] / scale
        if abs(new - value) <= _POWER_TOL * new:
            return new, True
        value = new
    return value, False


@njit
def cholesky_lower(K: np.ndarray) -> tuple[np.ndarray, bool]:
    """K = L L^T for a symmetric positive definite K (r, r): (L lower triangular, ok); ok False where a pivot is
    not positive."""
    r = K.shape[0]
    L = np.zeros((r, r))
    for j in range(r):
        d = K[j, j]
        for p in range(j):
            d -= L[j, p] * L[j, p]
        if not d > 0.0:
            return L, False
        d = math.sqrt(d)
        L[j, j] = d
        for i in range(j + 1, r):
            acc = K[i, j]
            for p in range(j):
                acc -= L[i, p] * L[j, p]
            L[i, j] = acc / d
    return L, True


@njit
def cholesky_solve(L: np.ndarray, y: np.ndarray) -> np.ndarray:
    """x with L L^T x = y, L (r, r) from :func:`cholesky_lower`, y (r,): forward then back substitution
    (:func:`cholesky_solve_in_place` on a copy of y)."""
    x = y.copy()
    cholesky_solve_in_place(L, x)
    return x


@njit_borrowing
def cholesky_solve_in_place(L: np.ndarray, y: np.ndarray) -> None:
    """y (r,) <- x with L L^T x = y, L (r, r) from :func:`cholesky_lower`: forward substitution into y, then back
    substitution into y (each entry is overwritten only after its last use)."""
    r = y.size
    for i in range(r):
        acc = y[i]
        for p in range(i):
            acc -= L[i, p] * y[p]
        y[i] = acc / L[i, i]
    for i in range(r - 1, -1, -1):
        acc = y[i]
        for p in range(i + 1, r):
            acc -= L[p, i] * y[p]
        y[i] = acc / L[i, i]
