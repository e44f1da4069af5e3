"""The classic snake on passive wheels (the paper's ref. [4]) as a second robot: ``ModelParams.robot = "wheeled"``.

The paper's introduction contrasts its omni-unit snake with this robot: plain wheels give each link a lateral
(no side-slip) constraint, the joints are its only actuators, and it stops at singular shapes. The model keeps
everything of :mod:`snake.model.builder` that is not the rolling mechanism, so both robots compare link for link:

* the same links: the head (freejoint, its three frictionless supports: the head adds no constraint) and n units
  of length 2l, the same body names (:func:`snake.model.names.unit_body`), masses and unit centre sites;
* per unit **one yaw hinge** about the link's local z (range ``params.yaw_range``; no roll, no pitch joint) with
  one velocity motor on it (:func:`snake.model.names.yaw_motor`, gain ``kv``, the same force and ctrl limits);
* per unit **a pair of plain passive wheels**: bodies at +-:data:`WHEEL_HALF_TRACK` along the unit's local x
  (lateral) from the unit centre, each on a hinge about local x (the axle is perpendicular to the link axis, so
  the wheels roll along the link axis and resist sideways motion by friction), bearing damping
  :data:`WHEEL_DAMPING`. The wheel radius is ``params.roll_radius`` = R, so the link axes sit at height R as on
  the omni robot. The two wheels together carry the mass of the omni unit's ring (N rollers), so a unit weighs
  the same on both robots.

Wheel shape (docs/paper-notes.md, "The passive-wheel snake"): a thin cylinder (a disc of half-width
``params.wheel_half_width``, 6 mm by default) rather than a sphere. A sphere of radius R = 0.1 m would be a
ball twice the unit's length, the two of one unit overlapping by 0.1 m; the disc is the wheel of a real robot
and meets a plane (or a terrain box) at its rim, one point per rim edge, on a line across the axle: the contact
stays under the axle while it rolls (no geometric ripple; tests/test_wheeled.py measures the axis height).

Collisions: the links' body cylinders and the head collide under self-collision exactly as on the omni robot
(:func:`snake.model.builder.collision_bits`). The wheels touch only the world (contype 0, conaffinity
:data:`snake.model.builder.WORLD_BIT`: the floor and every terrain geom on the world bit), not each other: with
R = 0.1 m a wheel is twice as long as its unit, so the discs of neighbouring units at one track width overlap
already on a straight snake. The omni model first kept ring-ring contacts off for the same reason.
"""

from __future__ import annotations

import mujoco

from snake.model import names
from snake.model.params import ModelParams

__all__ = ["WHEEL_HALF_TRACK_MARGIN", "WHEEL_DAMPING", "wheel_half_track", "add_wheels"]

#: Clearance [m] between the body cylinder (radius ``params.unit_radius``) and the inner face of a wheel.
WHEEL_HALF_TRACK_MARGIN = 0.004
#: Bearing damping [N m s/rad] of each wheel axle: small, so a free wheel spins up within a control step
#: (time constant I / d = m R^2 / 2 / d = 0.04 kg * 0.01 m^2 / 2 / 1e-4 = 2 s against an axial drag
#: d v / R^2 = 1e-4 * 0.1 / 0.01 = 1 mN per wheel at 0.1 m/s: 0.3 % of the unit's weight, like the rollers').
WHEEL_DAMPING = 1e-4

_WHEEL_RGBA = ([0.12, 0.12, 0.12, 1.0], [0.55, 0.55, 0.55, 1.0])


def wheel_half_track(params: ModelParams) -> float:
    """Half the wheel track [m]: unit axis to a wheel's mid-plane, unit_radius + margin + wheel half-width."""
    return params.unit_radius + WHEEL_HALF_TRACK_MARGIN + params.wheel_half_width


def add_wheels(body: mujoco.MjsBody, params: ModelParams, i: int, centre: list[float], contact: dict) -> None:
    """The two passive wheels of unit ``i`` on ``body`` (the unit's link body), centred on ``centre`` (its local
    unit centre, (0, l, 0)): wheel s at local x = (2 s - 1) * :func:`wheel_half_track`, hinge about local x,
    cylinder of radius R and half-width ``params.wheel_half_width``, mass n_rollers * roller_mass / 2, condim 3.
    ``contact``: the geoms' contype, conaffinity and solref (the builder's: world only, module docstring)."""
    w = wheel_half_track(params)
    mass = 0.5 * params.n_rollers * params.roller_mass
    for s in names.WHEEL_SIDES:
        x = (2 * s - 1) * w
        wheel = body.add_body(name=names.wheel_body(i, s), pos=[centre[0] + x, centre[1], centre[2]])
        wheel.add_joint(
            name=names.wheel_joint(i, s), type=mujoco.mjtJoint.mjJNT_HINGE, axis=[1.0, 0.0, 0.0],
            damping=WHEEL_DAMPING,
        )
        wheel.add_geom(
            name=names.wheel_geom(i, s),
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            fromto=[-params.wheel_half_width, 0.0, 0.0, params.wheel_half_width, 0.0, 0.0],
            size=[params.roll_radius, 0.0, 0.0],
            mass=mass,
            condim=3,
            rgba=_WHEEL_RGBA[s],
            **contact,
        )
