"""The ideal backend: the no-slip constraint model of eq. (5)-(7), integrated with classical RK4.

State q = [omega (3), phi (n), gamma (n)]; dynamics qdot = [omegadot, u1, u2] with u = controller(t, q) and the
head velocity omegadot the least-squares solution of the n rows of eq. (7), A omegadot = D u. Every control law
of the package returns a u for which all n rows are consistent (D u lies in the range of A: each law builds D u
row by row as A v, see docs/paper-notes.md), so the solve is exact and the residual |A omegadot - D u| is
rounding error, except where A loses rank and the damped solve (snake.core.linalg) takes over.

The controller is evaluated at every RK4 stage: the ideal model integrates the continuous-time closed loop, so
its error is O(dt^4) (tests/test_backend_kinematic.py checks the order). The MuJoCo backend instead holds u over
a control step, one of the effects the comparison measures.

The model's arithmetic is compiled (numba) and shared with the compiled closed loop of snake.run.ideal_rollout:
:func:`model_derivative` (eq. (7) at one RK4 stage), :func:`rk4_stage_state` and :func:`rk4_combine`. This
module calls the controller from Python; snake.run.ideal_rollout runs law, command pipeline and these kernels in
one compiled loop (backends never import a control law).
"""

from __future__ import annotations

import math

import numpy as np

from controllers.base import Controller, SolveSettings
from snake.backends.base import Backend, PlanarState, StepRecord
from snake.core.jit import njit, njit_borrowing
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.lifted import constraint_matrices_anchored_kernel
from snake.core.linalg import damped_pinv_from_svd, jacobi_rows, transpose

__all__ = ["KinematicBackend", "head_velocity", "head_velocity_kernel", "head_velocity_det_kernel",
           "head_velocity_det_into", "model_derivative", "model_derivative_into", "lifted_model_derivative",
           "rk4_stage_state", "rk4_stage_state_into", "rk4_combine", "rk4_combine_into"]


NORMAL_EQUATIONS_MIN_RATIO = 1e-4
"""The head solve takes the normal equations (A^T A) omegadot = A^T D u where a lower bound of lambda_min(A^T A)
is at least this share of its trace: cond(A^T A) <= 1e4 there, so the solution differs from the SVD's by
~1e4 eps relative (1e-12), and the damped SVD path (snake.core.linalg) keeps every other shape."""

_THRESHOLD_MARGIN = 1e-6  # relative: the normal equations only where sigma_min clears sigma_threshold by this


@njit
def head_velocity_det_kernel(A: np.ndarray, B: np.ndarray, R: float, u: np.ndarray, sigma_threshold: float,
                             lambda_max: float) -> tuple[np.ndarray, float, bool, float]:
    """Compiled :func:`head_velocity` and det(A^T A) [m^2] (the value of snake.core.linalg.gram_det3, the same
    arithmetic): (omegadot (3,), residual m/s, damped, det).

    With G = A^T A (3 x 3), lambda_min(G) >= det G / e2(G), e2 the sum of its principal 2 x 2 minors (the
    product of the two larger eigenvalues is one of e2's three non-negative terms). Where that bound is at
    least sigma_threshold^2 (so the damped solve would not damp) and NORMAL_EQUATIONS_MIN_RATIO tr G,
    omegadot = adj(G) A^T D u / det G, the least-squares solution; elsewhere the damped pseudo-inverse of A.
    :func:`head_velocity_det_into` into new arrays.
    """
    omegadot = np.empty(3)
    residual, damped, det = head_velocity_det_into(A, B, R, u, sigma_threshold, lambda_max, np.empty(B.shape[0]),
                                                   omegadot)
    return omegadot, residual, damped, det


@njit
def _damped_head_velocity_into(A: np.ndarray, Du: np.ndarray, sigma_threshold: float, lambda_max: float,
                               omegadot: np.ndarray) -> bool:
    """omegadot (3,) <- the damped least-squares solution of A omegadot = D u (Du (n,)); whether it damped.
    snake.core.linalg.damped_pinv_kernel's arithmetic with its Jacobi branch called directly: A has 3 columns,
    so the SVD has <= 3 rows and the LAPACK branch is never taken (nor compiled here). Allocates (the SVD), so
    it counts references, unlike its caller :func:`head_velocity_det_into`."""
    n = A.shape[0]
    tall = n > 3
    W, J, s = jacobi_rows(transpose(A) if tall else A)
    pinv, _, damped = damped_pinv_from_svd(W, J, s, tall, sigma_threshold, lambda_max)
    for x in range(3):
        acc = 0.0
        for i in range(n):
            acc += pinv[x, i] * Du[i]
        omegadot[x] = acc
    return damped


@njit_borrowing
def head_velocity_det_into(A: np.ndarray, B: np.ndarray, R: float, u: np.ndarray, sigma_threshold: float,
                           lambda_max: float, Du: np.ndarray, omegadot: np.ndarray) -> tuple[float, bool, float]:
    """:func:`head_velocity_det_kernel` into given arrays (a compiled loop's buffers): omegadot (3,) <- the head
    velocity, Du (n,) <- D u (workspace); returns (residual m/s, damped, det). Counts no references
    (snake.core.jit.njit_borrowing); the damped path allocates in :func:`_damped_head_velocity_into`."""
    n = B.shape[0]
    for i in range(n):  # D u = B u1 + R u2, summed as snake.core.linalg.matvec does
        acc = 0.0
        for j in range(n):
            acc += B[i, j] * u[j]
        Du[i] = acc + R * u[n + i]
    g00 = 0.0  # G = A^T A, summed as gram_det3 does (G symmetric: g10 = g01 etc. to the bit)
    g01 = 0.0
    g02 = 0.0
    g11 = 0.0
    g12 = 0.0
    g22 = 0.0
    for i in range(n):
        g00 += A[i, 0] * A[i, 0]
        g01 += A[i, 0] * A[i, 1]
        g02 += A[i, 0] * A[i, 2]
        g11 += A[i, 1] * A[i, 1]
        g12 += A[i, 1] * A[i, 2]
        g22 += A[i, 2] * A[i, 2]
    c00 = g11 * g22 - g12 * g12
    c01 = g01 * g22 - g12 * g02
    c02 = g01 * g12 - g11 * g02
    det = g00 * c00 - g01 * c01 + g02 * c02  # gram_det3's cofactor expansion
    c11 = g00 * g22 - g02 * g02
    c22 = g00 * g11 - g01 * g01
    e2 = c00 + c11 + c22
    lower = det / e2  # <= lambda_min(G); nan or inf where G is singular: the SVD path
    trace = g00 + g11 + g22
    if (lower >= sigma_threshold * sigma_threshold * (1.0 + _THRESHOLD_MARGIN)
            and lower >= NORMAL_EQUATIONS_MIN_RATIO * trace):
        b0 = 0.0
        b1 = 0.0
        b2 = 0.0
        for i in range(n):
            b0 += A[i, 0] * Du[i]
            b1 += A[i, 1] * Du[i]
            b2 += A[i, 2] * Du[i]
        c12 = g00 * g12 - g01 * g02  # adj(G) = cofactors with signs, G symmetric
        c10 = g01 * g22 - g02 * g12
        c20 = g01 * g12 - g02 * g11
        c21 = g00 * g12 - g02 * g01
        omegadot[0] = (c00 * b0 - c10 * b1 + c20 * b2) / det
        omegadot[1] = (-c01 * b0 + c11 * b1 - c21 * b2) / det
        omegadot[2] = (c02 * b0 - c12 * b1 + c22 * b2) / det
        damped = False
    else:
        damped = _damped_head_velocity_into(A, Du, sigma_threshold, lambda_max, omegadot)
    rr = 0.0
    for i in range(n):
        e = A[i, 0] * omegadot[0] + A[i, 1] * omegadot[1] + A[i, 2] * omegadot[2] - Du[i]
        rr += e * e
    return math.sqrt(rr), damped, det


@njit
def head_velocity_kernel(A: np.ndarray, B: np.ndarray, R: float, u: np.ndarray, sigma_threshold: float,
                         lambda_max: float) -> tuple[np.ndarray, float, bool]:
    """Compiled :func:`head_velocity`: (omegadot (3,), residual m/s, damped); :func:`head_velocity_det_kernel`."""
    omegadot, residual, damped, _ = head_velocity_det_kernel(A, B, R, u, sigma_threshold, lambda_max)
    return omegadot, residual, damped


def head_velocity(A: np.ndarray, B: np.ndarray, R: float, u: np.ndarray,
                  solve: SolveSettings) -> tuple[np.ndarray, float, bool]:
    """Head velocity implied by eq. (7): least-squares omegadot of A omegadot = D u = B u1 + R u2.

    A: (n, 3) with columns [1, 1, m]; B: (n, n) m; R: m; u: (2n,) rad/s. The damped solve (snake.core.linalg) uses
    ``solve``'s thresholds on A's singular values as numbers (A's columns mix units; at the paper's shapes its
    singular values are 0.05-2, far above the default threshold 1e-3). Returns (omegadot (3,),
    residual |A omegadot - D u| m/s, damped).
    """
    omegadot, residual, damped = head_velocity_kernel(
        np.ascontiguousarray(A, dtype=np.float64), np.ascontiguousarray(B, dtype=np.float64), float(R),
        np.ascontiguousarray(u, dtype=np.float64), solve.sigma_threshold, solve.lambda_max)
    return omegadot, float(residual), bool(damped)


@njit(inline="always")
def model_derivative(q: np.ndarray, u: np.ndarray, A: np.ndarray, B: np.ndarray, reuse: bool, l: float, R: float,
                     sigma_threshold: float, lambda_max: float):
    """One RK4 stage of the ideal model: qdot = [omegadot, u] (3 + 2n,) at state q (3 + 2n,) under u (2n,) rad/s.

    A (n, 3), B (n, n): eq. (6) at q as the law built it, used where ``reuse`` (the law's l is the backend's l),
    else built again with l [m]. R: m; sigma_threshold, lambda_max: the head solve's settings [m].
    Returns (qdot, residual |A omegadot - D u| m/s, det(A^T A) m^2, damped head solve).
    :func:`model_derivative_into` into new arrays.
    """
    n = u.size // 2
    qdot = np.empty(3 + 2 * n)
    residual, det, damped = model_derivative_into(q, u, A, B, reuse, l, R, sigma_threshold, lambda_max, np.empty(n),
                                                  np.empty(3), qdot)
    return qdot, residual, det, damped


@njit(inline="always")
def model_derivative_into(q: np.ndarray, u: np.ndarray, A: np.ndarray, B: np.ndarray, reuse: bool, l: float,
                          R: float, sigma_threshold: float, lambda_max: float, Du: np.ndarray, omegadot: np.ndarray,
                          qdot: np.ndarray) -> tuple[float, float, bool]:
    """:func:`model_derivative` into given arrays (a compiled loop's buffers): qdot (3 + 2n,) <- [omegadot, u];
    Du (n,), omegadot (3,) workspace. Returns (residual m/s, det(A^T A) m^2, damped head solve)."""
    n = u.size // 2
    if not reuse:
        A, B = constraint_matrices_kernel(q[2], q[3:3 + n], l)
    residual, damped, det = head_velocity_det_into(A, B, R, u, sigma_threshold, lambda_max, Du, omegadot)
    for i in range(3):
        qdot[i] = omegadot[i]
    for i in range(2 * n):
        qdot[3 + i] = u[i]
    return residual, det, damped


def lifted_model_derivative(q: np.ndarray, u: np.ndarray, lift: np.ndarray, lift_rate: np.ndarray,
                            lifted: np.ndarray, l: float, R: float, sigma_threshold: float, lambda_max: float):
    """One RK4 stage of the ideal model with lifted units: eq. (7') of docs/sinus-lifting.md,

        A_G omegadot = D_G u + L_G liftdot     (G: the grounded units, ~lifted),

    A, B, L of eq. (6') built here from the state q (3 + 2n,), the relative lifts lift (n,) rad and l [m], the
    chain anchored at its first grounded unit (a lifted head: snake.core.lifted.constraint_matrices_anchored_kernel)
    (never the law's own matrices: the model checks the law), solved for omegadot by the planar head solve
    (:func:`head_velocity_det_kernel`, its normal equations or damped SVD, on the grounded rows: the right side
    y = D_G u + L_G liftdot is passed as its u2 with B = 0 and R = 1). u: (2n,) rad/s; lift_rate: (n,) rad/s;
    lifted: (n,) bool; R: m. Returns (qdot [omegadot, u] (3 + 2n,), residual |A_G omegadot - y| m/s,
    det(A_G^T A_G) m^2, damped head solve)."""
    n = u.size // 2
    lifted = np.ascontiguousarray(lifted, dtype=np.bool_)
    A, B, L = constraint_matrices_anchored_kernel(float(q[2]), np.ascontiguousarray(q[3:3 + n]), lift, lifted, l)
    rows = np.flatnonzero(~lifted)
    y = B[rows] @ u[:n] + R * u[n + rows] + L[rows] @ lift_rate
    k = rows.size
    omegadot, residual, damped, det = head_velocity_det_kernel(
        np.ascontiguousarray(A[rows]), np.zeros((k, k)), 1.0, np.concatenate([np.zeros(k), y]), sigma_threshold,
        lambda_max)
    qdot = np.empty(3 + 2 * n)
    qdot[:3] = omegadot
    qdot[3:] = u
    return qdot, float(residual), float(det), bool(damped)


@njit
def rk4_stage_state(q: np.ndarray, k: np.ndarray, c: float) -> np.ndarray:
    """The state q + c k at which an RK4 stage is evaluated (c = h/2 or h, s)."""
    out = np.empty(q.size)
    rk4_stage_state_into(q, k, c, out)
    return out


@njit_borrowing
def rk4_stage_state_into(q: np.ndarray, k: np.ndarray, c: float, out: np.ndarray) -> None:
    """out <- :func:`rk4_stage_state` (q, k, c) (a compiled loop's buffer)."""
    for i in range(q.size):
        out[i] = q[i] + c * k[i]


@njit
def rk4_combine(q: np.ndarray, h: float, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray,
                k4: np.ndarray) -> np.ndarray:
    """Classical RK4 update q + h/6 (k1 + 2 k2 + 2 k3 + k4) over a step of h s (:func:`rk4_combine_into`)."""
    out = np.empty(q.size)
    rk4_combine_into(q, h, k1, k2, k3, k4, out)
    return out


@njit_borrowing
def rk4_combine_into(q: np.ndarray, h: float, k1: np.ndarray, k2: np.ndarray, k3: np.ndarray, k4: np.ndarray,
                     out: np.ndarray) -> None:
    """out <- :func:`rk4_combine` (q, h, k1, k2, k3, k4) (a compiled loop's buffer)."""
    w = h / 6.0
    for i in range(q.size):
        out[i] = q[i] + w * (k1[i] + 2.0 * k2[i] + 2.0 * k3[i] + k4[i])


class KinematicBackend(Backend):
    """Ideal constraint model. half_length l [m], roll_radius R [m], control_dt [s] (= the RK4 step)."""

    name = "kinematic"

    def __init__(self, *, half_length: float, roll_radius: float, control_dt: float,
                 solve: SolveSettings | None = None) -> None:
        super().__init__(control_dt)
        self.l = float(half_length)
        self.R = float(roll_radius)
        self.solve = solve or SolveSettings()
        self.q = np.zeros(3)
        self.n = 0
        # (t, q, u, qdot) of the last observe(): step() at the same t, q and u reuses qdot as RK4 stage 1
        self._observed: tuple | None = None

    def reset(self, state: PlanarState) -> None:
        self.n = state.phi.size
        self.q = np.concatenate([state.omega, state.phi, state.gamma])
        self._observed = None

    def state(self) -> PlanarState:
        n = self.n
        return PlanarState(self.q[:3].copy(), self.q[3:3 + n].copy(), self.q[3 + n:].copy())

    def set_q(self, q: np.ndarray) -> None:
        """Put the model at the state vector q = [omega, phi, gamma] (3 + 2n,) (a compiled rollout's end)."""
        self.q = np.array(q, dtype=np.float64)
        self._observed = None

    def _derivative(self, controller: Controller, t: float, q: np.ndarray,
                    u: np.ndarray | None = None) -> tuple[np.ndarray, StepRecord]:
        n = self.n
        if u is None:
            u = controller(t, q[:3], q[3:3 + n], q[3 + n:])
            info = controller.info  # the controller just built eq. (6) at this very state: reuse its A, B
            reuse = info.A is not None and info.lift is None and controller.geometry.half_length == self.l
            A, B = (info.A, info.B) if reuse else (np.zeros((0, 3)), np.zeros((0, 0)))
        else:
            reuse, A, B = False, np.zeros((0, 3)), np.zeros((0, 0))
        info = controller.info  # the lifts of the call that made u (observe's, or the stage's just above)
        if info.lift is not None:  # a lifting law: eq. (7') on the grounded rows
            qdot, residual, det, damped = lifted_model_derivative(
                q, np.ascontiguousarray(u, dtype=np.float64), info.lift, info.lift_rate, info.lifted, self.l,
                self.R, self.solve.sigma_threshold, self.solve.lambda_max)
        else:
            qdot, residual, det, damped = model_derivative(q, np.ascontiguousarray(u, dtype=np.float64), A, B,
                                                           reuse, self.l, self.R, self.solve.sigma_threshold,
                                                           self.solve.lambda_max)
        record = StepRecord(u=u, omegadot=qdot[:3].copy(), residual=float(residual), det_ATA=float(det),
                            damped=bool(damped) or controller.info.damped)
        return qdot, record

    def observe(self, controller: Controller, t: float) -> StepRecord:
        qdot, record = self._derivative(controller, t, self.q)
        self._observed = (t, self.q, record.u, qdot)
        return record

    def step(self, controller: Controller, t: float, u: np.ndarray) -> None:
        h = self.control_dt
        q = self.q
        seen = self._observed
        if seen is not None and seen[0] == t and seen[1] is q and seen[2] is u:
            k1 = seen[3]  # observe() evaluated exactly this stage (same t, state and command)
        else:
            k1, _ = self._derivative(controller, t, q, u)
        k2, _ = self._derivative(controller, t + h / 2, rk4_stage_state(q, k1, h / 2))
        k3, _ = self._derivative(controller, t + h / 2, rk4_stage_state(q, k2, h / 2))
        k4, _ = self._derivative(controller, t + h, rk4_stage_state(q, k3, h))
        self.q = rk4_combine(q, h, k1, k2, k3, k4)
