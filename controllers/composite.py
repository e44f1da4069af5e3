"""Composite motion, eq. (11)-(14): joints through the motion rows and their null space, rolls absorb the
configuration rows and share the motion.

    (11) u1 = B_m^+ A_m (c_j v) + (I - B_m^+ B_m) eps eta
    (12) R u2s = A_s omegadot - B_s u1,  omegadot = (c_j + c_r) v (what the motion rows make the head do)
    (13) R u2m = xi A_m v -> c_r A_m v
    (14) u2 = u2s + u2m
with v = omegadot_d - K (omega - omega_d), eta = dV/dphi, V = a det(A^T A) + b det(B_m B_m^T), and the shares
(c_j, c_r) of the three readings of how (13) combines with (11) (docs/paper-notes.md):

* ``split="literal"``: (1, xi), as printed. Joints and rolls each deliver v: the head moves at (1 + xi) v.
* ``split="normalised"`` (default): (1, xi) / (1 + xi). Both terms as printed, scaled so the head moves at v.
* ``split="complementary"``: (1 - xi, xi). xi is the rolls' share; with the paper's xi = 1 the joints keep only
  the null-space term.
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import NamedTuple

import numpy as np
from numba import types
from numba.extending import overload

from controllers.base import C_HALF_LENGTH, C_LAMBDA_MAX, C_ROLL_RADIUS, C_SIGMA_THRESHOLD, Geometry
from controllers.law import LawOptions, LawSpec, Packed
from controllers.manipulability import PotentialWeights, gram_inverse_from_svd, potential_gradient_gram_into
from snake.core.jit import njit, njit_borrowing
from snake.core.kinematics import b_inverse_from_cs
from snake.core.linalg import (
    ROWS_PINV_MAX_COND,
    AnySVD,
    JacobiSVD,
    cholesky_lower,
    cholesky_solve_in_place,
    chosen_svd,
    damped_pinv_from_svd,
    gram_rows,
    is_jacobi_choice,
    largest_eigenvalue_psd,
    matvec_into,
    rows_pinv_from_inverse,
    take_rows_into,
    transpose,
    wide3_gram_inverse_into,
)

__all__ = ["CompositeOptions", "split_rows", "composite_u", "composite_u_into", "composite_work", "motion_rows_pinv",
           "solver_choice", "LAW"]

_EPS, _JOINT_SHARE, _ROLL_SHARE, _A, _B = range(5)  # the packed floats; index_a: rows s, index_b: rows m

SPLITS = ("complementary", "literal", "normalised")


def split_rows(n_units: int, configuration_rows: tuple[int, ...]) -> tuple[np.ndarray, np.ndarray]:
    """Paper rows (1-based) of the configuration set s -> (s, m) as sorted 0-based index arrays.

    Raises ValueError for rows outside 1..n, duplicates, or fewer than 3 motion rows (eq. (7) needs m >= 3 for
    the head pose to be controllable and observable).
    """
    rows = tuple(configuration_rows)
    bad = [r for r in rows if not isinstance(r, (int, np.integer)) or not 1 <= r <= n_units]
    if bad:
        raise ValueError(f"configuration_rows must be paper rows in 1..{n_units}, got {rows!r} (bad: {bad})")
    if len(set(rows)) != len(rows):
        raise ValueError(f"configuration_rows has duplicates: {rows!r}")
    s = np.array(sorted(r - 1 for r in rows), dtype=np.int64)
    m = np.setdiff1d(np.arange(n_units, dtype=np.int64), s)
    if m.size < 3:
        raise ValueError(
            f"configuration_rows {rows!r} leave {m.size} motion rows out of n = {n_units}; at least 3 are needed")
    return s, m


_THRESHOLD_MARGIN = 1e-6  # relative: the Frobenius bound settles "undamped" only where it clears the threshold by this


class CompositeTag(NamedTuple):
    """Compile-time tag of eq. (11)-(14) with the solver AnySVD (:func:`solver_choice`: B_m's structured
    pseudo-inverse, LAPACK's SVD where it declines)."""

    law: int = 0


class CompositeJacobiTag(NamedTuple):
    """Compile-time tag of eq. (11)-(14) for 3 rows of B_m (:func:`solver_choice`: the closed-form Gram inverse,
    snake.core.linalg.JacobiSVD where it declines; no LAPACK SVD or structured solve compiled). A separate class,
    not a field of CompositeTag: numba's parallel loops take no nested named tuples."""

    law: int = 0


def solver_choice(motion_rows: int | None) -> NamedTuple:
    """How :func:`composite_u` inverts B_m (m = motion_rows; None: unknown), resolved when it is compiled:
    JacobiSVD() for m = 3 (the closed-form 3 x 3 Gram inverse, Jacobi's SVD where it declines: no LAPACK and no
    structured solve compiled), AnySVD() otherwise (:func:`motion_rows_pinv`, LAPACK's SVD where it declines)."""
    return JacobiSVD() if motion_rows == 3 else AnySVD()


@njit
def motion_rows_pinv(A: np.ndarray, l: float, rows_m: np.ndarray, rows_s: np.ndarray, sigma_threshold: float,
                     lambda_max: float) -> tuple[bool, np.ndarray, float, float, float, np.ndarray]:
    """The variable-damping pseudo-inverse of B_m (snake.core.linalg) from the structure of eq. (6), no SVD:
    (ok, X (m, n) [1/m], det N [m^(2m)], sigma_min [m], lambda^2 [m^2], L (m, m) or (0, 0)), N = B_m B_m^T.

    X = N^-1 B_m = (B_m^+)^T exactly (snake.core.linalg.rows_pinv_from_inverse of B^-1, which
    snake.core.kinematics.b_inverse_from_cs gives in O(n^2)), det N = l^(2n) det(C_s^T C_s) (det B = l^n). The
    damping needs sigma_min only near the threshold: 1 / ||X||_F <= sigma_min (||B_m^+||_2 = 1 / sigma_min) settles
    "undamped" where it clears sigma_threshold; otherwise sigma_min^-2 = lambda_max(X X^T) by power iteration.
    Where lambda^2 = lambda_max^2 (1 - (sigma_min / sigma_threshold)^2) > 0, the damped pseudo-inverse is
    V diag(s / (s^2 + lambda^2)) U^T = B_m^+ (I + lambda^2 N^-1)^-1 = X^T K^-1, K = I + lambda^2 X X^T = L L^T.
    sigma_min is the bound where the bound settled it (a lower bound, never above the true value), the
    value otherwise. ok is False (take the SVD) where the projection or the power iteration would be inaccurate.
    Cost O(n^2 k) undamped (k = n - m configuration rows), O(m^2 n) more near the threshold.
    """
    n = A.shape[0]
    m = rows_m.size
    c = np.empty(n)  # cos psi, sin psi from A's first two columns [sin psi_i, -cos psi_i] (eq. (6))
    sn = np.empty(n)
    for i in range(n):
        c[i] = -A[i, 1]
        sn[i] = A[i, 0]
    no_factor = np.empty((0, 0))
    ok, X, det_ratio = rows_pinv_from_inverse(b_inverse_from_cs(c, sn, l), rows_m, rows_s, ROWS_PINV_MAX_COND)
    if not ok:
        return False, X, 0.0, 0.0, 0.0, no_factor
    det_N = det_ratio
    for _ in range(n):
        det_N *= l * l
    frob = 0.0
    for i in range(m):
        for x in range(n):
            frob += X[i, x] * X[i, x]
    bound = 1.0 / math.sqrt(frob)
    if bound >= sigma_threshold * (1.0 + _THRESHOLD_MARGIN):
        return True, X, det_N, bound, 0.0, no_factor
    G = gram_rows(X)  # N^-1
    top, converged = largest_eigenvalue_psd(G)
    if not (converged and top > 0.0):
        return False, X, det_N, 0.0, 0.0, no_factor
    sigma_min = 1.0 / math.sqrt(top)
    if sigma_min >= sigma_threshold:
        return True, X, det_N, sigma_min, 0.0, no_factor
    lam2 = lambda_max**2 * (1.0 - (sigma_min / sigma_threshold) ** 2)
    for i in range(m):
        for j in range(m):
            G[i, j] *= lam2
        G[i, i] += 1.0
    L, ok = cholesky_lower(G)
    return ok, X, det_N, sigma_min, lam2, L


def structured_pinv(solver, A, l, rows_m, rows_s, sigma_threshold, lambda_max):
    """:func:`motion_rows_pinv` where ``solver`` (:func:`solver_choice`) is AnySVD, else a declined result
    (nothing compiled). Compiled callers only."""
    raise NotImplementedError("structured_pinv is called from compiled code only")


@overload(structured_pinv, inline="always")
def _structured_pinv(solver, A, l, rows_m, rows_s, sigma_threshold, lambda_max):
    if is_jacobi_choice(solver):
        def impl(solver, A, l, rows_m, rows_s, sigma_threshold, lambda_max):
            return False, np.empty((0, A.shape[0])), 0.0, 0.0, 0.0, np.empty((0, 0))
    else:
        def impl(solver, A, l, rows_m, rows_s, sigma_threshold, lambda_max):
            return motion_rows_pinv(A, l, rows_m, rows_s, sigma_threshold, lambda_max)
    return impl


@njit
def composite_u(omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray, B: np.ndarray,
                common: np.ndarray, rows_s: np.ndarray, rows_m: np.ndarray, eps: float, joint_share: float,
                roll_share: float, a: float, b: float, solver):
    """Eq. (11)-(14) compiled, from v (3,) [m/s, m/s, rad/s], A (n, 3), B (n, n) at the state (omega, phi)
    (for eta); solver: :func:`solver_choice` (rows_m.size), how B_m is inverted.
    Returns (u (2n,) rad/s, damped, sigma_min of B_m [m] (a lower bound where the structured solve settled it
    by one, see :func:`motion_rows_pinv`), nan). :func:`composite_u_into` with a new workspace."""
    u = np.empty(2 * phi.size)
    damped, sigma_min, det_motion = composite_u_into(omega, phi, v, A, B, common, rows_s, rows_m, eps, joint_share,
                                                     roll_share, a, b, solver,
                                                     composite_work(phi.size, rows_m.size), u)
    return u, damped, sigma_min, det_motion


@njit
def composite_work(n: int, m: int):
    """The workspace of :func:`composite_u_into` for n units and m motion rows: (B_m (m, n), X (3, n),
    A_m v (m,), y (m,), 0..n-1 (n,) int64, c (n,), s (n,), P (n, n), eta (n,), B_m eta (m,))."""
    all_rows = np.empty(n, dtype=np.int64)
    for k in range(n):
        all_rows[k] = k
    return (np.empty((m, n)), np.empty((3, n)), np.empty(m), np.empty(m), all_rows, np.empty(n), np.empty(n),
            np.empty((n, n)), np.empty(n), np.empty(m))


@njit
def composite_u_into(omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray, B: np.ndarray,
                     common: np.ndarray, rows_s: np.ndarray, rows_m: np.ndarray, eps: float, joint_share: float,
                     roll_share: float, a: float, b: float, solver, work, u: np.ndarray):
    """:func:`composite_u` in the buffers of ``work`` (:func:`composite_work` (n, m)): u (2n,) rad/s <- the law;
    returns (damped, sigma_min of B_m [m], nan). Every way of inverting B_m; the ways that allocate (the
    structured solve of more rows, the SVD where a closed form declines) make this kernel count references.
    :func:`composite_command_into` takes the closed form of three rows without it and calls this otherwise."""
    l = common[C_HALF_LENGTH]
    m = rows_m.size
    Bm, X3, Amv, y, all_rows, c_work, s_work, P_work, eta, Bm_eta = work
    take_rows_into(B, rows_m, Bm)
    # B_m is wide ((n - 3) x n). Three rows (n = 6), well conditioned: N = B_m B_m^T inverted in closed form
    # serves the pseudo-inverse B_m^T N^-1 and eta's det N and N^-1 B_m. More rows: the same from B^-1's
    # structure (motion_rows_pinv, O(n^2)), its damped form as X^T K^-1. Otherwise one SVD serves both.
    # PT (m, n) is B_m^+ transposed (undamped: PT = X).
    fast = False
    X = X3
    det_N = 0.0
    sigma_min = 0.0
    lam2 = 0.0
    K_factor = P_work  # K = L L^T where the structured solve damps (read only then)
    if m == 3:
        fast, det_N, sigma_min = wide3_gram_inverse_into(Bm, common[C_SIGMA_THRESHOLD], X)
    else:
        fast, X, det_N, sigma_min, lam2, K_factor = structured_pinv(solver, A, l, rows_m, rows_s,
                                                                    common[C_SIGMA_THRESHOLD],
                                                                    common[C_LAMBDA_MAX])
    if fast:
        PT = X
        damped = lam2 > 0.0
    else:
        W, J, s = chosen_svd(solver, Bm)
        P, sigma_min, damped = damped_pinv_from_svd(W, J, s, False, common[C_SIGMA_THRESHOLD],
                                                    common[C_LAMBDA_MAX])
        PT = transpose(P)
        det_N, X = gram_inverse_from_svd(W, J, s, eps != 0.0 and b > 0.0)
    composite_from_inverse_into(omega, phi, v, A, B, common, rows_s, rows_m, eps, joint_share, roll_share, a, b,
                                PT, X, det_N, fast and lam2 > 0.0, K_factor, work, u)
    return damped, sigma_min, np.nan


@njit_borrowing
def composite_from_inverse_into(omega: np.ndarray, phi: np.ndarray, v: np.ndarray, A: np.ndarray, B: np.ndarray,
                                common: np.ndarray, rows_s: np.ndarray, rows_m: np.ndarray, eps: float,
                                joint_share: float, roll_share: float, a: float, b: float, PT: np.ndarray,
                                X: np.ndarray, det_N: float, damped_solve: bool, K_factor: np.ndarray, work,
                                u: np.ndarray) -> None:
    """u (2n,) rad/s <- eq. (11)-(14) once B_m is inverted: PT (m, n) [1/m] B_m^+ transposed (the undamped
    X^T K^-1 form where ``damped_solve``, K = L L^T with L = K_factor (m, m)), X (m, n) [1/m] = N^-1 B_m and
    det N [m^(2m)] for eta (N = B_m B_m^T); work: :func:`composite_work` (B_m filled). Element loops in the order
    of snake.core.linalg.matvec, no temporaries, no reference counting (snake.core.jit.njit_borrowing)."""
    l = common[C_HALF_LENGTH]
    R = common[C_ROLL_RADIUS]
    n = phi.size
    m = rows_m.size
    Bm, _, Amv, y, all_rows, c_work, s_work, P_work, eta, Bm_eta = work
    # Amv: A_m v; y: c_j A_m v, the right-hand side of eq. (11)'s range part
    for k in range(m):
        acc = 0.0
        for x in range(3):
            acc += A[rows_m[k], x] * v[x]
        Amv[k] = acc
        y[k] = joint_share * acc
    if damped_solve:  # the damped pseudo-inverse X^T K^-1
        cholesky_solve_in_place(K_factor, y)
    for j in range(n):  # eq. (11), range part: u1 = B_m^+ (c_j A_m v)
        acc = 0.0
        for k in range(m):
            acc += PT[k, j] * y[k]
        u[j] = acc
    if eps != 0.0:
        potential_gradient_gram_into(omega[2], phi, l, A, all_rows, rows_m, a, b, det_N, X, c_work, s_work, P_work,
                                     eta)
        matvec_into(Bm, eta, Bm_eta)
        if damped_solve:
            cholesky_solve_in_place(K_factor, Bm_eta)
        for j in range(n):
            acc = 0.0
            for k in range(m):
                acc += PT[k, j] * Bm_eta[k]
            u[j] = u[j] + eps * (eta[j] - acc)  # (I - B_m^+ B_m) eta
    w0 = (joint_share + roll_share) * v[0]  # omegadot: what the motion rows make the head do
    w1 = (joint_share + roll_share) * v[1]
    w2 = (joint_share + roll_share) * v[2]
    for k in range(rows_s.size):
        r = rows_s[k]
        As_w = 0.0
        As_w += A[r, 0] * w0
        As_w += A[r, 1] * w1
        As_w += A[r, 2] * w2
        Bs_u1 = 0.0
        for j in range(n):
            Bs_u1 += B[r, j] * u[j]
        u[n + r] = (As_w - Bs_u1) / R  # eq. (12)
    for k in range(m):
        u[n + rows_m[k]] = roll_share * Amv[k] / R  # eq. (13)
    # eq. (14): u = [u1; u2]


def solver_of(tag):
    """The solver (:func:`solver_choice`) a tag stands for: JacobiSVD() for CompositeJacobiTag, else AnySVD().
    Compiled callers only."""
    raise NotImplementedError("solver_of is called from compiled code only")


@overload(solver_of, inline="always")
def _solver_of(tag):
    if isinstance(tag, types.BaseNamedTuple) and tag.instance_class is CompositeJacobiTag:
        def impl(tag):
            return JacobiSVD()
    else:
        def impl(tag):
            return AnySVD()
    return impl


@njit
def composite_command(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B):
    """Eq. (11)-(14) with the shares (c_j, c_r) of the chosen reading (module docstring):

    (11) u1 = B_m^+ A_m (c_j v) + eps (I - B_m^+ B_m) eta, eta = dV/dphi (controllers.manipulability);
    (12) u2_s = (A_s (c_j + c_r) v - B_s u1) / R;  (13) u2_m = c_r A_m v / R;  (14) u = [u1; u2].
    omega: (3,) [m, m, rad]; phi: (n,) rad (both for eta); v: (3,) [m/s, m/s, rad/s]; A: (n, 3) [1, 1, m];
    B: (n, n) m; index_a: configuration rows s, index_b: motion rows m (0-based). Returns (u (2n,) rad/s,
    damped, sigma_min of B_m [m], nan)."""
    return composite_u(omega, phi, v, A, B, common, index_a, index_b, floats[_EPS], floats[_JOINT_SHARE],
                       floats[_ROLL_SHARE], floats[_A], floats[_B], solver_of(tag))


@njit_borrowing
def composite_command_into(tag, common, floats, index_a, index_b, state, omega, phi, v, A, B, work, u):
    """:func:`composite_command` in the buffers of ``work`` (:func:`composite_workspace`): u (2n,) rad/s <- the
    law; returns (damped, sigma_min of B_m [m], nan). The same arithmetic, so the same u to the bit. Three
    motion rows (n = 6) inverted in closed form run here without reference counting
    (snake.core.jit.njit_borrowing); every other case goes on to :func:`composite_u_into`."""
    if index_b.size == 3:
        Bm, X3 = work[0], work[1]
        take_rows_into(B, index_b, Bm)
        fast, det_N, sigma_min = wide3_gram_inverse_into(Bm, common[C_SIGMA_THRESHOLD], X3)
        if fast:
            composite_from_inverse_into(omega, phi, v, A, B, common, index_a, index_b, floats[_EPS],
                                        floats[_JOINT_SHARE], floats[_ROLL_SHARE], floats[_A], floats[_B], X3, X3,
                                        det_N, False, work[7], work, u)
            return False, sigma_min, np.nan
    return composite_u_into(omega, phi, v, A, B, common, index_a, index_b, floats[_EPS], floats[_JOINT_SHARE],
                            floats[_ROLL_SHARE], floats[_A], floats[_B], solver_of(tag), work, u)


@njit
def composite_workspace(tag, floats, index_a, index_b, n):
    """The buffers :func:`composite_command_into` works in for n units (:func:`composite_work`)."""
    return composite_work(n, index_b.size)


@dataclass(frozen=True, kw_only=True)
class CompositeOptions(LawOptions):
    """Eq. (11)-(14). configuration_rows: the rows s (1-based, as in the paper: Fig. 9 uses (1, 3, 5));
    eps: null-space gain [rad/s per unit of eta]; xi: share of v given to the rolls of the motion units [1];
    weights: a, b of V (None: the paper's a = 1/l^2, b = 0.1/l^6); split: how eq. (13) combines with (11)
    (module docstring)."""

    configuration_rows: tuple[int, ...] = (1, 3, 5)
    eps: float = 0.05
    xi: float = 1.0
    weights: PotentialWeights | None = None
    split: str = "normalised"

    def __post_init__(self) -> None:
        for name in ("eps", "xi"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not math.isfinite(value):
                raise ValueError(f"{name} must be finite, got {value!r}")
        if self.split not in SPLITS:
            raise ValueError(f"split must be one of {SPLITS}, got {self.split!r}")
        if self.split == "normalised" and not self.xi > -1.0:
            raise ValueError(f"xi must be > -1 with split='normalised' (shares divide by 1 + xi), got {self.xi!r}")

    def validate(self, geometry: Geometry) -> None:
        split_rows(geometry.n_units, self.configuration_rows)

    def shares(self) -> tuple[float, float]:
        """(joint share, roll share) of v on the motion rows for the chosen reading of eq. (11) + (13)."""
        if self.split == "complementary":
            return 1.0 - self.xi, self.xi
        if self.split == "literal":
            return 1.0, self.xi
        return 1.0 / (1.0 + self.xi), self.xi / (1.0 + self.xi)


def _pack(options: CompositeOptions, geometry: Geometry) -> Packed:
    rows_s, rows_m = split_rows(geometry.n_units, options.configuration_rows)
    joint_share, roll_share = options.shares()
    weights = options.weights or PotentialWeights.paper(geometry.half_length)
    tag = CompositeJacobiTag() if isinstance(solver_choice(rows_m.size), JacobiSVD) else CompositeTag()
    floats = np.array([options.eps, joint_share, roll_share, weights.a, weights.b], dtype=float)
    return Packed(tag, floats, rows_s, rows_m)


LAW = LawSpec(name="composite", paper="eq. (11)-(14), Fig. 9-10", options=CompositeOptions, pack=_pack,
              command=composite_command, command_into=composite_command_into, workspace=composite_workspace,
              tags=(CompositeTag, CompositeJacobiTag), order=2,
              compile_scenarios=("fig9", "fig10"), compile_mujoco=True, compile_units=(12,))
