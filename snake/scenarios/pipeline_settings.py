"""The settings of the command pipeline (snake.run.pipeline): what a run, a scenario file's [pipeline] table and a
sweep's ``pipeline.*`` keys configure. Plain configuration, kept below the pipeline itself so that scenario files
can check their [pipeline] table when they are read."""

from __future__ import annotations

import math
from dataclasses import dataclass

from controllers.limits import LIMIT_MODES

__all__ = ["PipelineSettings"]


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
    limits: ``avoid`` (default): the law resolves its redundancy inside the joint range and the motor budget
        (controllers.limits: saturation in the null space of eq. (7), the task D u kept); ``clip``: the law's u
        unchanged, the joint range met by step 2's cut alone (eq. (7) broken where it cuts).
    """

    start_ramp: float = 0.5
    joint_limit_margin: float | None = 0.35
    motor_rate_budget: float | None = 0.8
    limits: str = "avoid"

    def __post_init__(self) -> None:
        if not (math.isfinite(self.start_ramp) and self.start_ramp >= 0.0):
            raise ValueError(f"PipelineSettings.start_ramp={self.start_ramp!r} s: need a finite value >= 0")
        margin = self.joint_limit_margin
        if margin is not None and not (math.isfinite(margin) and 0.0 <= margin < math.pi / 2):
            raise ValueError(f"PipelineSettings.joint_limit_margin={margin!r} rad: need None or [0, pi/2)")
        budget = self.motor_rate_budget
        if budget is not None and not (math.isfinite(budget) and 0.0 < budget <= 1.0):
            raise ValueError(f"PipelineSettings.motor_rate_budget={budget!r}: need None or a share in (0, 1]")
        if self.limits not in LIMIT_MODES:
            raise ValueError(f"PipelineSettings.limits={self.limits!r}: need one of {', '.join(LIMIT_MODES)}")

    @classmethod
    def bare(cls, limits: str = "avoid") -> PipelineSettings:
        """No shaping at all: the backends receive the law's u unchanged (the paper's model). With
        ``limits="avoid"`` the law keeps its joints inside the decoupling's +-pi/2 (the paper's eps and xi
        adjusted to the relative-angle limits, controllers.limits); ``"clip"``: the unadjusted law."""
        return cls(start_ramp=0.0, joint_limit_margin=None, motor_rate_budget=None, limits=limits)
