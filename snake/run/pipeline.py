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
   logged.

Both backends receive the law wrapped as a :class:`ShapedController`, so the ideal backend applies the pipeline
at every RK4 stage and the MuJoCo backend once per control step; both log ``u`` (the law's output) and
``u_applied`` (what the backend received). :meth:`PipelineSettings.bare` switches every step off: the paper's
bare model.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import Controller
from snake.model.bend_range import collision_free_range
from snake.model.coupling import actuator_targets_from_joint_rates, coupling_matrix
from snake.model.params import ModelParams
from snake.model.pose import joint_angles_for_planar_state

__all__ = ["PipelineSettings", "ShapedCommand", "CommandPipeline", "ShapedController", "SCALE_ITERATIONS"]

SCALE_ITERATIONS = 3
"""Fixed-point steps of the motor-limit scale. The motor rates are nearly linear in the scale over one control
step (the decoupling changes little in h = 0.01 s), so one step lands within a few per cent and three within
rounding of the budget; the scale applied is the last one computed, whichever it is."""


@dataclass(frozen=True, kw_only=True)
class PipelineSettings:
    """The shaping between a control law's u and a backend (module docstring).

    start_ramp: s, length of the cosine start ramp, >= 0 (0 = none).
    joint_limit_margin: rad in [0, pi/2), how far inside min(yaw range, +-pi/2) the joints stop; None = no
        joint range (the paper's model has none).
    motor_rate_budget: share in (0, 1] of the motors' ctrl_limit the command may use; None = no motor limit.
        Default 0.8: the rest is headroom for the joint servo's position correction, which acts on the joints'
        lag behind the desired state (20 % of 5 rad/s corrects 0.05 rad at the servo's 20 1/s). With 1.0 the
        motors saturate while the joints lag and fig10's units tip by 2.8 deg in its first second; with 0.8 its
        whole 60 s run stays within 1.8 deg (docs/paper-notes.md, "Motor rate limit").
    """

    start_ramp: float = 0.5
    joint_limit_margin: float | None = 0.35
    motor_rate_budget: float | None = 0.8

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start_ramp) and self.start_ramp >= 0.0):
            raise ValueError(f"PipelineSettings.start_ramp={self.start_ramp!r} s: need a finite value >= 0")
        margin = self.joint_limit_margin
        if margin is not None and not (math.isfinite(margin) and 0.0 <= margin < math.pi / 2):
            raise ValueError(f"PipelineSettings.joint_limit_margin={margin!r} rad: need None or [0, pi/2)")
        budget = self.motor_rate_budget
        if budget is not None and not (math.isfinite(budget) and 0.0 < budget <= 1.0):
            raise ValueError(f"PipelineSettings.motor_rate_budget={budget!r}: need None or a share in (0, 1]")

    @classmethod
    def bare(cls) -> PipelineSettings:
        """No shaping at all: the backends receive the law's u unchanged (the paper's model)."""
        return cls(start_ramp=0.0, joint_limit_margin=None, motor_rate_budget=None)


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
        margin = settings.joint_limit_margin
        if margin is None:
            self.joint_range = (-math.inf, math.inf)
        else:
            bend = collision_free_range(params).bend_limit if params.self_collision else math.pi
            self.joint_range = (
                max(max(params.yaw_range[0], -math.pi / 2) + margin, -bend),
                min(min(params.yaw_range[1], math.pi / 2) - margin, bend),
            )

    def ramp(self, t: float) -> float:
        """Start-ramp factor r(t) in [0, 1] at time t s (1 without a ramp)."""
        T = self.settings.start_ramp
        if T <= 0.0 or t >= T:
            return 1.0
        return 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / T))

    def motor_rates(self, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray) -> np.ndarray:
        """Motor (tendon) rates (n, 3) rad/s that follow u (2n,) rad/s over one control step from the planar
        shape phi (n,) rad, world rolls gamma (n,) rad: eq. (1)-(3) at both ends, differenced, then the
        coupled drive."""
        n, h = phi.size, self.control_dt
        layout = self.params.layout
        now = joint_angles_for_planar_state(phi, gamma, layout)
        nxt = joint_angles_for_planar_state(phi + h * u[:n], gamma + h * u[n:], layout)
        return actuator_targets_from_joint_rates((nxt - now) / h, C=self._coupling)

    def shape(self, t: float, phi: np.ndarray, gamma: np.ndarray, u: np.ndarray) -> ShapedCommand:
        """u (2n,) rad/s of the law at time t s and planar shape phi (n,) rad, world rolls gamma (n,) rad ->
        the command the backend applies (module docstring, steps 1-3)."""
        u = np.asarray(u, dtype=float)
        phi = np.asarray(phi, dtype=float)
        n, h = phi.size, self.control_dt
        ramp = self.ramp(t)
        shaped = ramp * u
        lo, hi = self.joint_range
        at_limit = np.zeros(n, dtype=bool)
        if math.isfinite(lo) or math.isfinite(hi):
            rate_lo = (np.minimum(lo, phi) - phi) / h
            rate_hi = (np.maximum(hi, phi) - phi) / h
            joint = np.clip(shaped[:n], rate_lo, rate_hi)
            at_limit = joint != shaped[:n]
            shaped = np.concatenate([joint, shaped[n:]])
        scale = 1.0
        budget = self.settings.motor_rate_budget
        if budget is not None and np.any(shaped):
            limit = budget * self.params.ctrl_limit
            for _ in range(SCALE_ITERATIONS):
                peak = float(np.abs(self.motor_rates(phi, gamma, scale * shaped)).max())
                if peak <= limit:
                    break
                scale *= limit / peak
            shaped = scale * shaped
        return ShapedCommand(u=u, u_applied=shaped, ramp=ramp, scale=scale, at_limit=at_limit)


class ShapedController:
    """A control law followed by the command pipeline, with the law's interface: calling it returns u_applied.

    The backends call it like any controller (the ideal one at every RK4 stage, MuJoCo once per control step);
    ``last`` holds the :class:`ShapedCommand` of the latest call, which the simulation loop logs.
    """

    def __init__(self, law: Controller, pipeline: CommandPipeline) -> None:
        self.law = law
        self.pipeline = pipeline
        self.last: ShapedCommand | None = None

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
        self.last = self.pipeline.shape(t, phi, gamma, self.law(t, omega, phi, gamma))
        return self.last.u_applied
