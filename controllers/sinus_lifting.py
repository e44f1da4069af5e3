"""Section 5 in 3D: grouped alternation whose configuration groups are lifted by the pitch joints.

The paper ends section 5 with a conjecture: "in the motion of a 3D snake robot the pitch DOF could provide the
configuration matrix"; the configuration groups are lifted, both sides of the body rise as in a snake's
sinus-lifting, and the lifted parts, which do little for the motion, adjust the shape. This law is that
conjecture on the kinematic model with lifted units (snake.core.lifted, eq. (1')-(7') of docs/sinus-lifting.md).

**Roles.** As in the planar grouped law (controllers.grouped) one group is the motion group M. The units between
its members are lifted as *tents* (:func:`tent_starts`: a gap of two units between grounded supports is one tent,
elevations +e and -e; a gap of one stays on the ground; one or two units behind the last member rise as the
tail's cantilever). With fig12's groups this lifts both configuration groups, except unit 1 when M = {3, 6, 9}
(a single unit between the head and unit 3 cannot be tented: it stays grounded and absorbs its row with its
roll, as the planar law's configuration units do).

**Command** (eq. (7') on the grounded rows G, with v = omegadot_d - K (omega - omega_d) of eq. (8)):

    u1 = B_M^+ (A_M v - L_M liftdot) + (I - B_M^+ B_M) z,     u2_M = 0,
    u2_s = (A_s v - B_s u1 - L_s liftdot) / R   for the grounded units s outside M,
    u2_l = 0                                  for the lifted units (their rolls move nothing on the ground).

A, B and L are eq. (6')'s with projected lengths at the current lifts. Every grounded row holds exactly, so the
ideal model's head velocity is v; the lifted units' joints take part in u1 freely, which is the conjecture's "the
lifted parts adjust the shape". They are steered, not left to the minimum norm (which straightens the body until
no group can carry the motion): z = eps max(0, 1 - det_N / (SHAPE_TARGET threshold)) dV_N/dphi raises
det(A_N^T A_N) of the next group N in order, eq. (11)'s V = a det(A_N^T A_N) with a = 1/l^2 and its planar
gradient (controllers.manipulability; at the small lifts used, cos e > 0.99), fading out once N is ready.

**Schedule** (decided once per control step in :meth:`SinusLifting.advance`): on the ground the planar rule holds
(:func:`next_motion_group`); the tents of a motion group with det(A_M^T A_M) >= ``threshold`` rise by a cosine
ramp of ``ramp_time`` s to ``lift_angle`` rad (not before ``lift_delay`` s, so the command pipeline's start ramp
is over), are held, and land by the same ramp once det is below the threshold or is forecast to be by the end of
a landing (linearly over 1.5 ramps); the roles then pass on, on the ground. The lift at time t is a function of t
and this state only (:meth:`SinusLifting.lift`), so both backends apply the same lifts. Why these numbers
(0.12 rad, 0.3 s, 1e-2 m^2, eps 0.03) and what each rule prevents: docs/sinus-lifting.md, "The law".
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import numpy as np

from controllers.base import Geometry
from controllers.grouped import group_dets, group_of_units, validate_groups
from controllers.law import LawSpec
from controllers.manipulability import potential_gradient_kernel
from snake.core.kinematics import constraint_matrices_kernel
from snake.core.lifted import tent_lift
from snake.core.linalg import damped_pinv_kernel, gram_det3

__all__ = ["SinusLiftingOptions", "SinusLifting", "tent_starts", "cosine_ramp", "LAW"]

PHASES = ("ground", "lift", "hold", "land")  # the schedule's phases (module docstring)
SHAPE_TARGET = 2.0  # the shaping term fades out as the next group's det reaches this many thresholds
BEST_MARGIN = 1.5  # next_motion_group: how much larger the best det must be to take over below the threshold


def tent_starts(n_units: int, motion: np.ndarray) -> tuple[int, ...]:
    """0-based first units of the tents that lift everything between the motion group's units (module docstring).

    motion: sorted 0-based units that stay on the ground. The head is a grounded support in front of unit 0. In a
    gap of g units between two supports, tents start at the gap's 1st, 4th, ... unit while both tent units fit
    (a last single unit stays grounded); behind the last support every unit rises (tents cut at the tail)."""
    starts: list[int] = []
    supports = [-1, *[int(m) for m in motion]]
    for a, b in zip(supports, supports[1:]):
        starts.extend(range(a + 1, b - 1, 3))
    starts.extend(range(supports[-1] + 1, n_units, 3))
    return tuple(starts)


def next_motion_group(A: np.ndarray, group_of: np.ndarray, current: int, threshold: float) -> int:
    """The group that takes over on the ground: the next in order (after ``current``) whose det(A_g^T A_g) is at
    or above ``threshold`` [m^2] (section 5's "cycle" rule, controllers.grouped.grouped_switch with takeover
    "cycle"); where none is, the one with the largest det if it exceeds the current one's BEST_MARGIN times (the
    group nearest to being lifted waits as the motion group; the margin keeps near-equal dets from chattering).
    A: (n, 3) of eq. (6) with nothing lifted; group_of: (n,) int64."""
    dets = group_dets(A, group_of)
    for step in range(1, dets.size):
        g = (current + step) % dets.size
        if dets[g] >= threshold:
            return int(g)
    best = int(np.argmax(dets))
    return best if dets[best] > BEST_MARGIN * dets[current] else current


def cosine_ramp(t: float, t0: float, duration: float, e0: float, e1: float) -> tuple[float, float]:
    """(e, edot) of a cosine ramp from e0 at t0 to e1 at t0 + duration [s] (C1: zero rate at both ends); e0
    before t0, e1 after. e in the unit of e0, e1; edot per second."""
    s = (t - t0) / duration
    if s <= 0.0:
        return e0, 0.0
    if s >= 1.0:
        return e1, 0.0
    return (e0 + (e1 - e0) * 0.5 * (1.0 - math.cos(math.pi * s)),
            (e1 - e0) * 0.5 * math.pi / duration * math.sin(math.pi * s))


@dataclass(frozen=True, kw_only=True)
class SinusLiftingOptions:
    """Options of the sinus-lifting law (module docstring).

    groups: paper unit numbers (1-based), a partition of 1..n into groups of >= 3 (section 5);
    threshold: det(A_M^T A_M) [m^2] > 0 below which the tents land and the roles pass on;
    lift_angle: e rad in (0, 0.35], the tents' elevation (the rings of a tent's apex joint touch from ~0.34 rad
        on fig12's arc: docs/sinus-lifting.md);
    ramp_time: s > 0, the cosine ramp of a lift and of a landing;
    lift_delay: s >= 0, the first lift starts then (the command pipeline's start ramp is 0.5 s);
    shape_gain: eps >= 0 [rad/s per unit of V], the free joints' null-space term eps (I - B_M^+ B_M) dV/dphi with
        V = a det(A_N^T A_N), a = 1/l^2, N the next group in order (0: minimum-norm joints only);
    sigma_threshold, lambda_max: m > 0, the damped pseudo-inverse of B_M (snake.core.linalg)."""

    groups: tuple[tuple[int, ...], ...] = ((1, 4, 7), (2, 5, 8), (3, 6, 9))
    threshold: float = 1e-2
    lift_angle: float = 0.12
    ramp_time: float = 0.3
    lift_delay: float = 1.0
    shape_gain: float = 0.03
    sigma_threshold: float = 1e-3
    lambda_max: float = 1e-2

    def __post_init__(self) -> None:
        checks = (("threshold", 0.0, math.inf, "m^2"), ("lift_angle", 0.0, 0.35, "rad"),
                  ("ramp_time", 0.0, math.inf, "s"), ("sigma_threshold", 0.0, math.inf, "m"),
                  ("lambda_max", 0.0, math.inf, "m"))
        for name, lo, hi, unit in checks:
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and lo < value <= hi):
                bound = f"<= {hi}" if math.isfinite(hi) else "finite"
                raise ValueError(f"{name} must be > {lo} and {bound} [{unit}], got {value!r}")
        for name in ("lift_delay", "shape_gain"):
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (math.isfinite(value)
                                                                                     and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        if not isinstance(self.groups, (tuple, list)) or not all(isinstance(g, (tuple, list)) for g in self.groups):
            raise ValueError(f"groups must be a list of lists of unit numbers, got {self.groups!r}")


class SinusLifting:
    """The law (module docstring) with the protocol of controllers.python_law: compute, lift, reset, advance.

    Options: :class:`SinusLiftingOptions`' fields, as keywords."""

    def __init__(self, **options) -> None:
        self.options = SinusLiftingOptions(**{k: tuple(tuple(g) for g in v) if k == "groups" else v
                                              for k, v in options.items()})
        self.motion_group = -1
        self.switch_times: list[float] = []
        self.phase = "ground"
        self._n = 0
        self._group_of = np.zeros(0, dtype=np.int64)
        self._members: list[np.ndarray] = []
        self._starts: list[tuple[int, ...]] = []
        self._start("ground", 0.0, 0.0)  # _t0: start of the current ramp [s]; _e0: the elevation then [rad]

    # --------------------------------------------------------------------------------------------- set-up
    def validate(self, geometry: Geometry) -> None:
        """The groups against the snake's units (controllers.grouped.validate_groups); every group's tents must
        lift something (else nothing alternates)."""
        n = geometry.n_units
        members = validate_groups(n, self.options.groups)
        for g, units in zip(self.options.groups, members):
            if not tent_starts(n, units):
                raise ValueError(f"groups: with motion group {tuple(g)} no unit can be lifted as a tent")
        self._n = n
        self._group_of = group_of_units(n, self.options.groups)
        self._members = members
        self._starts = [tent_starts(n, m) for m in members]

    def reset(self, s) -> None:
        """Start of a run: the motion group with the largest det(A_g^T A_g) at the initial shape (the planar
        law's choice), nothing lifted."""
        A, _ = constraint_matrices_kernel(float(s.omega[2]), s.phi, s.l)  # planar: nothing is lifted yet
        self.motion_group = int(np.argmax(group_dets(A, self._group_of)))
        self.switch_times = []
        self._start("ground", 0.0, 0.0)

    # ------------------------------------------------------------------------------------------ schedule
    @property
    def motion_rows(self) -> np.ndarray:
        """0-based rows of the motion group, (3,) int64 for fig12's groups."""
        return self._members[self.motion_group]

    def elevation(self, t: float) -> tuple[float, float]:
        """The tents' elevation e [rad] and its rate [rad/s] at t s (the current phase's ramp)."""
        o = self.options
        if self.phase == "ground":
            return 0.0, 0.0
        if self.phase == "hold":
            return o.lift_angle, 0.0
        target = o.lift_angle if self.phase == "lift" else 0.0
        return cosine_ramp(t, self._t0, o.ramp_time, self._e0, target)

    def lift(self, t: float):
        """(lift (n,) rad, lift_rate (n,) rad/s, lifted (n,) bool) of the current motion group's tents at t s
        (snake.core.lifted.tent_lift, linear in e); None while nothing is lifted."""
        if self.motion_group < 0:
            return None
        e, edot = self.elevation(t)
        if e <= 0.0 and edot == 0.0:
            return None
        starts = self._starts[self.motion_group]
        lift, lifted = tent_lift(self._n, starts, e)
        rate, _ = tent_lift(self._n, starts, edot)
        return lift, rate, lifted

    def advance(self, s) -> None:
        """Once per control step at s.t: the schedule's transitions (module docstring). On the ground (before
        the first lift, after each landing) the planar rule holds: below the threshold the roles pass on
        (:func:`next_motion_group`); the tents of a motion group at or above it rise (after lift_delay)."""
        o, t = self.options, s.t
        ramp_over = t >= self._t0 + o.ramp_time - 1e-12
        if self.phase in ("lift", "hold"):
            det = gram_det3(np.ascontiguousarray(s.A[self.motion_rows]))
            rate = (det - self._det[1]) / (t - self._det[0]) if t > self._det[0] else 0.0
            self._det = (t, det)
            # land now where det is below the threshold or would be by the end of a landing started now (the
            # linear forecast over 1.5 ramps: det falls faster than linearly as a group nears its singular shape)
            if min(det, det + 1.5 * o.ramp_time * rate) < o.threshold:
                self._start("land", t, self.elevation(t)[0])  # from wherever the lift got to
            elif self.phase == "lift" and ramp_over:
                self.phase = "hold"
            return
        if self.phase == "land":
            if not ramp_over:
                return
            self.phase = "ground"
        # on the ground: nothing is lifted, s.A is eq. (6)'s
        if gram_det3(np.ascontiguousarray(s.A[self.motion_rows])) < o.threshold:
            new = next_motion_group(s.A, self._group_of, self.motion_group, o.threshold)
            if new != self.motion_group:
                self.motion_group = new
                self.switch_times.append(float(t))
        if t >= o.lift_delay - 1e-12 and gram_det3(np.ascontiguousarray(s.A[self.motion_rows])) >= o.threshold:
            self._start("lift", t, 0.0)

    def _start(self, phase: str, t: float, e0: float) -> None:
        self.phase, self._t0, self._e0 = phase, float(t), float(e0)
        self._det = (math.inf, math.nan)  # (t, det(A_M^T A_M)) of the last step of a lift or hold

    # ------------------------------------------------------------------------------------------- command
    def compute(self, s) -> np.ndarray:
        """u = [u1; u2] (2n,) rad/s of the module docstring at s (controllers.python_law.LawInput; A, B, L of
        eq. (6') at the lifts of s.lift, or eq. (6) where nothing is lifted)."""
        n = s.phi.size
        m = self.motion_rows
        rhs = s.A @ s.v  # A v, (n,) m/s
        if s.L is not None:
            rhs = rhs - s.L @ s.lift_rate
        Bm = np.ascontiguousarray(s.B[m])
        P, _, _ = damped_pinv_kernel(Bm, self.options.sigma_threshold, self.options.lambda_max)
        u = np.zeros(2 * n)
        u[:n] = P @ rhs[m]
        if self.options.shape_gain > 0.0:  # the free joints raise the next group's det (eq. (11)'s null space)
            nxt = self._members[(self.motion_group + 1) % len(self._members)]
            a = 1.0 / s.l ** 2
            eta = potential_gradient_kernel(float(s.omega[2]), s.phi, s.l, s.A, s.B, nxt, nxt, a, 0.0)
            # only while the next group is short of SHAPE_TARGET thresholds: ready to take over, not stiffened
            need = 1.0 - gram_det3(np.ascontiguousarray(s.A[nxt])) / (SHAPE_TARGET * self.options.threshold)
            z = self.options.shape_gain * max(need, 0.0) * eta
            u[:n] += z - P @ (Bm @ z)
        grounded = np.ones(n, dtype=bool) if s.lifted is None else ~s.lifted
        grounded[m] = False  # the motion rolls stay still
        rows = np.flatnonzero(grounded)
        u[n + rows] = (rhs[rows] - s.B[rows] @ u[:n]) / s.R
        return u


LAW = LawSpec(name="sinus_lifting", paper="section 5's conjecture (3D): configuration groups lifted by the pitch",
              options=SinusLiftingOptions, python=SinusLifting, order=6, compile_scenarios=("sinus_lifting",),
              compile_mujoco=True)
