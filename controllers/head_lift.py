"""The head lifted by the pitch joint(s) behind it, on a schedule or at a step's face, under any control law
(``head_lift``).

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

**At a face** (``faces``: the x [m] of step faces in the ground frame, met along +x; docs/terrain.md's
``steps:HEIGHT`` has them at 0.5, 1.5, ..., 6.5 m): the lift is triggered by where the snake is instead of by
the clock, and after the head each of the first ``climb`` units is carried over the face in turn. Each face has
m = 1 + climb *stages*, each a fixed pattern of relative lifts raised and lowered by the same cosine ramp of
``ramp_time`` s (:func:`stage_pattern`):

* stage 0, the head: the pattern above (``angle``, ``units``, ``unit_angle``);
* stage u + 1, a *tent* over unit u (0-based) and the unit in front of it (u - 1, the head for u = 0), its apex
  the joint between them: unit u rises nose first by e_r = ``climb_angle`` about its rear joint (elevation
  -e_r), so the apex is 2 l sin e_r above the grounded axis and unit u's ring clears flat ground by
  l sin e_r + R (1 - cos e_r); the unit in front, whose front end stands ``height`` up on the step, slopes down
  to it from the apex (elevation +e_f, sin e_f = sin e_r - height / (2 l), :func:`tent_angles`). Units u - 1 and
  u are lifted; every other unit lies flat. The tent over unit 0 also carries the head's rear sphere, which
  the head's own pitch cannot (it is 0.3 l ahead of joint 1).

Each stage has two trigger points (:func:`stage_points`, x from the planar chain of eq. (4)): stage 0 the head's
front spheres; stage 1 the head's rear sphere (up) and unit 0's centre (down); stage u + 1 unit u's centre. A
stage is lifted when its up point comes within ``lead`` of the face and set down, once fully up, when its down
point is ``past`` beyond it. The next stage may begin once the one before it is fully up and the one before
that has landed, so at most two stages are lifted at once (the lifted hump passes backwards along the body as
the body goes forwards; two tents lift at most three units). The faces are taken in turn. The state (the times
each stage went up and down) changes only in the ``advance`` hook, once per control step, from the pose the
controller sees (omega, phi), and the lift at t is a function of t and that state (:class:`FaceTrigger`): both
backends apply the same lifts, and a run's logs are bit-identical between runs.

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
from snake.core.kinematics import unit_positions

__all__ = ["HEAD_LIFT_KEY", "HeadLift", "HeadLiftController", "FaceTrigger", "head_lift_options",
           "support_clearance", "stage_pattern", "stage_points", "tent_angles", "ANGLE_MAX"]

#: the [controller] key (and make_controller keyword) that turns the head lift on for any law
HEAD_LIFT_KEY = "head_lift"
#: rad: the largest head or ramp angle. The pitch joint behind a ramp bends by b, joint 1 by a - b; at 0.8 rad
#: (46 deg) the head's front spheres are ~6 cm up on the clear geometry, three times a 2 cm step
ANGLE_MAX = 0.8
#: a head lift must leave this many units on the ground: A_G determines the head only with >= 3 rows (eq. (7'))
MIN_GROUNDED = 3
#: m: the largest ``lead`` and ``past`` (five unit lengths of the paper's snake: further off is no longer "at" it)
LEAD_MAX = 0.5
#: m: the largest step ``height`` (the terrain's steps:HEIGHT, docs/terrain.md, allows (0, 0.1] m)
HEIGHT_MAX = 0.1
#: the head's support spheres behind the head point along its axis, in half unit lengths l (snake.model.builder):
#: the front pair 0.3 l, the rear sphere 1.7 l (0.3 l ahead of joint 1)
FRONT_SPHERES = 0.3
REAR_SPHERE = 1.7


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
    stop: s >= start + ramp_time, or inf (never: the lift is held to the end), the ramp down begins;
    faces: x m of the step faces (increasing, finite; empty: the time schedule above), module docstring "At a
        face"; with faces, start is the earliest time the head may be lifted and stop must be inf;
    lead: m in [0, LEAD_MAX], a stage is lifted when its up point is this close to the face;
    past: m in [0, LEAD_MAX], a stage is set down when its down point is this far beyond the face;
    climb: int in 0..n, the units carried over each face by tents after the head (0 without faces; two
        neighbouring stages may be up at once, and the units they lift must leave MIN_GROUNDED on the ground);
    climb_angle: e_r rad in (0, ANGLE_MAX], the elevation of the unit at the face in its tent (its apex
        2 l sin e_r must be at least height up);
    height: m in (0, HEIGHT_MAX], the step's height (the tents' front slope)."""

    angle: float = 0.35
    units: int = 0
    unit_angle: float = 0.0
    start: float = 1.0
    ramp_time: float = 0.5
    stop: float = math.inf
    faces: tuple[float, ...] = ()
    lead: float = 0.08
    past: float = 0.05
    climb: int = 0
    climb_angle: float = 0.38
    height: float = 0.02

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
        faces = self.faces
        if isinstance(faces, list):
            faces = tuple(faces)
            object.__setattr__(self, "faces", faces)
        if not isinstance(faces, tuple):
            raise ValueError(f"faces must be a list of x [m] (the step faces), got {self.faces!r}")
        for i, x in enumerate(faces):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise ValueError(f"faces[{i}] must be a finite x [m] in the ground frame, got {x!r}")
            if i and not x > faces[i - 1]:
                raise ValueError(f"faces must increase (the order the head meets them), got {list(faces)!r}")
        if not faces:
            if self.climb != 0:
                raise ValueError(f"climb must be 0 without faces (the units are lifted in turn at a face), got "
                                 f"{self.climb!r}")
            return
        if stop != math.inf:
            raise ValueError(f"stop must be inf with faces (a face sets the lift down), got {self.stop!r}")
        for name in ("lead", "past"):
            value = number(name)
            if not 0.0 <= value <= LEAD_MAX:
                raise ValueError(f"{name} must be in [0, {LEAD_MAX}] m, got {getattr(self, name)!r}")
        if isinstance(self.climb, bool) or not isinstance(self.climb, int) or self.climb < 0:
            raise ValueError(f"climb must be an integer >= 0 (units lifted in turn after the head), got "
                             f"{self.climb!r}")
        e = number("climb_angle")
        if not 0.0 < e <= ANGLE_MAX:
            raise ValueError(f"climb_angle must be in (0, {ANGLE_MAX}] rad, got {self.climb_angle!r}")
        h = number("height")
        if not 0.0 < h <= HEIGHT_MAX:
            raise ValueError(f"height must be in (0, {HEIGHT_MAX}] m, got {self.height!r}")

    @property
    def triggered(self) -> bool:
        """Whether the lift is triggered by the snake's position at the faces (``faces`` given), not by the
        clock."""
        return bool(self.faces)

    def validate(self, n_units: int, half_length: float | None = None) -> None:
        """The options against the snake of n_units: the ramp leaves at least MIN_GROUNDED units on the ground;
        with faces, climb <= n, any two neighbouring stages up at once (FaceTrigger.may_lift; the last of a face
        and the head at the next) leave MIN_GROUNDED too, and a tent's apex 2 l sin(climb_angle) is at least
        ``height`` above the grounded axis (l = half_length m, checked where given)."""
        if self.units > n_units - MIN_GROUNDED:
            raise ValueError(f"units must be in 0..{n_units - MIN_GROUNDED} for a snake of {n_units} units (three "
                             f"rows must stay on the ground), got {self.units}")
        if self.climb > n_units:
            raise ValueError(f"climb must be in 0..{n_units} for a snake of {n_units} units, got {self.climb}")
        if self.triggered:  # two neighbouring stages may be up at once (FaceTrigger.may_lift)
            lifted = [stage_pattern(self, k, n_units, 1.0)[1] for k in range(1 + self.climb)]
            pairs = list(zip(lifted, lifted[1:])) + ([(lifted[-1], lifted[0])] if len(self.faces) > 1 else [])
            most = max([int(np.count_nonzero(a | b)) for a, b in pairs] + [int(np.count_nonzero(lifted[0]))])
            if n_units - most < MIN_GROUNDED:
                raise ValueError(f"climb must leave {MIN_GROUNDED} units on the ground with two neighbouring stages "
                                 f"up (up to {most} units lifted) for a snake of {n_units} units, got {self.climb}")
        if self.climb > 0 and half_length is not None and 2.0 * half_length * math.sin(self.climb_angle) < \
                self.height:
            raise ValueError(f"climb_angle must put the tent's apex 2 l sin(climb_angle) at least height = "
                             f"{self.height:g} m up (l = {half_length:g} m), got {self.climb_angle!r} rad")

    def scale(self, t: float) -> tuple[float, float]:
        """(s, sdot [1/s]) at t s: 0 before start, the ramp up, 1 held, the ramp down from stop."""
        up, up_rate = cosine_scale(t, self.start, self.ramp_time)
        if t <= self.stop:
            return up, up_rate
        down, down_rate = cosine_scale(t, self.stop, self.ramp_time)
        return up - down, up_rate - down_rate

    def lift(self, t: float, n_units: int) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(lift (n,) rad, lift_rate (n,) rad/s, lifted (n,) bool) of eq. (1') at t s (module docstring), the
        protocol's ``lift(t)`` (controllers.python_law); None while nothing is lifted. The time schedule only:
        a lift with faces is :class:`FaceTrigger`'s."""
        if self.triggered:
            raise ValueError("a head lift with faces is triggered by the snake's position: use FaceTrigger")
        s, sdot = self.scale(t)
        if s == 0.0 and sdot == 0.0:
            return None
        pattern, lifted = stage_pattern(self, 0, n_units, 1.0)
        return s * pattern, sdot * pattern, lifted


def tent_angles(options: HeadLift, half_length: float) -> tuple[float, float]:
    """(e_f, e_r) rad of a climbing tent (module docstring, "At a face"): the unit at the face rises nose first by
    e_r = climb_angle about its rear joint, so its front joint (the apex) is 2 l sin e_r above the grounded axis;
    the unit (or the head) in front, whose front end is ``height`` up on the step, slopes down to it from the apex
    by e_f = asin(sin e_r - height / (2 l)). l = half_length m."""
    e_r = options.climb_angle
    return math.asin(math.sin(e_r) - options.height / (2.0 * half_length)), e_r


def stage_pattern(options: HeadLift, stage: int, n_units: int, half_length: float) -> tuple[np.ndarray, np.ndarray]:
    """(pattern (n,) rad, lifted (n,) bool) of one stage fully up: the relative lifts of eq. (1') (module
    docstring). Stage 0 is the head (``angle``, ``units``, ``unit_angle``); stage u + 1 the tent that carries unit
    u (0-based) over the face: elevations +e_f of the unit in front (u - 1; the head for u = 0) and -e_r of unit u
    (:func:`tent_angles`), every other unit flat. l = half_length m (used by the tents only)."""
    pattern = np.zeros(n_units)
    lifted = np.zeros(n_units, dtype=np.bool_)
    if stage == 0:
        k = options.units
        if k == 0:
            pattern[0] = options.angle
        else:
            pattern[0] = options.angle - options.unit_angle
            pattern[k] += options.unit_angle
        lifted[:k] = True
        return pattern, lifted
    u = stage - 1
    if not 0 <= u < n_units:
        raise ValueError(f"stage must be in 0..{n_units}, got {stage}")
    e_f, e_r = tent_angles(options, half_length)
    if u == 0:  # the head in front: anchored at unit 1, Lambda_1 = -e_f, so lam_h = +e_f (nose down)
        pattern[0] = -e_f - e_r
    else:
        pattern[u - 1] += e_f
        pattern[u] += -e_f - e_r
        lifted[u - 1] = True
    if u + 1 < n_units:
        pattern[u + 1] += e_r
    lifted[u] = True
    return pattern, lifted


def stage_points(stage: int, omega: np.ndarray, phi: np.ndarray, half_length: float) -> tuple[float, float]:
    """(x_up, x_down) m: the x (ground frame) of the points whose arrival at the face lifts stage ``stage`` (x_up >=
    face - lead) and sets it down (x_down >= face + past), from the planar chain of eq. (4) (omega (3,) [m, m,
    rad], phi (n,) rad, l = half_length m; every unit taken flat, so a lifted unit's point is off by at most
    l (1 - cos e) toward the head). Stage 0: the head's front spheres (FRONT_SPHERES l behind the head point);
    stage 1: the head's rear sphere, then unit 1's centre (its ring); stage u + 1: unit u's centre."""
    l = half_length
    x_h, c = float(omega[0]), math.cos(float(omega[2]))
    if stage == 0:
        x = x_h + FRONT_SPHERES * l * c
        return x, x
    centre = float(unit_positions(omega, phi, l)[stage - 1, 0])
    if stage == 1:
        return x_h + REAR_SPHERE * l * c, centre
    return centre, centre


class FaceTrigger:
    """The discrete state of a lift at a face (module docstring, "At a face"): for each stage (0 the head, u + 1
    the tent of unit u) when its ramp up began (``t_up`` s, nan: not yet) and when its ramp down began
    (``t_down`` s, nan: not yet). :meth:`advance` changes it once per control step from the state the controller
    sees; :meth:`lift` is a function of t and this state alone, so every evaluation of the backends within a
    step gets the same lifts. ``events``: (t s, stage, +1 up / -1 down) in order."""

    def __init__(self, options: HeadLift, n_units: int, half_length: float) -> None:
        if not options.triggered:
            raise ValueError("FaceTrigger needs a head lift with faces")
        options.validate(n_units, half_length)
        self.options = options
        self.n_units = n_units
        self.half_length = float(half_length)
        #: (pattern (n,) rad, lifted (n,) bool) of each of a face's stages (:func:`stage_pattern`)
        self.patterns = [stage_pattern(options, k, n_units, half_length) for k in range(1 + options.climb)]
        self.stages_per_face = len(self.patterns)
        self.reset()

    def reset(self) -> None:
        k = self.stages_per_face * len(self.options.faces)
        self.t_up = np.full(k, math.nan)
        self.t_down = np.full(k, math.nan)
        self.events: list[tuple[float, int, int]] = []

    @property
    def stage(self) -> int:
        """The next stage to be lifted (every face's stages in turn; t_up.size: every stage has been)."""
        return int(np.count_nonzero(~np.isnan(self.t_up)))

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray) -> None:
        """One control step at t s (:func:`stage_points` for the points x_up, x_down of each stage):

        * a stage fully up (ramp_time after its t_up) is set down once its x_down >= face + past;
        * the next stage is lifted once its x_up >= face - lead, t >= ``start``, the stage before it (if any) is
          fully up and the one before that has landed (:meth:`may_lift`), so at most two stages are off zero at
          once (in the measured runs: the one going down and the next going up).

        Stage k belongs to face k // m (m = 1 + climb stages per face) and is that face's stage k % m."""
        o, ramp, m = self.options, self.options.ramp_time, self.stages_per_face
        for k in np.flatnonzero(~np.isnan(self.t_up) & np.isnan(self.t_down)):
            x_down = stage_points(int(k) % m, omega, phi, self.half_length)[1]
            if t >= self.t_up[k] + ramp and x_down >= o.faces[k // m] + o.past:
                self.t_down[k] = float(t)
                self.events.append((float(t), int(k), -1))
        k = self.stage
        if k < self.t_up.size and t >= o.start and self.may_lift(k, t):
            if stage_points(k % m, omega, phi, self.half_length)[0] >= o.faces[k // m] - o.lead:
                self.t_up[k] = float(t)
                self.events.append((float(t), k, 1))

    def may_lift(self, k: int, t: float) -> bool:
        """Whether stage k may be lifted at t s as far as the other stages go: stage k - 1 fully up (ramp_time
        after its t_up; it may be on its way down already) and stage k - 2 landed (ramp_time after its t_down).
        Waiting for stage k - 1 to begin its way down instead can deadlock: the head's front pair is set down
        ``past`` beyond the face, but its rear sphere, 1.4 l behind them, stops at the face first (measured,
        docs/sinus-lifting.md)."""
        ramp = self.options.ramp_time
        if k >= 1 and not t >= self.t_up[k - 1] + ramp:
            return False
        if k >= 2:
            return not math.isnan(self.t_down[k - 2]) and t >= self.t_down[k - 2] + ramp
        return True

    def scale(self, t: float, stage: int) -> tuple[float, float]:
        """(s, sdot [1/s]) of stage ``stage`` at t s: its cosine ramp up from t_up, down from t_down."""
        t_up, t_down = self.t_up[stage], self.t_down[stage]
        if math.isnan(t_up):
            return 0.0, 0.0
        ramp = self.options.ramp_time
        s, sdot = cosine_scale(t, t_up, ramp)
        if not math.isnan(t_down):
            down, down_rate = cosine_scale(t, t_down, ramp)
            s, sdot = s - down, sdot - down_rate
        return s, sdot

    def lift(self, t: float) -> tuple[np.ndarray, np.ndarray, np.ndarray] | None:
        """(lift (n,) rad, lift_rate (n,) rad/s, lifted (n,) bool) at t s: the sum over the stages of s_k times
        stage k's pattern, lifted the union of the moving stages' units; None while nothing is lifted."""
        lift = rate = lifted = None
        for k in np.flatnonzero(~np.isnan(self.t_up)):
            s, sdot = self.scale(t, int(k))
            if s == 0.0 and sdot == 0.0:
                continue
            pattern, units = self.patterns[int(k) % self.stages_per_face]
            if lift is None:
                lift, rate, lifted = s * pattern, sdot * pattern, units.copy()
            else:
                lift, rate, lifted = lift + s * pattern, rate + sdot * pattern, lifted | units
        return None if lift is None else (lift, rate, lifted)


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
            options.validate(law.geometry.n_units, law.geometry.half_length)
        except ValueError as exc:
            raise ValueError(f"{HEAD_LIFT_KEY}.{exc}") from None
        self.law = law
        self.head_lift = options
        self.trigger = FaceTrigger(options, law.geometry.n_units, law.geometry.half_length) \
            if options.triggered else None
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
        """The head lift's (lift, lift_rate, lifted) at t s (:meth:`HeadLift.lift`, or :meth:`FaceTrigger.lift`
        with a face); None: nothing lifted."""
        if self.trigger is not None:
            return self.trigger.lift(float(t))
        return self.head_lift.lift(float(t), self.n_units)

    @property
    def lift_events(self) -> list[tuple[float, int, int]]:
        """A face-triggered lift's (t s, stage, +1 up / -1 down) so far (FaceTrigger.events); [] otherwise."""
        return [] if self.trigger is None else list(self.trigger.events)

    def reset(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.law.reset(t, omega, phi, gamma)
        if self.trigger is not None:
            self.trigger.reset()
        self.info = self.law.info

    def advance(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        self.law.advance(t, omega, phi, gamma)
        if self.trigger is not None:
            self.trigger.advance(float(t), omega, phi)

    def __call__(self, t: float, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> np.ndarray:
        """The law's u (2n,) rad/s at t s; its info carries the lifts at t for the backends."""
        u = self.law(t, omega, phi, gamma)
        info = self.law.info
        lift = self.lift(t)
        if lift is not None:
            info.lift, info.lift_rate, info.lifted = lift
        self.info = info
        return u
