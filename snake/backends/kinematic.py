"""The ideal backend: the no-slip constraint model of eq. (5)-(7), integrated with classical RK4, compiled.

State q = [omega (3), phi (n), gamma (n)]; dynamics qdot = [omegadot, u1, u2] with u = controller(t, q) and the
head velocity omegadot the least-squares solution of the n rows of eq. (7), A omegadot = D u. Every control law
of the package returns a u for which all n rows are consistent (D u lies in the range of A: each law builds D u
row by row as A v, see docs/paper-notes.md), so the solve is exact and the residual |A omegadot - D u| is
rounding error, except where A loses rank and the damped solve (snake.core.linalg) takes over.

The controller is evaluated at every RK4 stage: the ideal model integrates the continuous-time closed loop, so
its error is O(dt^4) (tests/test_backend_kinematic.py checks the order). The MuJoCo backend instead holds u over
a control step, one of the effects the comparison measures.

Everything per stage and per step is compiled (numba): :func:`derivative_kernel` (one stage), :func:`rk4_step`
(one control step) and :func:`rollout_kernel` (a run of control steps, log rows written into preallocated
arrays). ``observe``/``step`` call the first two; :meth:`KinematicBackend.rollout` runs the whole loop compiled,
returning to Python only between chunks to show progress. The law is called through
:func:`controllers.compiled.law_command` with the controller's :meth:`~controllers.base.Controller.compiled_law`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass

import numpy as np

from controllers.base import ControlInfo, Controller, SolveSettings
from controllers.compiled import GROUPED, law_advance, law_command
from snake.backends.base import Backend, PlanarState, Rollout, StepRecord
from snake.core.jit import njit
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.linalg import damped_pinv_kernel, gram_det3

__all__ = ["KinematicBackend", "head_velocity", "head_velocity_kernel", "derivative_kernel", "rk4_step",
           "rollout_kernel", "CompiledLaw"]

# rollout_kernel status codes
OK, FAILED_OBSERVE, FAILED_STEP = 0, 1, 2
CHUNK_STEPS = 500  # control steps per compiled call: ~10 progress updates per minute of a fig9 run at n = 6


@njit
def head_velocity_kernel(A: np.ndarray, B: np.ndarray, R: float, u: np.ndarray, sigma_threshold: float,
                         lambda_max: float) -> tuple[np.ndarray, float, bool]:
    """Compiled :func:`head_velocity`: (omegadot (3,), residual m/s, damped)."""
    n = B.shape[0]
    Du = B @ u[:n] + R * u[n:]
    pinv, _, damped = damped_pinv_kernel(A, sigma_threshold, lambda_max)
    omegadot = pinv @ Du
    r = A @ omegadot - Du
    return omegadot, math.sqrt(r @ r), damped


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


@dataclass(frozen=True)
class CompiledLaw:
    """A controller as the compiled loops see it: Controller.compiled_law() and Controller.common()."""

    code: int
    common: np.ndarray  # (COMMON_SIZE,)
    options: np.ndarray  # (k,) float
    index_a: np.ndarray  # int64
    index_b: np.ndarray  # int64

    @classmethod
    def of(cls, controller: Controller) -> CompiledLaw:
        code, options, index_a, index_b = controller.compiled_law()
        return cls(code=int(code), common=controller.common(), options=np.asarray(options, dtype=np.float64),
                   index_a=np.asarray(index_a, dtype=np.int64), index_b=np.asarray(index_b, dtype=np.int64))


@njit
def derivative_kernel(code, common, options, index_a, index_b, motion_group, t, q, n, l, R, sigma_threshold,
                      lambda_max, reuse):
    """One RK4 stage: qdot = [omegadot, u] (3 + 2n,) at time t [s] and state q (3 + 2n,).

    code .. motion_group: the law (controllers.compiled.law_command); l, R: the backend's geometry [m];
    sigma_threshold, lambda_max: the head solve's settings [m]; reuse: the law's l equals the backend's, so its
    A, B serve the head solve. Returns (qdot, u, residual m/s, det(A^T A) m^2, damped, det_ATA_motion m^2,
    finite): finite is False where the law gave a non-finite u (qdot is then meaningless).
    """
    omega = q[:3]
    phi = q[3:3 + n]
    u, law_damped, _, det_motion, A, B = law_command(code, common, options, index_a, index_b, motion_group, t,
                                                     omega, phi)
    qdot = np.empty(3 + 2 * n)
    finite = True
    for x in u:
        finite = finite and np.isfinite(x)
    if not finite:
        return qdot, u, np.nan, np.nan, law_damped, det_motion, False
    if not reuse:
        A, B = constraint_matrices_kernel(omega[2], phi, l)
    omegadot, residual, head_damped = head_velocity_kernel(A, B, R, u, sigma_threshold, lambda_max)
    qdot[:3] = omegadot
    qdot[3:] = u
    return qdot, u, residual, gram_det3(A), head_damped or law_damped, det_motion, True


@njit
def rk4_step(code, common, options, index_a, index_b, motion_group, t, q, k1, h, n, l, R, sigma_threshold,
             lambda_max, reuse):
    """Classical RK4 over [t, t + h] from q with the first stage k1 given (the observe() of the step).

    Returns (q at t + h, finite, t of the failing stage): finite is False where a stage's u was non-finite.
    """
    k2, _, _, _, _, _, ok = derivative_kernel(code, common, options, index_a, index_b, motion_group, t + h / 2,
                                              q + h / 2 * k1, n, l, R, sigma_threshold, lambda_max, reuse)
    if not ok:
        return q, False, t + h / 2
    k3, _, _, _, _, _, ok = derivative_kernel(code, common, options, index_a, index_b, motion_group, t + h / 2,
                                              q + h / 2 * k2, n, l, R, sigma_threshold, lambda_max, reuse)
    if not ok:
        return q, False, t + h / 2
    k4, _, _, _, _, _, ok = derivative_kernel(code, common, options, index_a, index_b, motion_group, t + h,
                                              q + h * k3, n, l, R, sigma_threshold, lambda_max, reuse)
    if not ok:
        return q, False, t + h
    return q + h / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4), True, t


@njit
def rollout_kernel(code, common, options, index_a, index_b, motion_group, q, k_begin, k_end, n_samples, dt,
                   n, l, R, sigma_threshold, lambda_max, reuse, log_t, log_omega, log_omega_d, log_phi, log_gamma,
                   log_u, log_omegadot, log_det, log_residual, log_damped, log_group, log_det_motion,
                   switch_times, n_switches):
    """Control steps k_begin..k_end - 1 of a run of n_samples samples, as snake.run.simulate does them:
    advance (the law's discrete update), observe (the log row of sample k), RK4 step (except after the last
    sample). Rows are written into the log_* arrays (first axis: sample); switch times into switch_times.

    Returns (status, rows filled, q, motion group, n_switches, t of a failure): status OK, FAILED_OBSERVE
    (row k not written) or FAILED_STEP (row k written, a later stage failed).
    """
    start = common[0:3]
    velocity = common[3:6]
    for k in range(k_begin, k_end):
        t = k * dt
        omega = q[:3]
        phi = q[3:3 + n]
        if code == GROUPED:
            new_group = law_advance(code, common, options, index_a, motion_group, omega, phi)
            if new_group != motion_group:
                motion_group = new_group
                switch_times[n_switches] = t
                n_switches += 1
        k1, u, residual, det, damped, det_motion, ok = derivative_kernel(
            code, common, options, index_a, index_b, motion_group, t, q, n, l, R, sigma_threshold, lambda_max,
            reuse)
        if not ok:
            return FAILED_OBSERVE, k, q, motion_group, n_switches, t
        log_t[k] = t
        log_omega[k] = omega
        log_omega_d[k] = start + t * velocity
        log_phi[k] = phi
        log_gamma[k] = q[3 + n:]
        log_u[k] = u
        log_omegadot[k] = k1[:3]
        log_det[k] = det
        log_residual[k] = residual
        log_damped[k] = damped
        log_group[k] = motion_group
        log_det_motion[k] = det_motion
        if k < n_samples - 1:
            q, ok, t_fail = rk4_step(code, common, options, index_a, index_b, motion_group, t, q, k1, dt, n, l, R,
                                     sigma_threshold, lambda_max, reuse)
            if not ok:
                return FAILED_STEP, k + 1, q, motion_group, n_switches, t_fail
    return OK, k_end, q, motion_group, n_switches, np.nan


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

    def _law(self, controller: Controller) -> tuple:
        law = CompiledLaw.of(controller)
        group = int(getattr(controller, "motion_group", -1)) if law.code == GROUPED else -1
        reuse = controller.geometry.half_length == self.l
        return (law.code, law.common, law.options, law.index_a, law.index_b, group), reuse

    def _settings(self, reuse: bool) -> tuple:
        return self.n, self.l, self.R, self.solve.sigma_threshold, self.solve.lambda_max, reuse

    def _derivative(self, controller: Controller, t: float, q: np.ndarray) -> tuple[np.ndarray, StepRecord]:
        law, reuse = self._law(controller)
        qdot, u, residual, det, damped, det_motion, ok = derivative_kernel(*law, float(t), q,
                                                                           *self._settings(reuse))
        if not ok:
            raise FloatingPointError(f"{type(controller).__name__} produced a non-finite u at t = {t:.6g} s")
        controller.info = ControlInfo(damped=bool(damped), motion_group=law[5], det_ATA_motion=float(det_motion))
        record = StepRecord(u=u, omegadot=qdot[:3].copy(), residual=float(residual), det_ATA=float(det),
                            damped=bool(damped))
        return qdot, record

    def observe(self, controller: Controller, t: float) -> StepRecord:
        qdot, record = self._derivative(controller, t, self.q)
        self._observed = (t, self.q, record.u, qdot)
        return record

    def step(self, controller: Controller, t: float, u: np.ndarray) -> None:
        seen = self._observed
        if seen is not None and seen[0] == t and seen[1] is self.q and seen[2] is u:
            k1 = seen[3]  # observe() evaluated exactly this stage (same t, state and command)
        else:
            k1, _ = self._derivative(controller, t, self.q)
        law, reuse = self._law(controller)
        q, ok, t_fail = rk4_step(*law, float(t), self.q, k1, self.control_dt, *self._settings(reuse))
        if not ok:
            raise FloatingPointError(f"{type(controller).__name__} produced a non-finite u at t = {t_fail:.6g} s")
        self.q = q

    def rollout(self, controller: Controller, n_samples: int,
                on_progress: Callable[[int], None] | None = None) -> Rollout:
        """The whole run compiled: n_samples log rows from the current state (see rollout_kernel). The
        controller's discrete state (motion group, switch times) is left as the Python loop would leave it."""
        law, reuse = self._law(controller)
        n = self.n
        log = {
            "t": np.empty(n_samples), "omega": np.empty((n_samples, 3)), "omega_d": np.empty((n_samples, 3)),
            "phi": np.empty((n_samples, n)), "gamma": np.empty((n_samples, n)), "u": np.empty((n_samples, 2 * n)),
            "omegadot": np.empty((n_samples, 3)), "det_ATA": np.empty(n_samples), "residual": np.empty(n_samples),
            "damped": np.empty(n_samples, dtype=bool), "motion_group": np.empty(n_samples, dtype=np.int64),
            "det_ATA_motion": np.empty(n_samples),
        }
        switch_times = np.empty(n_samples)
        group, n_switches, q = law[5], 0, self.q
        status, filled = OK, 0
        t_fail = math.nan
        for k_begin in range(0, n_samples, CHUNK_STEPS):
            k_end = min(k_begin + CHUNK_STEPS, n_samples)
            status, filled, q, group, n_switches, t_fail = rollout_kernel(
                *law[:5], group, q, k_begin, k_end, n_samples, self.control_dt, *self._settings(reuse), *log.values(),
                switch_times, n_switches)
            if on_progress is not None:
                on_progress(filled)
            if status != OK:
                break
        self.q = q
        self._observed = None
        if law[0] == GROUPED:
            controller.motion_group = int(group)
            controller.switch_times = [float(x) for x in switch_times[:n_switches]]
        failure = None
        if status != OK:
            failure = FloatingPointError(f"{type(controller).__name__} produced a non-finite u at t = {t_fail:.6g} s")
        if filled < n_samples:
            log = {key: value[:filled].copy() for key, value in log.items()}
        return Rollout(log=log, failure=failure)
