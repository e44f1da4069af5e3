"""The collision-free bend range of a joint between two units, from the geometry of their rings.

Neighbouring rings sit on their unit axes at distance l on either side of the joint (section 1: unit length
2l, ring at the unit's middle). Bend the joint by theta about any axis through the joint point perpendicular
to the parent's axis (pure pitch, pure yaw, or the in-plane angle phi of a planar state: for a planar state
the angle between the two unit axes is |phi|, since cos(alpha) cos(beta) = cos(phi) for eq. (2)-(3)).

Two independent computations of the angle theta* at which the rings first touch, for the worst roll phases
(both rings roll, so every pair of phases occurs):

* :func:`ring_touch_angle` (closed form): let P be the bisector plane of the bend, through the joint point.
  With mirrored phases the two rings are mirror images in P, so they intersect as soon as one reaches P (a
  point of a ring on P is its own mirror image); and while no ring reaches P, P separates them, whatever
  the phases. So theta* is the smallest theta at which the support function of one ring in the direction n
  of P's normal (angle theta/2 from the parent's axis) reaches P:

      H(theta) = max_psi [ c S cos(psi) + sqrt(S^2 (a^2 sin^2(psi) + b^2 cos^2(psi)) + b^2 C^2) ] - l C = 0,

  S = sin(theta/2), C = cos(theta/2): the support function of one ellipsoid roller (semi-axes a along the
  ring tangent, b radial and axial, centre at radius c) whose radial direction is at angle psi from the
  bend direction; the worst phase puts a roller at the maximising psi. Solved by a bounded maximisation in psi
  and a root bracket in theta; no MuJoCo.
* :func:`snake.tools.bend_search.ring_touch_angle_by_search` (MuJoCo): the compiled ``shell`` model, one
  joint bent, both rings' phases on a grid, and ``mujoco.mj_geomDistance`` between the rollers of the two
  rings. It assumes neither the mirror argument nor the support function, and it needs the builder, which
  stores this module's range in every robot file: so it lives above the model, with the tools.

:func:`collision_free_range` (what the command pipeline uses) is the closed form intersected with the
joint box of ``params`` (pitch_range, yaw_range): ``tests/test_bend_range.py`` checks the two computations
against each other to 0.5 deg for both geometry presets and N in {6, 8, 16}. It covers the ring-ring pair of
neighbouring units. Joint 1 (head - unit 1) has no ring on its proximal side: unit 1's ring meets the head's
link and support spheres instead, later; :func:`snake.tools.bend_search.head_joint_range_by_search` gives that
range (search only).
"""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from functools import lru_cache

import mujoco
import numpy as np

from snake.model import names
from snake.model.params import ModelParams
from snake.model.ring import ring_geometry

__all__ = [
    "BendRange",
    "collision_free_range",
    "ring_touch_angle",
    "BEND_RANGE_FIELDS",
    "stored_range",
]

#: Order of the values in the robot file's ``<numeric name="collision_free_bend_range">``.
BEND_RANGE_FIELDS = ("yaw_lo", "yaw_hi", "pitch_lo", "pitch_hi", "touch")


@dataclass(frozen=True, kw_only=True)
class BendRange:
    """Collision-free joint range [rad] between neighbouring units: the paper's joint box (``pitch_range``,
    ``yaw_range``) cut by the ring-touch angle ``touch`` [rad] (the bend magnitude at which neighbouring
    rings first touch; ``math.pi`` if they never do). Keep a planar state's |phi_i| <= ``bend_limit``."""

    yaw_lo: float
    yaw_hi: float
    pitch_lo: float
    pitch_hi: float
    touch: float

    def __post_init__(self) -> None:
        for lo, hi in (("yaw_lo", "yaw_hi"), ("pitch_lo", "pitch_hi")):
            a, b = getattr(self, lo), getattr(self, hi)
            if not (math.isfinite(a) and math.isfinite(b) and -math.pi <= a < 0.0 < b <= math.pi):
                raise ValueError(f"BendRange.{lo}, {hi} = {a!r}, {b!r} [rad]: allowed -pi <= lo < 0 < hi <= pi")
        if not (0.0 < self.touch <= math.pi):
            raise ValueError(f"BendRange.touch = {self.touch!r} [rad]: allowed (0, pi]")

    @property
    def bend_limit(self) -> float:
        """Largest in-plane bend |phi| [rad] inside the range whatever the roll: min(|yaw_lo|, yaw_hi, touch)."""
        return min(-self.yaw_lo, self.yaw_hi, self.touch)

    def as_dict(self) -> dict[str, float]:
        return dataclasses.asdict(self)


def collision_free_range(params: ModelParams) -> BendRange:
    """Collision-free pitch and yaw range of a joint between two units of ``params`` [rad] (closed form)."""
    touch = ring_touch_angle(params)
    t = math.pi if touch is None else touch
    (p_lo, p_hi), (y_lo, y_hi) = params.pitch_range, params.yaw_range
    return BendRange(
        yaw_lo=max(y_lo, -t), yaw_hi=min(y_hi, t), pitch_lo=max(p_lo, -t), pitch_hi=min(p_hi, t), touch=t
    )


def stored_range(model: mujoco.MjModel) -> BendRange:
    """The :class:`BendRange` stored in a compiled model (built by snake.model.builder or read from a
    models/ file, where MuJoCo's writer rounds it to 6 significant digits)."""
    values = model.numeric(names.BEND_RANGE_NUMERIC).data
    return BendRange(**{f: float(v) for f, v in zip(BEND_RANGE_FIELDS, values, strict=True)})


def ring_touch_angle(params: ModelParams) -> float | None:
    """Bend angle theta* [rad] at which neighbouring rings first touch, worst phases (closed form, module
    docstring); None if they do not touch before theta = pi."""
    ring = ring_geometry(params)
    return _touch_closed_form(params.half_length, ring.a, ring.b, ring.c)


@lru_cache(maxsize=64)
def _touch_closed_form(l: float, a: float, b: float, c: float) -> float | None:
    # scipy.optimize imported here: a render process needs the bend limit of one geometry (its caption note),
    # and the import costs ~1.5 s of CPU in each
    from scipy.optimize import brentq, minimize_scalar

    def reach(theta: float) -> float:
        s, co = math.sin(theta / 2), math.cos(theta / 2)

        def neg_support(psi: float) -> float:
            sp, cp = math.sin(psi), math.cos(psi)
            return -(c * s * cp + math.sqrt(s * s * (a * a * sp * sp + b * b * cp * cp) + b * b * co * co))

        # the support is even in psi; psi in [0, pi/2] covers the side facing the bend (cos psi >= 0)
        grid = np.linspace(0.0, math.pi / 2, 91)
        k = int(np.argmin([neg_support(p) for p in grid]))
        lo, hi = grid[max(k - 1, 0)], grid[min(k + 1, grid.size - 1)]
        best = minimize_scalar(neg_support, bounds=(lo, hi), method="bounded", options={"xatol": 1e-10})
        return -min(float(best.fun), neg_support(grid[k])) - l * co

    thetas = np.linspace(0.0, math.pi, 181)
    for t0, t1 in zip(thetas[:-1], thetas[1:], strict=True):
        if reach(t1) >= 0.0:
            if reach(t0) >= 0.0:  # touching when straight: l <= b
                return 0.0
            return float(brentq(reach, t0, t1, xtol=1e-12))
    return None
