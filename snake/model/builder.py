"""Parametric MJCF model of the omnidirectional snake (Ye, Ma, Li, Wang 2004, section 1), built with MjSpec.

Public API:

* :func:`build_spec` ``(params) -> mujoco.MjSpec``: the robot alone (head, units, rings, tendons, motors),
  no floor. This is what ``models/omnisnakeN.xml`` holds.
* :func:`build_model` ``(params, *, scene=True) -> (mujoco.MjModel, mujoco.MjSpec)``: the compiled model
  and the spec it came from; with ``scene=True`` (default) the robot inside the scene of
  :mod:`snake.model.scene` (floor, lights, cameras, solver and contact options), i.e. what
  ``models/sceneN.xml`` compiles to.
* :func:`build_rig_spec` ``(params) -> mujoco.MjSpec``: one unit with its ring on x/y/z slides and a roll
  hinge, in the scene, for the single-unit rolling and axial-drag checks.

Frames (fixed conventions): every link body has local +y along the link axis pointing away from the head,
+z up when upright, x = y cross z; an upright link at world in-plane angle psi has orientation
Rz(psi - pi/2). The head body's origin is the head point (x_h, y_h) of eq. (4) at axis height R; its
distal end (0, 2l, 0) is joint 1.

Layouts:

* ``chain`` (default, eq. (1) literally): unit body i hangs at its parent's distal end (0, 2l, 0) with
  three hinges in series, roll about local y, pitch about local x, yaw about local z (MuJoCo applies the
  joints of one body in order as intrinsic rotations, so the joint rotation is
  Rot(y, gamma) Rot(x, alpha) Rot(z, beta)). The ring is fixed to the unit.
* ``shell``: unit body i (the spine) has pitch then yaw hinges and stays upright; the ring sits on a shell
  body at the unit centre with its own roll hinge about the unit axis.

Roll is unlimited in both: the paper's rigid-shape motions (Fig. 8) roll the units many turns, so any roll
limit would end them; the paper's +-2 pi workspace is not a mechanical stop of an omni-wheel ring.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from snake.model import names, wheeled
from snake.model import scene as scene_mod
from snake.model.bend_range import BEND_RANGE_FIELDS, collision_free_range
from snake.model.coupling import coupling_matrix
from snake.model.params import ModelParams
from snake.model.ring import RingGeometry, ring_geometry

__all__ = [
    "build_spec",
    "build_model",
    "build_rig_spec",
    "collision_bits",
    "unit_collision_bit",
    "ROLLER_CONTYPE",
    "ROLLER_CONAFFINITY",
    "WORLD_BIT",
    "HEAD_BIT",
]

_HINGE = mujoco.mjtJoint.mjJNT_HINGE
_SLIDE = mujoco.mjtJoint.mjJNT_SLIDE

#: Collision bits without self-collision (``params.self_collision=False``, the earlier model): rollers and
#: head supports are contype 2 / conaffinity 1, the floor 1 / 1; (2 & 1) == 0 both ways, so rollers touch only
#: the ground and every other geom is visual (contype 0, conaffinity 0).
ROLLER_CONTYPE = 2
ROLLER_CONAFFINITY = 1

#: Collision bits with self-collision (the default). Bit 0 is the world (floor, later terrain: contype 1 /
#: conaffinity 1), bit 1 the head, bit 2 + (i mod 29) unit i (its body cylinder, ring of rollers, shell hub).
#: A robot geom has contype = its own bit and conaffinity = world | every robot bit but its own, so MuJoCo's
#: test (contype1 & conaffinity2) || (contype2 & conaffinity1) passes for geoms of different links and for
#: robot-world pairs, and fails inside one link: the N overlapping rollers of one ring never touch each
#: other (they are sibling bodies, which MuJoCo's parent-child filter would not exclude). Parent-child body
#: pairs (head-unit 0 body, unit i body - unit i+1 body) are excluded by MuJoCo's own parent filter; they
#: meet at the joint. Units 29 apart share a bit (no contact between them): only snakes of n > 29 units
#: lose pairs. The broad phase discards the pairs whose bounding boxes do not overlap, so the pairs that
#: reach the narrow phase are those that can really touch (docs/model.md, "Self-collision").
WORLD_BIT = 1 << 0
HEAD_BIT = 1 << 1
_UNIT_BIT0 = 2
_N_UNIT_BITS = 29  # bits 2..30; bit 31 is the sign bit of MuJoCo's int contype


def unit_collision_bit(i: int) -> int:
    """Collision bit of unit ``i`` (0-based) under self-collision."""
    return 1 << (_UNIT_BIT0 + i % _N_UNIT_BITS)


def collision_bits(params: ModelParams, owner: int | None, *, contact: bool = True) -> tuple[int, int]:
    """(contype, conaffinity) of a geom of the head (``owner=None``) or of unit ``owner``.

    ``contact=False``: a visual geom (0, 0). Without self-collision only rollers and head supports collide, with
    the floor only (:data:`ROLLER_CONTYPE`); with it see :data:`WORLD_BIT`.
    """
    if not contact:
        return 0, 0
    if not params.self_collision:
        return ROLLER_CONTYPE, ROLLER_CONAFFINITY
    own = HEAD_BIT if owner is None else unit_collision_bit(owner)
    robot = HEAD_BIT
    for i in range(min(params.n_units, _N_UNIT_BITS)):
        robot |= unit_collision_bit(i)
    return own, WORLD_BIT | (robot & ~own)


#: Shell layout: share of unit_mass carried by the ring's hub (the rest by the spine); the chain's unit is one
#: rigid body. A massless hub would leave the shell's own body without inertia, which MuJoCo rejects.
_SHELL_HUB_MASS_FRACTION = 0.2

_HEAD_RGBA = [0.85, 0.45, 0.15, 1.0]
_UNIT_RGBA = [0.25, 0.45, 0.75, 1.0]
_HUB_RGBA = [0.35, 0.35, 0.4, 1.0]
_ROLLER_RGBA = ([0.12, 0.12, 0.12, 1.0], [0.55, 0.55, 0.55, 1.0])  # alternating, so spin is visible
_SUPPORT_RGBA = [0.6, 0.6, 0.6, 1.0]


def build_spec(params: ModelParams) -> mujoco.MjSpec:
    """The robot of ``params`` (no floor, no options) as an MjSpec; see the module docstring for frames.
    ``params.robot == "wheeled"``: the passive-wheel snake of :mod:`snake.model.wheeled` (same head and links)."""
    spec = mujoco.MjSpec()
    spec.modelname = f"{_robot_model_name(params)}{params.n_links}"
    _set_compiler(spec)
    ring = ring_geometry(params)
    parent = _add_head(spec, params)
    for i in range(params.n_units):
        if params.robot == "wheeled":
            parent = _add_wheeled_unit(parent, params, i)
        else:
            parent = _add_unit(parent, params, ring, i)
    _add_drive(spec, params)
    bend = collision_free_range(params)
    spec.add_numeric(name=names.BEND_RANGE_NUMERIC, data=[getattr(bend, f) for f in BEND_RANGE_FIELDS])
    return spec


def build_model(params: ModelParams, *, scene: bool = True) -> tuple[mujoco.MjModel, mujoco.MjSpec]:
    """Compile the robot (``scene=False``) or robot-in-scene (default). Returns (model, spec).

    The spec is the live object the model was compiled from (edit it and ``spec.recompile`` if needed).
    """
    spec = build_spec(params)
    if scene:
        scene_mod.add_scene(spec, params)
    return spec.compile(), spec


def build_rig_spec(params: ModelParams) -> mujoco.MjSpec:
    """Single-unit rig (notes section 2) in the scene: one unit body with the snake's ring, on slides x, y, z
    plus a roll hinge about its axis (world y), so the axle stays horizontal (one ring alone would tip).

    The ring's centre is the body origin, at height R. Velocity servos (gain ``params.kv``) on the roll hinge
    and a stiff one (1000 N s/m) on the axial slide y, named :func:`snake.model.names.rig_actuator`; slides x and z
    are free.
    """
    spec = mujoco.MjSpec()
    spec.modelname = "omnisnake_rig"
    _set_compiler(spec)
    ring = ring_geometry(params)
    R = params.roll_radius
    body = spec.worldbody.add_body(name=names.RIG_BODY, pos=[0.0, 0.0, R])
    for k, axis in enumerate("xyz"):
        body.add_joint(name=names.rig_slide(axis), type=_SLIDE, axis=np.eye(3)[k].tolist())
    body.add_joint(
        name=names.RIG_ROLL_JOINT, type=_HINGE, axis=[0.0, 1.0, 0.0], armature=params.joint_armature
    )
    hl = params.half_length
    body.add_geom(
        name=names.unit_geom(0),
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        fromto=[0.0, -hl, 0.0, 0.0, hl, 0.0],
        size=[params.unit_radius, 0.0, 0.0],
        mass=params.unit_mass,
        contype=0,
        conaffinity=0,
        rgba=_UNIT_RGBA,
    )
    body.add_site(name=names.unit_centre_site(0), pos=[0.0, 0.0, 0.0], size=[0.005, 0.005, 0.005])
    _add_ring(body, params, ring, 0, [0.0, 0.0, 0.0])
    for joint, kv in ((names.RIG_ROLL_JOINT, params.kv), (names.rig_slide("y"), 1000.0)):
        act = spec.add_actuator(
            name=names.rig_actuator(joint), target=joint, trntype=mujoco.mjtTrn.mjTRN_JOINT
        )
        act.set_to_velocity(kv=kv)
    scene_mod.add_scene(spec, params)
    return spec


# ----------------------------------------------------------------------------------------------------


def _contact_kw(params: ModelParams, owner: int | None, *, contact: bool = True) -> dict:
    """contype/conaffinity of a geom of the head (``owner=None``) or unit ``owner`` and, under
    self-collision, the robot-robot contact parameters: friction ``params.self_friction`` (rubber on rubber;
    equal priorities, so MuJoCo takes the larger of two equal values) and the floor's solref. Floor contacts
    take the floor's parameters regardless (its priority is higher)."""
    contype, conaffinity = collision_bits(params, owner, contact=contact)
    kw: dict = {"contype": contype, "conaffinity": conaffinity}
    if contact and params.self_collision:
        kw["friction"] = list(params.self_friction)
        kw["solref"] = scene_mod.contact_solref(params)
    return kw


def _set_compiler(spec: mujoco.MjSpec) -> None:
    spec.compiler.degree = False  # radians everywhere (MjSpec reads ranges in degrees by default)
    spec.compiler.autolimits = True


def _add_head(spec: mujoco.MjSpec, params: ModelParams) -> mujoco.MjsBody:
    """Head link: freejoint body at the head point, axis height R, heading +y (theta_h = pi/2) in qpos0.

    No roll joint. It stands on three small spheres that are ideal omni casters: condim 1 (frictionless) and
    priority 2 (> the floor's 1) so the contact really takes condim 1 (notes pitfall 4). They add no lateral
    constraint, like the paper's passive head wheels (the head has no row in A).
    """
    hl, R, rs = params.half_length, params.roll_radius, params.head_support_radius
    head = spec.worldbody.add_body(name=names.HEAD_BODY, pos=[0.0, 0.0, R])
    head.add_freejoint(name=names.HEAD_JOINT)
    head.add_geom(
        name=names.HEAD_GEOM,
        type=mujoco.mjtGeom.mjGEOM_CAPSULE,
        fromto=[0.0, 0.0, 0.0, 0.0, 2 * hl, 0.0],
        size=[params.unit_radius, 0.0, 0.0],
        mass=params.head_mass,
        rgba=_HEAD_RGBA,
        **_contact_kw(params, None, contact=params.self_collision),
    )
    head.add_site(name=names.HEAD_POINT_SITE, pos=[0.0, 0.0, 0.0], size=[0.005, 0.005, 0.005])
    head.add_site(name=names.HEAD_TIP_SITE, pos=[0.0, 2 * hl, 0.0], size=[0.005, 0.005, 0.005])
    w = params.head_support_half_width
    z = -(R - rs)
    solref = scene_mod.contact_solref(params)
    for k, (x, y) in enumerate(((-w, 0.3 * hl), (w, 0.3 * hl), (0.0, 1.7 * hl))):
        head.add_geom(
            name=names.head_leg_geom(k),
            type=mujoco.mjtGeom.mjGEOM_CAPSULE,
            fromto=[x, y, 0.0, x, y, z],
            size=[0.004, 0.0, 0.0],
            mass=0.0,
            contype=0,
            conaffinity=0,
            rgba=_SUPPORT_RGBA,
        )
        head.add_geom(
            name=names.head_support_geom(k),
            type=mujoco.mjtGeom.mjGEOM_SPHERE,
            pos=[x, y, z],
            size=[rs, 0.0, 0.0],
            mass=0.0,
            contype=collision_bits(params, None)[0],
            conaffinity=collision_bits(params, None)[1],
            condim=1,
            priority=2,
            solref=solref,
            rgba=_SUPPORT_RGBA,
        )
    return head


def _joint(
    body: mujoco.MjsBody, name: str, axis: list[float], params: ModelParams, rng: tuple[float, float] | None
) -> None:
    kw = {} if rng is None else {"range": list(rng)}
    body.add_joint(
        name=name, type=_HINGE, axis=axis, armature=params.joint_armature, damping=params.joint_damping, **kw
    )


def _add_unit(parent: mujoco.MjsBody, params: ModelParams, ring: RingGeometry, i: int) -> mujoco.MjsBody:
    """Unit i at the parent's distal end; returns the body the next unit hangs from."""
    hl = params.half_length
    body = parent.add_body(name=names.unit_body(i), pos=[0.0, 2 * hl, 0.0])
    x_axis, y_axis, z_axis = [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]
    if params.layout == "chain":
        _joint(body, names.roll_joint(i), y_axis, params, None)
    _joint(body, names.pitch_joint(i), x_axis, params, params.pitch_range)
    _joint(body, names.yaw_joint(i), z_axis, params, params.yaw_range)
    hub_mass = 0.0 if params.layout == "chain" else _SHELL_HUB_MASS_FRACTION * params.unit_mass
    body.add_geom(
        name=names.unit_geom(i),
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        fromto=[0.0, 0.1 * hl, 0.0, 0.0, 1.9 * hl, 0.0],
        size=[params.unit_radius, 0.0, 0.0],
        mass=params.unit_mass - hub_mass,
        rgba=_UNIT_RGBA,
        **_contact_kw(params, i, contact=params.self_collision),
    )
    body.add_site(name=names.unit_centre_site(i), pos=[0.0, hl, 0.0], size=[0.005, 0.005, 0.005])
    if params.layout == "chain":
        _add_ring(body, params, ring, i, [0.0, hl, 0.0])
    else:
        shell = body.add_body(name=names.shell_body(i), pos=[0.0, hl, 0.0])
        _joint(shell, names.roll_joint(i), y_axis, params, None)
        shell.add_geom(
            name=names.shell_geom(i),
            type=mujoco.mjtGeom.mjGEOM_CYLINDER,
            fromto=[0.0, -0.3 * hl, 0.0, 0.0, 0.3 * hl, 0.0],
            size=[ring.c - ring.b, 0.0, 0.0],
            mass=hub_mass,
            rgba=_HUB_RGBA,
            **_contact_kw(params, i, contact=params.self_collision),
        )
        _add_ring(shell, params, ring, i, [0.0, 0.0, 0.0])
    return body


def _add_wheeled_unit(parent: mujoco.MjsBody, params: ModelParams, i: int) -> mujoco.MjsBody:
    """Wheeled robot: unit i at the parent's distal end with its yaw hinge, body cylinder, centre site and the
    two wheels of :func:`snake.model.wheeled.add_wheels` (world contacts only); returns the unit body."""
    hl = params.half_length
    body = parent.add_body(name=names.unit_body(i), pos=[0.0, 2 * hl, 0.0])
    _joint(body, names.yaw_joint(i), [0.0, 0.0, 1.0], params, params.yaw_range)
    body.add_geom(
        name=names.unit_geom(i),
        type=mujoco.mjtGeom.mjGEOM_CYLINDER,
        fromto=[0.0, 0.1 * hl, 0.0, 0.0, 1.9 * hl, 0.0],
        size=[params.unit_radius, 0.0, 0.0],
        mass=params.unit_mass,
        rgba=_UNIT_RGBA,
        **_contact_kw(params, i, contact=params.self_collision),
    )
    body.add_site(name=names.unit_centre_site(i), pos=[0.0, hl, 0.0], size=[0.005, 0.005, 0.005])
    world_only = {"contype": 0, "conaffinity": WORLD_BIT, "solref": scene_mod.contact_solref(params)}
    wheeled.add_wheels(body, params, i, [0.0, hl, 0.0], world_only)
    return body


def _robot_model_name(params: ModelParams) -> str:
    return names.WHEELED_MODEL if params.robot == "wheeled" else names.ROBOT_MODEL


def _add_ring(
    body: mujoco.MjsBody, params: ModelParams, ring: RingGeometry, i: int, centre: list[float]
) -> None:
    """N roller bodies round ``centre`` in the local x-z plane; roller j at angle theta_j = 2 pi j / N from
    the downward direction, towards +x. Each roller body is Ry(-theta_j): its x axis is the ring tangent (the
    spin hinge and the ellipsoid's long semi-axis a), its -z axis the outward radial. Tip of roller 0 at depth
    c + b."""
    for j in range(params.n_rollers):
        theta = 2.0 * math.pi * j / params.n_rollers
        pos = [centre[0] + ring.c * math.sin(theta), centre[1], centre[2] - ring.c * math.cos(theta)]
        quat = [math.cos(-theta / 2), 0.0, math.sin(-theta / 2), 0.0]
        roller = body.add_body(name=names.roller_body(i, j), pos=pos, quat=quat)
        roller.add_joint(
            name=names.roller_joint(i, j), type=_HINGE, axis=[1.0, 0.0, 0.0], damping=params.roller_damping
        )
        roller.add_geom(
            name=names.roller_geom(i, j),
            type=mujoco.mjtGeom.mjGEOM_ELLIPSOID,
            size=[ring.a, ring.b, ring.b],
            mass=params.roller_mass,
            condim=3,
            rgba=_ROLLER_RGBA[j % 2],
            **_contact_kw(params, i),
        )


def _add_drive(spec: mujoco.MjSpec, params: ModelParams) -> None:
    """Per unit: ``drive="coupled"``: three fixed tendons s = C @ (roll, pitch, yaw) and a motor on each;
    ``drive="direct"``: a motor on each joint. Velocity semantics either way (ctrl = tendon or joint rate)."""
    if params.robot == "wheeled":  # one direct motor per yaw joint
        for i in range(params.n_units):
            act = spec.add_actuator(
                name=names.yaw_motor(i), target=names.yaw_joint(i), trntype=mujoco.mjtTrn.mjTRN_JOINT
            )
            _configure_motor(act, params, params.yaw_range)
        return
    C = coupling_matrix(params)
    joint_ranges = (None, params.pitch_range, params.yaw_range)
    for i in range(params.n_units):
        joints = names.unit_joints(i)
        for k in range(3):
            if params.drive == "coupled":
                tendon = spec.add_tendon(name=names.drive_tendon(i, k))
                for j in range(3):
                    if C[k, j] != 0.0:
                        tendon.wrap_joint(joints[j], float(C[k, j]))
                target, trn = names.drive_tendon(i, k), mujoco.mjtTrn.mjTRN_TENDON
            else:
                target, trn = joints[k], mujoco.mjtTrn.mjTRN_JOINT
            act = spec.add_actuator(name=names.actuator(i, k), target=target, trntype=trn)
            _configure_motor(act, params, _tendon_range(C[k], joint_ranges))


def _configure_motor(act: mujoco.MjsActuator, params: ModelParams, act_range: tuple[float, float] | None) -> None:
    """Velocity semantics, ctrl and force limits of one motor; ``act_range``: the setpoint range of an
    intvelocity motor (None: unlimited)."""
    if params.actuator == "velocity":
        act.set_to_velocity(kv=params.kv)
    else:
        act.set_to_intvelocity(kp=params.kp, kv=params.intvelocity_kv)
        if act_range is not None:  # the integrated setpoint must not wind past the joint limits
            act.actlimited = True
            act.actrange = list(act_range)
    act.ctrllimited = True
    act.ctrlrange = [-params.ctrl_limit, params.ctrl_limit]
    act.forcelimited = True
    act.forcerange = [-params.force_limit, params.force_limit]


def _tendon_range(row: np.ndarray, joint_ranges: tuple) -> tuple[float, float] | None:
    """Interval of s = row @ q over the joint box, or None if an unlimited joint enters the row."""
    lo = hi = 0.0
    for c, rng in zip(row, joint_ranges, strict=True):
        if c == 0.0:
            continue
        if rng is None:
            return None
        a, b = c * rng[0], c * rng[1]
        lo += min(a, b)
        hi += max(a, b)
    return lo, hi
