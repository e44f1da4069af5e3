"""The head lifted by the pitch joint(s) behind it, on a schedule, under any control law (``head_lift``).

The paper's pitch joints only realise the planar bend (eq. (1)-(3)); the sinus-lifting work
(docs/sinus-lifting.md) put them to lifting units. This puts them to the obstacle in front of the head: the head
stands on three small frictionless spheres (``ModelParams.head_support_radius``, 1 cm), which stop at a step's
face that the rings would roll over. Lifting the head nose up by the pitch joint behind it (joint 1, or the joint
behind the first ``units`` units, which then rise with the head as a straight ramp) carries the spheres over it.

**Geometry** (0-based units, k = ``units``; a = ``angle``, b = ``unit_angle``, both nose up, rad; s in [0, 1]
the schedule's cosine ramp): the relative lifts of eq. (1') are

    k = 0:  lift_0 = s a                                   (joint 1 pitches the head about itself)
    k >= 1: lift_0 = s (a - b),  lift_k = s b,  others 0   (joint k + 1 pitches the ramp of units 0..k-1)

with units 0..k-1 lifted (their rows dropped). The chain is anchored at its first grounded unit k
(snake.core.lifted, "the head lifted"): its summed lift is s a, so the head's axis has elevation -s a (nose up
by s a), units 0..k-1 elevation -s b, and unit k and everything behind it lie flat. Fully up, the head's front
spheres (1.7 l ahead of joint 1, R - r_s below the head's axis) clear flat ground by
2 k l sin b + 1.7 l sin a + (R - r_s)(1 - cos a), its rear sphere (0.3 l ahead of joint 1) by
2 k l sin b + 0.3 l sin a + (R - r_s)(1 - cos a) (:func:`support_clearance`).

**Schedule**: nothing lifted before ``start``; a cosine ramp of ``ramp_time`` s up to s = 1 (C1: zero rate at
both ends, so a backend's lift and its rate are continuous); held; from ``stop`` (inf: never) the same ramp down.
The lift is a function of time alone, so both backends apply the same lifts at the same times.

**The law under it** plans on the flat chain (eq. (6)): a compiled law cannot see eq. (6'), and a lifted head
changes only A's heading column by a factor cos(lam_h) of its 2l term and adds the head's column to L
(snake.core.lifted.constraint_matrices_anchored_kernel); the tracking feedback of eq. (8) absorbs that. The
ideal backend integrates eq. (7') with the lifted matrices on the grounded rows (exact there), and MuJoCo's joint
servo realises the lifts with the anchored decoupling (eq. (2')-(3')).

A scenario file turns it on for any law (docs/scenarios.md, ``[controller] head_lift = {...}``); a law that lifts
units itself (``lift(t)``, e.g. sinus_lifting) cannot take it.
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

import numpy as np

from controllers.base import ControlInfo

__all__ = ["HEAD_LIFT_KEY", "HeadLift", "HeadLiftController", "head_lift_options", "support_clearance",
           "ANGLE_MAX"]

#: the [controller] key (and make_controller keyword) that turns the head lift on for any law
HEAD_LIFT_KEY = "head_lift"
#: rad: the largest head or ramp angle. The pitch joint behind a ramp bends by b, joint 1 by a - b; at 0.8 rad
#: (46 deg) the head's front spheres are ~6 cm up on the clear geometry, three times a 2 cm step
ANGLE_MAX = 0.8
#: a head lift must leave this many units on the ground: A_G determines the head only with >= 3 rows (eq. (7'))
MIN_GROUNDED = 3


def cosine_scale(t: float, t0: float, duration: float) -> tuple[float, float]:
    """(s, sdot) of a cosine ramp from 0 at t0 to 1 at t0 + duration [s]: s = (1 - cos(pi (t - t0) / T)) / 2,
    sdot in 1/s; 0 before, 1 after (C1)."""
    x = (t - t0) / duration
    if x <= 0.0:
        return 0.0, 0.0
    if x >= 1.0:
        return 1.0, 0.0
    return 0.5 * (1.0 - math.cos(math.pi * x)), 0.5 * math.pi / duration * math.sin(math.pi * x)


@dataclass(frozen=True, kw_only=True)
class HeadLift:
    """The head lift's options (module docstring).

    angle: a rad in (0, ANGLE_MAX], the head's nose-up pitch out of the ground plane (its axis elevation -a);
    units: k, int >= 0, the front units raised with it as a straight ramp (at most n - 3: three rows must stay;
        checked against the snake by :meth:`validate`);
    unit_angle: b rad, the ramp's nose-up elevation: 0 with units = 0, in (0, angle] otherwise;
    start: s >= 0, the ramp up begins (the command pipeline's start ramp is 0.5 s);
    ramp_time: s > 0, the cosine ramp's duration, up and down;
    stop: s >= start + ramp_time, or inf (never: the lift is held to the end), the ramp down begins."""

    angle: float = 0.35
    units: int = 0
    unit_angle: float = 0.0
    start: float = 1.0
    ramp_time: float = 0.5
    stop: float = math.inf

    def __post_init__(self) -> None:
        def number(name: str) -> float:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or math.isnan(value):
                raise ValueError(f"{name} must be a number, got {value!r}")
            return float(value)

        angle = number("angle")
        if not 0.0 < angle <= ANGLE_MAX:
            raise ValueError(f"angle must be in (0, {ANGLE_MAX}] rad, got {self.angle!r}")
        if isinstance(self.units, bool) or not isinstance(self.units, int) or self.units < 0:
            raise ValueError(f"units must be an integer >= 0 (front units raised with the head), got {self.units!r}")
        b = number("unit_angle")
        if self.units == 0 and b != 0.0:
            raise ValueError(f"unit_angle must be 0 rad with units = 0 (no ramp), got {self.unit_angle!r}")
        if self.units > 0 and not 0.0 < b <= angle:
            raise ValueError(f"unit_angle must be in (0, angle = {angle:g}] rad with units = {self.units}, got "
                             f"{self.unit_angle!r}")
        start, ramp, stop = number("start"), number("ramp_time"), number("stop")
        if not (math.isfinite(start) and start >= 0.0):
            raise ValueError(f"start must be finite and >= 0 [s], got {self.start!r}")
        if not (math.isfinite(ramp) and ramp > 0.0):
            raise ValueError(f"ramp_time must be finite and > 0 [s], got {self.ramp_time!r}")
        if not stop >= start + ramp:
            raise ValueError(f"stop must be >= start + ramp_time = {start + ramp:g} s or inf (never), got "
                             f"{self.stop!r}")

    def validate(self, n_units: int) -> None:
        """The ramp against the snake: at least MIN_GROUNDED units stay on the ground."""
        if self.units > n_units - MIN_GROUNDED:
            raise ValueError(f"units must be in 0..{n_units - MIN_GROUNDED} for a snake of {n_units} units (three "
                             f"rows must stay on the ground), got {self.units}")

    def scale(self, t: float) -> tuple[float, float]:
        """(s, sdot [1/s]) at t s: 0 before start, the ramp up, 1 held, the ramp down from stop."""
        up, up_rate = cosine_scale(t, self.start, self.ramp_time)
        if t <= self.stop:
            return up, up_rate
        down, down_rate = cosine_scale(t, self.stop, self.ramp_time)
        return up - down, up_rate - down_rate

    def lift(self, t: float, n_units: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(lift (n,) rad, lift_rate (n,) rad/s, lifted (n,) bool) of eq. (1') at t s (module docstring), the
        protocol's ``lift(t)`` (controllers.python_law); None while nothing is lifted."""
        s, sdot = self.scale(t)
        if s == 0.0 and sdot == 0.0:
            return None
        pattern = np.zeros(n_units)
        k = self.units
        if k == 0:
            pattern[0] = self.angle
        else:
            pattern[0] = self.angle - self.unit_angle
            pattern[k] += self.unit_angle
        lifted = np.zeros(n_units, dtype=np.bool_)
        lifted[:k] = True
        return s * pattern, sdot * pattern, lifted


def support_clearance(options: HeadLift, half_length: float, roll_radius: float,
                      support_radius: float) -> tuple[float, float]:
    """Heights [m] of the lowest points of the head's front and rear support spheres above flat ground with the
    lift fully up, for a chain whose grounded units carry their axes at roll_radius R. l = half_length m,
    r_s = support_radius m (snake.model.builder: the front pair 0.3 l behind the head point, the rear one 1.7 l,
    both R - r_s below the head's axis; joint 1 is 2l behind the head point).

    Joint k + 1 (the ramp's pivot) sits at axis height R; joint 1 is 2 k l sin(b) above it; a sphere at distance
    d ahead of joint 1 along the head's axis (pitched nose up by a) has its centre at
    R + 2 k l sin b + d sin a - (R - r_s) cos a, so its lowest point clears the ground by
    2 k l sin b + d sin a + (R - r_s)(1 - cos a) with d = 1.7 l (front) and 0.3 l (rear)."""
    a, b, k, l = options.angle, options.unit_angle, options.units, half_length
    base = 2.0 * k * l * math.sin(b) + (roll_radius - support_radius) * (1.0 - math.cos(a))
    return base + 1.7 * l * math.sin(a), base + 0.3 * l * math.sin(a)


def head_lift_options(value: Any) -> HeadLift:
    """A HeadLift from a HeadLift or a table of its fields (a user law's raw options); ValueError naming
    ``head_lift`` and the field otherwise."""
    if isinstance(value, HeadLift):
        return value
    if not isinstance(value, dict):
        raise ValueError(f"{HEAD_LIFT_KEY} must be a table of {', '.join(_fields())}, got {value!r}")
    unknown = [k for k in value if k not in _fields()]
    if unknown:
        raise ValueError(f"{HEAD_LIFT_KEY}.{unknown[0]} is not a key (unknown key); allowed: {', '.join(_fields())}")
    try:
        return HeadLift(**value)
    except ValueError as exc:
        raise ValueError(f"{HEAD_LIFT_KEY}.{exc}") from None


def _fields() -> list[str]:
    return [f.name for f in dataclasses.fields(HeadLift) if f.init]


class HeadLiftController:
    """A controller (compiled or Python, controllers.registry.make_controller) with the head lift on top: the
    law's u unchanged, plus the lift channel of controllers.python_law (``lifts``, ``lift(t)``, the lifts in
    ``info``), so both backends lift the head (module docstring). Everything else is the law's own."""

    compiled = False  # the lift channel runs through the loops' Python path

    def __init__(self, law: Any, options: HeadLift) -> None:
        if getattr(law, "lifts", False):
            raise ValueError(f"{HEAD_LIFT_KEY}: law {law.name!r} lifts units itself (lift(t)); the head lift "
                             f"needs a law that does not")
        try:
            options.validate(law.geometry.n_units)
        except ValueError as exc:
            raise ValueError(f"{HEAD_LIFT_KEY}.{exc}") from None
        self.law = law
        self.head_lift = options
        self.info = ControlInfo()

    # the law's identity and state, as the loops and tools read them
    spec = property(lambda self: self.law.spec)
    options = property(lambda self: self.law.options)
    name = property(lambda self: self.law.name)
    geometry = property(lambda self: self.law.geometry)
    target = property(lambda self: self.law.target)
    gain = property(lambda self: self.law.gain)
    n_units = property(lambda self: self.law.n_units)
    motion_group = property(lambda self: self.law.motion_group)
    switch_times = property(lambda self: self.law.switch_times)

    @property
    def state(self) -> int:
        return int(getattr(self.law, "state", -1))

    @property
    def limits(self):  # noqa: ANN201  (controllers.limits.LimitSettings | None)
        return self.law.limits

    @limits.setter
    def limits(self, value) -> None:  # noqa: ANN001
        self.law.limits = value  # the command pipeline's limits reach the law's own resolution

    @property
    def lifts(self) -> bool:
        """Always: the head lift uses the lift channel (controllers.python_law, "Lifting")."""
        return True

    def lift(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """The head lift's (lift, lift_rate, lifted) at t s (:meth:`HeadLift.lift`); None: nothing lifted."""
        return self.head_lift.lift(float(t), self.n_units)

    def reset(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.law.reset(t, omega, phi, gamma)
        self.info = self.law.info

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.law.advance(t, omega, phi, gamma)

    def __call__(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """The law's u (2n,) rad/s at t s; its info carries the lifts at t for the backends."""
        u = self.law(t, omega, phi, gamma)
        info = self.law.info
        lift = self.lift(t)
        if lift is not None:
            info.lift, info.lift_rate, info.lifted = lift
        self.info = info
        return u
