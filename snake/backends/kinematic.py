"""The ideal backend: the no-slip constraint model of eq. (5)-(7), integrated with classical RK4.

State q = [omega (3), phi (n), gamma (n)]; dynamics qdot = [omegadot, u1, u2] with u = controller(t, q) and the
head velocity omegadot the least-squares solution of the n rows of eq. (7), A omegadot = D u. Every control law
of the package returns a u for which all n rows are consistent (D u lies in the range of A: each law builds D u
row by row as A v, see docs/paper-notes.md), so the solve is exact and the residual |A omegadot - D u| is
rounding error, except where A loses rank and the damped solve (snake.core.linalg) takes over.

The controller is evaluated at every RK4 stage: the ideal model integrates the continuous-time closed loop, so
its error is O(dt^4) (tests/test_backend_kinematic.py checks the order). The MuJoCo backend instead holds u over
a control step, one of the effects the comparison measures.
"""

from __future__ import annotations

import numpy as np

from controllers.base import Controller, SolveSettings
from snake.backends.base import Backend, PlanarState, StepRecord
from snake.core.kinematics import constraint_matrices
from snake.core.linalg import damped_pinv

__all__ = ["KinematicBackend", "head_velocity"]


def head_velocity(A: np.ndarray, B: np.ndarray, R: float, u: np.ndarray,
                  solve: SolveSettings) -> tuple[np.ndarray, float, bool]:
    """Head velocity implied by eq. (7): least-squares omegadot of A omegadot = D u = B u1 + R u2.

    A: (n, 3) with columns [1, 1, m]; B: (n, n) m; R: m; u: (2n,) rad/s. The damped solve (snake.core.linalg) uses
    ``solve``'s thresholds on A's singular values as numbers (A's columns mix units; at the paper's shapes its
    singular values are 0.05-2, far above the default threshold 1e-3). Returns (omegadot (3,),
    residual |A omegadot - D u| m/s, damped).
    """
    n = B.shape[0]
    Du = B @ u[:n] + R * u[n:]
    result = damped_pinv(A, solve.sigma_threshold, solve.lambda_max)
    omegadot = result.pinv @ Du
    return omegadot, float(np.linalg.norm(A @ omegadot - Du)), result.damped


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

    def _split(self, q: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        n = self.n
        return q[:3], q[3:3 + n], q[3 + n:]

    def _derivative(self, controller: Controller, t: float, q: np.ndarray,
                    u: np.ndarray | None = None) -> tuple[np.ndarray, StepRecord]:
        omega, phi, gamma = self._split(q)
        if u is None:
            u = controller(t, omega, phi, gamma)
            info = controller.info  # the controller just built eq. (6) at this very state: reuse its A, B
            reuse = info.A is not None and controller.geometry.half_length == self.l
            A, B = (info.A, info.B) if reuse else constraint_matrices(omega, phi, self.l)
        else:
            A, B = constraint_matrices(omega, phi, self.l)
        omegadot, residual, damped = head_velocity(A, B, self.R, u, self.solve)
        record = StepRecord(u=u, omegadot=omegadot, residual=residual, det_ATA=float(np.linalg.det(A.T @ A)),
                            damped=damped or controller.info.damped)
        return np.concatenate([omegadot, u]), record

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
        k2, _ = self._derivative(controller, t + h / 2, q + h / 2 * k1)
        k3, _ = self._derivative(controller, t + h / 2, q + h / 2 * k2)
        k4, _ = self._derivative(controller, t + h, q + h * k3)
        self.q = q + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4)
