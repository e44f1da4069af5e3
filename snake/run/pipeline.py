"""The command pipeline: everything between a control law's u and a backend's input, the same for both backends.

The paper's laws return u = [thetadot; gammadot] (2n,) rad/s, joint rates then world-roll rates. A real robot
cannot take every such command: it starts from rest, its motors have a speed limit, its joints a range. The
pipeline shapes u into ``u_applied`` in three steps, in this order, each a pure function of (t, state, u):

1. **Start ramp** (``start_ramp`` s): u is multiplied by the cosine ramp ``r(t) = (1 - cos(pi t / T)) / 2`` for
   t < T, 1 after. A step to the paper's initial roll rates would tip the head, which must react the roll
   torques.
2. **Joint range**: a joint rate that would carry phi_i past the range within one control step is cut to what
   reaches the boundary: ``thetadot_i in [(lo - phi_i) / h, (hi - phi_i) / h]`` with h = control_dt, widened to
   include 0 so that a joint already outside the range is never pushed (only kept from going further out).
   The range is the model's yaw range, kept inside |phi| < pi/2 by ``joint_limit_margin`` rad: beyond pi/2 the
   decoupling of eq. (2) flips the pitch by pi and the unit turns over, and near it the pitch rate grows as
   1/cos(phi) (docs/paper-notes.md, "Joint limits in MuJoCo"). With self-collision (the default) it is also
   cut to the geometry's collision-free bend limit, beyond which neighbouring rings press on each other
   (:func:`snake.model.bend_range.collision_free_range`: 39.6 deg at the paper geometry, 90 deg at clear).
3. **Motor limit** (``motor_rate_budget``): the motor rates the command needs over the next control step, the
   chained decoupling of eq. (1)-(3) (:func:`snake.model.pose.joint_angles_for_planar_state`) followed by the
   coupled drive (:mod:`snake.model.coupling`), must stay within ``motor_rate_budget * ctrl_limit``. If they do
   not, the whole command is scaled down (direction kept) by ``scale`` in (0, 1], found by up to
   ``SCALE_ITERATIONS`` fixed-point steps ``scale *= budget / peak``; the scale that is applied is the one
   logged. The fixed point is skipped (scale 1, what its first step would give) where :func:`motor_rate_bound`,
   a bound of the motor rates by the derivatives of eq. (1)-(3), is already within the budget.

Both backends receive the law wrapped as a :class:`ShapedController`, so the ideal backend applies the pipeline
at every RK4 stage and the MuJoCo backend once per control step; both log ``u`` (the law's output) and
``u_applied`` (what the backend received). :meth:`PipelineSettings.bare` switches every step off: the paper's
bare model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import ControlInfo, Controller
from controllers.compiled import law_command
from controllers.limits import LimitSettings
from snake.core.jit import njit, njit_borrowing
from snake.core.kinematics import joint_angles_kernel
from snake.core.linalg import all_finite
from snake.model.bend_range import collision_free_range
from snake.model.coupling import actuator_targets_kernel, coupling_matrix
from snake.model.params import ModelParams
from snake.scenarios.pipeline_settings import PipelineSettings

__all__ = ["PipelineSettings", "ShapedCommand", "CommandPipeline", "ShapedController", "SCALE_ITERATIONS",
           "shape_kernel", "shape_kernel_into", "shaped_command_kernel", "motor_rates_kernel", "motor_rates_from",
           "motor_rate_bound", "start_ramp_factor"]

SCALE_ITERATIONS = 3
"""Fixed-point steps of the motor-limit scale. The motor rates are nearly linear in the scale over one control
step (the decoupling changes little in h = 0.01 s), so one step lands within a few per cent and three within
rounding of the budget; the scale applied is the last one computed, whichever it is."""


@njit
def start_ramp_factor(t: float, start_ramp: float) -> float:
    """Step 1: r(t) = (1 - cos(pi t / T)) / 2 for t < T = start_ramp s, 1 after (and always 1 for T <= 0)."""
    if start_ramp <= 0.0 or t >= start_ramp:
        return 1.0
    return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / start_ramp))


@njit(inline="always")
def motor_rates_from(now: np.ndarray, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray, h: float, shell: bool,
                     C: np.ndarray) -> np.ndarray:
    """:func:`motor_rates_kernel` with the joint angles now = joint_angles_kernel(phi, gamma) (n, 3) rad given
    (the motor limit's fixed-point steps share them)."""
    n = phi.size
    phi_next = np.empty(n)
    gamma_next = np.empty(n)
    for i in range(n):
        phi_next[i] = phi[i] + h * u[i]
        gamma_next[i] = gamma[i] + h * u[n + i]
    rates = joint_angles_kernel(phi_next, gamma_next, shell)
    for i in range(n):
        for j in range(3):
            rates[i, j] = (rates[i, j] - now[i, j]) / h
    return actuator_targets_kernel(rates, C)


@njit
def motor_rates_kernel(phi: np.ndarray, gamma: np.ndarray, u: np.ndarray, h: float, shell: bool,
                       C: np.ndarray) -> np.ndarray:
    """Motor rates (n, 3) rad/s that follow u (2n,) rad/s over one control step h s from the planar shape
    phi (n,) rad, world rolls gamma (n,) rad: eq. (1)-(3) at both ends, differenced, then the coupled drive C."""
    return motor_rates_from(joint_angles_kernel(phi, gamma, shell), phi, gamma, u, h, shell, C)


DECOUPLING_MARGIN = 0.05
"""rad: on the bare model (no joint range of the pipeline) the law's joints stay this far inside +-pi/2, where the
decoupling of eq. (2)-(3) ends (:meth:`CommandPipeline.law_limits`)."""

BOUND_MAX_YAW = 1.4
"""rad: :func:`motor_rate_bound` gives up (returns inf) where a joint's yaw reaches this over the step; its
derivative bounds grow as 1/cos^2(phi) towards pi/2."""

BOUND_MARGIN = 1e-6
"""Relative margin between :func:`motor_rate_bound` and the limit before the motor-limit fixed point is skipped:
the computed motor rates differ from the exact ones by rounding, (|angle| eps) / h ~ 1e-12 rad/s here, far less."""


@njit_borrowing
def motor_rate_bound(phi: np.ndarray, u: np.ndarray, h: float, shell: bool, C: np.ndarray) -> float:
    """An upper bound [rad/s] of max |motor rate| (:func:`motor_rates_kernel`) over the step h s from the planar
    shape phi (n,) rad under u (2n,) rad/s, without eq. (1)-(3)'s transcendental functions; inf where a yaw
    reaches BOUND_MAX_YAW (or phi is not finite).

    By the mean value theorem on the segment (phi, rho) -> (phi + h u1, rho + h u2), with c = cos p, t = tan p,
    p = the largest |phi_i| of any joint on it (every bound below grows with |phi| on [0, pi/2), so one p for all
    joints bounds each joint's terms too: two transcendental calls per call instead of two per joint):
    eq. (1)'s total roll g = atan(cos(phi) tan(rho)) has |dg/drho| <= 1/c, |dg/dphi| <= t/2; the roll joint
    gamma_i = g_i - rho_{i-1}; eq. (2) alpha = atan(-sin(g) tan(phi)) has |dalpha/dg| <= t,
    |dalpha/dphi| <= 1/c^2; eq. (3) beta = asin(sin(phi) cos(g)) has |dbeta/dg| <= 1, |dbeta/dphi| <= 1.
    The shell layout's joint angles are (rho_i, 0, phi_i). Motor k of a unit: sum_j |C_kj| |rate_j|.
    """
    n = phi.size
    c = 1.0
    t = 0.0
    if not shell:
        p = 0.0
        for i in range(n):
            p = max(p, abs(phi[i]), abs(phi[i] + h * u[i]))
            if not p < BOUND_MAX_YAW:
                return math.inf
        c = math.cos(p)
        t = math.sin(p) / c
    peak = 0.0
    for i in range(n):
        d_phi = abs(u[i])  # rad/s
        d_rho = abs(u[n + i])
        if shell:
            d_roll, d_pitch, d_yaw = d_rho, 0.0, d_phi
        else:
            d_g = d_rho / c + d_phi * t / 2.0
            d_roll = d_g + (abs(u[n + i - 1]) if i > 0 else 0.0)
            d_pitch = t * d_g + d_phi / (c * c)
            d_yaw = d_g + d_phi
        for k in range(3):
            rate = abs(C[k, 0]) * d_roll + abs(C[k, 1]) * d_pitch + abs(C[k, 2]) * d_yaw
            peak = max(peak, rate)
    return peak


@njit
def _abs_max(M: np.ndarray) -> float:
    """max |M_ij| of a 2-d array (nan if any entry is nan, as numpy's max)."""
    peak = abs(M[0, 0])
    for i in range(M.shape[0]):
        for j in range(M.shape[1]):
            x = abs(M[i, j])
            if x > peak or x != x:
                peak = x
    return peak


@njit
def shape_kernel(t: float, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray, h: float, start_ramp: float,
                 lo: float, hi: float, limit: float, shell: bool, C: np.ndarray):
    """Steps 1-3 of the module docstring, compiled: (u_applied (2n,) rad/s, ramp, scale, at_limit (n,) bool).

    t: s; phi, gamma: (n,) rad; u: (2n,) rad/s; h: control step s; start_ramp: s (<= 0: none); lo, hi: joint
    range rad (both infinite: none); limit: motor budget times ctrl_limit rad/s (inf: no motor limit); shell:
    the shell layout; C: (3, 3) coupling matrix. :func:`shape_kernel_into` into new arrays.
    """
    shaped = np.empty(u.size)
    at_limit = np.empty(phi.size, dtype=np.bool_)
    ramp, scale = shape_kernel_into(t, phi, gamma, u, h, start_ramp, lo, hi, limit, shell, C, shaped, at_limit)
    return shaped, ramp, scale, at_limit


@njit_borrowing
def shape_kernel_into(t: float, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray, h: float, start_ramp: float,
                      lo: float, hi: float, limit: float, shell: bool, C: np.ndarray, shaped: np.ndarray,
                      at_limit: np.ndarray) -> tuple[float, float]:
    """:func:`shape_kernel` into given arrays (a compiled loop's buffers): shaped (2n,) rad/s <- u_applied,
    at_limit (n,) bool <- the joints cut at the range; returns (ramp, scale). Counts no references
    (snake.core.jit.njit_borrowing); only the motor limit's fixed point allocates (:func:`_motor_limit_scale_into`)."""
    n = phi.size
    ramp = start_ramp_factor(t, start_ramp)
    for i in range(u.size):
        shaped[i] = ramp * u[i]
    for i in range(n):
        at_limit[i] = False
    if math.isfinite(lo) or math.isfinite(hi):
        for i in range(n):
            rate_lo = (min(lo, phi[i]) - phi[i]) / h
            rate_hi = (max(hi, phi[i]) - phi[i]) / h
            joint = min(max(shaped[i], rate_lo), rate_hi)
            at_limit[i] = joint != shaped[i]
            shaped[i] = joint
    scale = 1.0
    moving = False
    for x in shaped:
        moving = moving or x != 0.0
    # the fixed point only where the bound cannot rule the limit out (then its first step would keep scale 1)
    if math.isfinite(limit) and moving and not motor_rate_bound(phi, shaped, h, shell, C) <= limit * (
            1.0 - BOUND_MARGIN):
        scale = _motor_limit_scale_into(phi, gamma, shaped, h, limit, shell, C)
    return ramp, scale


@njit
def _motor_limit_scale_into(phi: np.ndarray, gamma: np.ndarray, shaped: np.ndarray, h: float, limit: float,
                            shell: bool, C: np.ndarray) -> float:
    """The motor limit's fixed point (step 3 of :func:`shape_kernel`): shaped (2n,) rad/s <- scale shaped with
    the largest motor rate over the step h s at most ``limit`` rad/s; returns the scale. Allocates (the joint
    angles, the trial rates), so it counts references, unlike its caller :func:`shape_kernel_into`."""
    scale = 1.0
    now = joint_angles_kernel(phi, gamma, shell)
    trial = np.empty(shaped.size)
    for _ in range(SCALE_ITERATIONS):
        for i in range(shaped.size):
            trial[i] = scale * shaped[i]
        peak = _abs_max(motor_rates_from(now, phi, gamma, trial, h, shell, C))
        if peak <= limit:
            break
        scale *= limit / peak
    for i in range(shaped.size):
        shaped[i] = scale * shaped[i]
    return scale


@dataclass(frozen=True)
class ShapedCommand:
    """One pass through the pipeline. u: (2n,) rad/s the law's output; u_applied: (2n,) rad/s what the backend
    gets; ramp: [0, 1] start-ramp factor; scale: (0, 1] motor-limit factor; at_limit: (n,) bool joint rate cut
    at the joint range."""

    u: np.ndarray
    u_applied: np.ndarray
    ramp: float
    scale: float
    at_limit: np.ndarray


class CommandPipeline:
    """The pipeline of ``settings`` for the robot ``params`` at control step ``control_dt`` s."""

    def __init__(self, settings: PipelineSettings, params: ModelParams, control_dt: float) -> None:
        if not (math.isfinite(control_dt) and control_dt > 0):
            raise ValueError(f"control_dt={control_dt!r} s: need a finite value > 0")
        self.settings = settings
        self.params = params
        self.control_dt = float(control_dt)
        self._coupling = coupling_matrix(params)
        self._compiled: tuple | None = None
        margin = settings.joint_limit_margin
        if margin is None:
            self.joint_range = (-math.inf, math.inf)
        else:
            bend = collision_free_range(params).bend_limit if params.self_collision else math.pi
            self.joint_range = (
                max(max(params.yaw_range[0], -math.pi / 2) + margin, -bend),
                min(min(params.yaw_range[1], math.pi / 2) - margin, bend),
            )

    def compiled(self) -> tuple:
        """The arguments after (t, phi, gamma, u) of :func:`shape_kernel`: (h, start_ramp, lo, hi, limit,
        shell, C) (made once: settings and params are frozen)."""
        if self._compiled is None:
            budget = self.settings.motor_rate_budget
            limit = math.inf if budget is None else budget * self.params.ctrl_limit
            lo, hi = self.joint_range
            self._compiled = (self.control_dt, float(self.settings.start_ramp), float(lo), float(hi), float(limit),
                              self.params.layout == "shell", np.ascontiguousarray(self._coupling, dtype=np.float64))
        return self._compiled

    def law_limits(self) -> LimitSettings | None:
        """The limits a law resolves its redundancy inside (controllers.limits), None with ``limits="clip"`` or
        for a robot without rolls (the wheeled twin: no roll can take over a saturated joint's motion).

        Range: the pipeline's joint range (step 2) where it has one; on the bare model the decoupling's range,
        min(yaw range, +-pi/2) shrunk by DECOUPLING_MARGIN (beyond pi/2 eq. (2) flips the pitch by pi). Rate:
        motor_rate_budget * ctrl_limit on every joint and roll rate (inf without a motor limit); the coupled
        drive's motor rates stay step 3's to check (a limit the law does not see)."""
        if self.settings.limits == "clip" or self.params.robot != "omni":
            return None
        lo, hi = self.joint_range
        if not (math.isfinite(lo) and math.isfinite(hi)):
            lo = max(self.params.yaw_range[0], -math.pi / 2) + DECOUPLING_MARGIN
            hi = min(self.params.yaw_range[1], math.pi / 2) - DECOUPLING_MARGIN
        budget = self.settings.motor_rate_budget
        rate = math.inf if budget is None else budget * self.params.ctrl_limit
        return LimitSettings(lo=lo, hi=hi, rate_limit=rate)

    def ramp(self, t: float) -> float:
        """Start-ramp factor r(t) in [0, 1] at time t s (1 without a ramp)."""
        return float(start_ramp_factor(float(t), float(self.settings.start_ramp)))

    def motor_rates(self, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Motor (tendon) rates (n, 3) rad/s that follow u (2n,) rad/s over one control step from the planar
        shape phi (n,) rad, world rolls gamma (n,) rad: eq. (1)-(3) at both ends, differenced, then the
        coupled drive."""
        return motor_rates_kernel(*(np.ascontiguousarray(x, dtype=np.float64) for x in (phi, gamma, u)),
                                  self.control_dt, self.params.layout == "shell",
                                  np.ascontiguousarray(self._coupling, dtype=np.float64))

    def shape(self, t: float, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray) -> ShapedCommand:
        """u (2n,) rad/s of the law at time t s and planar shape phi (n,) rad, world rolls gamma (n,) rad ->
        the command the backend applies (module docstring, steps 1-3; compiled: :func:`shape_kernel`)."""
        u = np.ascontiguousarray(u, dtype=np.float64)
        shaped, ramp, scale, at_limit = shape_kernel(
            float(t), np.ascontiguousarray(phi, dtype=np.float64), np.ascontiguousarray(gamma, dtype=np.float64),
            u, *self.compiled())
        return ShapedCommand(u=u, u_applied=shaped, ramp=float(ramp), scale=float(scale), at_limit=at_limit)


@njit
def shaped_command_kernel(tag, common: np.ndarray, floats: np.ndarray, index_a: np.ndarray, index_b: np.ndarray,
                          state: int, omega_d: np.ndarray, omegadot_d: np.ndarray, omega: np.ndarray,
                          phi: np.ndarray, gamma: np.ndarray, t: float, h: float, start_ramp: float, lo: float,
                          hi: float, limit: float, shell: bool, C: np.ndarray, u: np.ndarray, A: np.ndarray,
                          B: np.ndarray, shaped: np.ndarray, at_limit: np.ndarray):
    """The law of ``tag`` (controllers.compiled.law_command: v of eq. (8), A and B of eq. (6), the law, the
    limit-aware resolution) and then :func:`shape_kernel_into`, in one compiled call: what
    :class:`ShapedController` does for a compiled law from Python (once per control step on MuJoCo).
    Arguments: those of law_command (omega_d, omegadot_d: the target at t s) and of shape_kernel; the results go
    into the caller's new arrays u (2n,) rad/s, A (n, 3), B (n, n), shaped (2n,) rad/s (u_applied) and
    at_limit (n,) bool (a returned array costs ~1-2 us of boxing in the Python caller, a passed one ~0.2 us).

    Returns (damped, sigma_min [m], det_ATA_motion [m^2], task scale, inputs saturated, finite, ramp, scale);
    where u is not finite (finite False) the pipeline does not run (shaped and at_limit unset, ramp and scale
    nan)."""
    u_law, damped, sigma_min, det_motion, A_law, B_law, task_scale, saturated = law_command(
        tag, common, floats, index_a, index_b, state, omega_d, omegadot_d, omega, phi)
    n = phi.size
    for i in range(2 * n):
        u[i] = u_law[i]
    for i in range(n):
        for j in range(3):
            A[i, j] = A_law[i, j]
        for j in range(n):
            B[i, j] = B_law[i, j]
    if not all_finite(u):
        return damped, sigma_min, det_motion, task_scale, saturated, False, math.nan, math.nan
    ramp, scale = shape_kernel_into(t, phi, gamma, u, h, start_ramp, lo, hi, limit, shell, C, shaped, at_limit)
    return damped, sigma_min, det_motion, task_scale, saturated, True, ramp, scale


class ShapedController:
    """A control law followed by the command pipeline, with the law's interface: calling it returns u_applied.

    The backends call it like any controller (the ideal one at every RK4 stage, MuJoCo once per control step);
    ``last`` holds the :class:`ShapedCommand` of the latest call, which the simulation loop logs. A compiled law
    (controllers.base.Controller) and the pipeline run in one compiled call (:func:`shaped_command_kernel`, the
    same kernels, so the same bits as the law's own call followed by :meth:`CommandPipeline.shape`), with the
    target read from a table of the control-step times where t is one of them (:class:`_TargetSteps`).
    """

    def __init__(self, law: Controller, pipeline: CommandPipeline) -> None:
        self.law = law
        self.pipeline = pipeline
        self.last: ShapedCommand | None = None
        if hasattr(law, "limits"):  # a compiled law resolves its redundancy inside the pipeline's limits
            law.limits = pipeline.law_limits()
        # the one-call path: a compiled law whose call and compute are Controller's own (not overridden)
        kind = type(law)
        self._compiled = (isinstance(law, Controller) and kind.__call__ is Controller.__call__
                          and kind.compute is Controller.compute)
        self._targets = _TargetSteps(law.target, pipeline.control_dt) if self._compiled else None

    @property
    def is_compiled(self) -> bool:
        """Whether a call runs the compiled law and the pipeline in one kernel (:func:`shaped_command_kernel`):
        a controllers.base.Controller whose call and compute are not overridden."""
        return self._compiled

    @property
    def geometry(self):  # noqa: ANN201  (controllers.base.Geometry)
        return self.law.geometry

    @property
    def info(self):  # noqa: ANN201  (controllers.base.ControlInfo of the latest call)
        return self.law.info

    def reset(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.law.reset(t, omega, phi, gamma)
        self.last = None

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.law.advance(t, omega, phi, gamma)

    def __call__(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """u_applied (2n,) rad/s at time t s and state omega (3,) [m, m, rad], phi (n,) rad, gamma (n,) rad."""
        if not self._compiled:
            self.last = self.pipeline.shape(t, phi, gamma, self.law(t, omega, phi, gamma))
            return self.last.u_applied
        law = self.law
        phi = np.ascontiguousarray(phi, dtype=np.float64)
        if phi.shape != (law.n_units,):
            raise ValueError(f"phi must have shape ({law.n_units},), got {phi.shape}")
        info = law.info = ControlInfo()
        omega_d, omegadot_d = self._targets.at(t)
        p = law.packed
        n = phi.size
        u, shaped = np.empty(2 * n), np.empty(2 * n)
        at_limit = np.empty(n, dtype=np.bool_)
        info.A, info.B = np.empty((n, 3)), np.empty((n, n))
        damped, sigma_min, det_motion, task_scale, saturated, finite, ramp, scale = shaped_command_kernel(
            p.tag, law.common(), p.floats, p.index_a, p.index_b, law.state, omega_d, omegadot_d,
            np.ascontiguousarray(omega, dtype=np.float64), phi, np.ascontiguousarray(gamma, dtype=np.float64),
            float(t), *self.pipeline.compiled(), u, info.A, info.B, shaped, at_limit)
        law.record_solve(bool(damped), float(sigma_min))  # what Controller.compute records
        info.motion_group = law.state
        info.det_ATA_motion = float(det_motion)
        info.task_scale = float(task_scale)
        info.limit_saturated = int(saturated)
        if not finite:
            raise FloatingPointError(f"law {law.name!r} produced a non-finite u at t = {t:.6g} s")
        self.last = ShapedCommand(u=u, u_applied=shaped, ramp=float(ramp), scale=float(scale), at_limit=at_limit)
        return shaped


class _TargetSteps:
    """A target's (omega_d, omegadot_d) at times t: read from a table of the control-step times k dt, made
    CHUNK steps at a time (snake.run.ideal_rollout.target_table's evaluation: the same values as target.at), where
    t is one of them; target.at(t) elsewhere (an RK4 stage between steps)."""

    CHUNK = 1000

    def __init__(self, target, dt: float) -> None:
        self.target = target
        self.dt = float(dt)
        self.begin = 0
        self.times = np.zeros(0)
        self.pose = self.rate = np.zeros((0, 3))

    def at(self, t: float) -> tuple[np.ndarray, np.ndarray]:
        k = int(round(t / self.dt)) if math.isfinite(t) else -1
        row = k - self.begin
        if not 0 <= row < self.times.size:
            if k < 0 or k * self.dt != t:
                return _contiguous_pair(self.target.at(float(t)))
            self.begin, row = k, 0
            self.times = (np.arange(k, k + self.CHUNK) * self.dt).astype(np.float64)
            pose, rate = self.target.evaluate(self.times)
            self.pose = np.ascontiguousarray(pose, dtype=np.float64)
            self.rate = np.ascontiguousarray(rate, dtype=np.float64)
        if self.times[row] != t:
            return _contiguous_pair(self.target.at(float(t)))
        return self.pose[row], self.rate[row]


def _contiguous_pair(pair) -> tuple[np.ndarray, np.ndarray]:
    return np.ascontiguousarray(pair[0], dtype=np.float64), np.ascontiguousarray(pair[1], dtype=np.float64)
