"""Parameters of the MuJoCo model of the omnidirectional snake (Ye, Ma, Li, Wang 2004, section 1).

One frozen, keyword-only dataclass, :class:`ModelParams`, validated in ``__post_init__``. Defaults are the
paper's simulation values (l = 0.05 m, R = 0.1 m, head + 6 units) plus the prototype's measured choices
(``docs/model.md``, "Choices and why", which lists every field with its unit). Geometry presets by name:
:data:`GEOMETRIES`, :meth:`ModelParams.with_geometry`. Sweeps use ``dataclasses.replace``. SI units and radians
throughout."""

from __future__ import annotations

import dataclasses
import math
from dataclasses import dataclass
from typing import Any

from snake.model.terrain import parse_terrain

__all__ = [
    "ModelParams",
    "LAYOUTS",
    "DRIVES",
    "ACTUATORS",
    "INTEGRATORS",
    "CONES",
    "ROBOTS",
    "FIELD_DOCS",
    "GEOMETRIES",
    "CUSTOM_GEOMETRY",
    "geometry_for_roll_radius",
]

LAYOUTS = ("chain", "shell")
DRIVES = ("coupled", "direct")
ACTUATORS = ("velocity", "intvelocity")
INTEGRATORS = ("implicitfast", "implicit", "RK4")
CONES = ("elliptic", "pyramidal")
#: The robot built from the parameters: ``omni`` the paper's snake (rings of rollers, roll-pitch-yaw joints),
#: ``wheeled`` the classic passive-wheel snake of the paper's ref. [4] (snake.model.wheeled: yaw joints, two plain
#: wheels per unit).
ROBOTS = ("omni", "wheeled")

#: Named geometry presets: the fields each one fixes (every other field keeps its own value).
#:
#: * ``paper``: section 4's l = 0.05 m, R = 0.1 m with b = 0.2 R rollers. Neighbouring rings touch from
#:   about 40 deg of bend (docs/model.md, "Collision-free bend range").
#: * ``clear``: the same l with a ring that lets the paper's +-90 deg yaw through: R = 0.045 m, b = 0.01 m
#:   (0.22 R), a thinner body cylinder (0.02 m < R - 2b) and the roller bearing damping scaled with b^2 so
#:   the axial drag d v / b^2 stays that of the paper geometry.
GEOMETRIES: dict[str, dict[str, float | None]] = {
    "paper": {
        "roll_radius": 0.1,
        "roller_radius": 0.02,
        "roller_half_length": None,
        "unit_radius": 0.035,
        "roller_damping": 1e-5,
    },
    "clear": {
        "roll_radius": 0.045,
        "roller_radius": 0.01,
        "roller_half_length": None,
        "unit_radius": 0.02,
        "roller_damping": 1e-5 * (0.01 / 0.02) ** 2,
    },
}
#: :attr:`ModelParams.geometry` of parameters that match no preset.
CUSTOM_GEOMETRY = "custom"


def geometry_for_roll_radius(roll_radius: float) -> str | None:
    """The preset of :data:`GEOMETRIES` with this roll radius [m] (a control law knows only R), else None."""
    for name, fields in GEOMETRIES.items():
        if fields["roll_radius"] == roll_radius:
            return name
    return None

#: field -> (unit, description); used for error messages and the parameter table of docs/model.md.
FIELD_DOCS: dict[str, tuple[str, str]] = {
    "n_units": ("-", "number of rolling units n (= joints); links = n + 1 with the head"),
    "half_length": ("m", "half unit length l; every link (head included) is 2l long"),
    "roll_radius": ("m", "roll radius R: unit axis to ground contact, mean over the ring's rotation"),
    "n_rollers": ("-", "passive rollers N per ring"),
    "roller_radius": ("m", "roller spin radius b (short semi-axis of the ellipsoid)"),
    "roller_half_length": ("m", "roller long semi-axis a along the ring tangent; None: minimise the ripple"),
    "unit_radius": ("m", "radius of the unit's body cylinder (visual only)"),
    "head_support_radius": ("m", "radius of the head's three frictionless support spheres"),
    "head_support_half_width": ("m", "lateral offset of the two rear head supports"),
    "head_mass": ("kg", "head link mass (supports massless)"),
    "unit_mass": ("kg", "unit mass without its rollers"),
    "roller_mass": ("kg", "mass of one roller"),
    "joint_armature": ("kg m^2", "armature (reflected rotor inertia) of every roll/pitch/yaw joint"),
    "joint_damping": ("N m s/rad", "passive damping of every roll/pitch/yaw joint"),
    "roller_damping": ("N m s/rad", "bearing damping of each roller hinge (axial drag ~ d v / b^2)"),
    "pitch_range": ("rad", "pitch joint range (paper: -pi/2 .. 2pi/3)"),
    "yaw_range": ("rad", "yaw joint range (paper: +-pi/2)"),
    "layout": ("-", "'chain': eq. (1) serial roll-pitch-yaw; 'shell': ring on its own roll bearing"),
    "drive": ("-", "'coupled': motors on fixed tendons C @ (roll, pitch, yaw); 'direct': motors on joints"),
    "actuator": ("-", "'velocity' (force = kv (ctrl - v)) or 'intvelocity' (integrated setpoint, kp)"),
    "kv": ("N m s/rad", "velocity-actuator gain"),
    "kp": ("N m/rad", "intvelocity-actuator position gain"),
    "intvelocity_kv": ("N m s/rad", "intvelocity-actuator damping term"),
    "force_limit": ("N m", "force (torque) limit of every motor"),
    "ctrl_limit": ("rad/s", "|ctrl| limit of every motor (a tendon or joint rate)"),
    "timestep": ("s", "simulation timestep"),
    "integrator": ("-", "MuJoCo integrator"),
    "cone": ("-", "friction cone"),
    "impratio": ("-", "frictional-to-normal impedance ratio (10: little creep)"),
    "iterations": ("-", "Newton solver iterations"),
    "ls_iterations": ("-", "solver line-search iterations"),
    "noslip_iterations": ("-", "noslip post-solver iterations (0: off)"),
    "contact_timeconst": ("s", "contact solref time constant (>= 2 timestep)"),
    "contact_dampratio": ("-", "contact solref damping ratio"),
    "friction": ("-, m, m", "floor friction (sliding, torsional, rolling) for roller contacts"),
    "self_collision": ("-", "True: rings, links and head collide with each other and the floor"),
    "self_friction": ("-, m, m", "friction of robot-robot contacts (rubber rollers on rubber rollers)"),
    "robot": ("-", "'omni': the paper's snake; 'wheeled': passive wheels and yaw joints only (ref. [4])"),
    "wheel_half_width": ("m", "half-width of each wheel disc of the wheeled robot (its two rim-edge contacts)"),
    "terrain": ("-", "ground: flat, slope:DEG, rough:AMPLITUDE[:WAVELENGTH[:SEED]], steps:HEIGHT, pegs:SPACING"),
}


@dataclass(frozen=True, kw_only=True)
class ModelParams:
    """Frozen, validated parameters of the snake model; see :data:`FIELD_DOCS` for units and meaning."""

    # geometry
    n_units: int = 6
    half_length: float = 0.05
    roll_radius: float = 0.1
    n_rollers: int = 8
    roller_radius: float = 0.02
    roller_half_length: float | None = None
    unit_radius: float = 0.035
    head_support_radius: float = 0.01
    head_support_half_width: float = 0.04
    # masses
    head_mass: float = 0.3
    unit_mass: float = 0.3
    roller_mass: float = 0.01
    # joints
    joint_armature: float = 0.002
    joint_damping: float = 0.0
    roller_damping: float = 1e-5
    pitch_range: tuple[float, float] = (-math.pi / 2, 2 * math.pi / 3)
    yaw_range: tuple[float, float] = (-math.pi / 2, math.pi / 2)
    # structure and drive
    layout: str = "chain"
    drive: str = "coupled"
    actuator: str = "velocity"
    kv: float = 5.0
    kp: float = 50.0
    intvelocity_kv: float = 1.0
    force_limit: float = 5.0
    ctrl_limit: float = 5.0
    # simulation, solver and contact (applied in snake.model.scene, the one place)
    timestep: float = 0.002
    integrator: str = "implicitfast"
    cone: str = "elliptic"
    impratio: float = 10.0
    iterations: int = 100
    ls_iterations: int = 50
    noslip_iterations: int = 0
    contact_timeconst: float = 0.005
    contact_dampratio: float = 1.0
    friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    # self-collision (snake.model.builder: collision bits; docs/model.md: which pairs, friction, cost)
    self_collision: bool = True
    self_friction: tuple[float, float, float] = (1.0, 0.005, 0.0001)
    # which robot (snake.model.wheeled for "wheeled")
    robot: str = "omni"
    wheel_half_width: float = 0.006  # the wheeled robot's discs (snake.model.wheeled); unused by "omni"
    # terrain (snake.model.terrain: the spec string, stored canonical so config.json round-trips)
    terrain: str = "flat"

    def __post_init__(self) -> None:
        _int_at_least("n_units", self.n_units, 3)
        _int_at_least("n_rollers", self.n_rollers, 3)
        for name in ("iterations", "ls_iterations"):
            _int_at_least(name, getattr(self, name), 1)
        _int_at_least("noslip_iterations", self.noslip_iterations, 0)
        for name in (
            "half_length",
            "roll_radius",
            "head_mass",
            "unit_mass",
            "roller_mass",
            "kv",
            "kp",
            "force_limit",
            "ctrl_limit",
            "timestep",
            "contact_timeconst",
            "contact_dampratio",
            "impratio",
            "head_support_radius",
            "head_support_half_width",
            "unit_radius",
            "wheel_half_width",
        ):
            _positive(name, getattr(self, name))
        for name in ("joint_armature", "joint_damping", "roller_damping", "intvelocity_kv"):
            _non_negative(name, getattr(self, name))
        R = self.roll_radius
        b = self.roller_radius
        _in_interval("roller_radius", b, 0.0, R / 2, f"(0, roll_radius/2 = {R / 2:g}]", lo_open=True)
        if self.roller_half_length is not None:
            _in_interval(
                "roller_half_length",
                self.roller_half_length,
                b,
                R,
                f"[roller_radius = {b:g}, roll_radius = {R:g}] or None",
            )
        _in_interval(
            "unit_radius",
            self.unit_radius,
            0.0,
            R - 2 * b,
            f"(0, roll_radius - 2 roller_radius = {R - 2 * b:g})",
            lo_open=True,
            hi_open=True,
        )
        _in_interval(
            "head_support_radius",
            self.head_support_radius,
            0.0,
            R,
            f"(0, roll_radius = {R:g})",
            lo_open=True,
            hi_open=True,
        )
        for name in ("pitch_range", "yaw_range"):
            lo, hi = _pair(name, getattr(self, name), 2)
            if not (-math.pi <= lo < 0.0 < hi <= math.pi):
                _fail(name, getattr(self, name), "lo < 0 < hi within [-pi, pi]")
        for name in ("friction", "self_friction"):
            fr = _pair(name, getattr(self, name), 3)
            if not all(f >= 0.0 for f in fr) or fr[0] <= 0.0:
                _fail(name, getattr(self, name), "sliding > 0, torsional >= 0, rolling >= 0")
        if not isinstance(self.self_collision, bool):
            _fail("self_collision", self.self_collision, "True or False")
        if self.contact_timeconst < 2 * self.timestep:
            _fail(
                "contact_timeconst",
                self.contact_timeconst,
                f"[2 timestep = {2 * self.timestep:g}, inf) (MuJoCo clamps softer-than-step contacts)",
            )
        _choice("layout", self.layout, LAYOUTS)
        _choice("drive", self.drive, DRIVES)
        _choice("actuator", self.actuator, ACTUATORS)
        _choice("integrator", self.integrator, INTEGRATORS)
        _choice("cone", self.cone, CONES)
        _choice("robot", self.robot, ROBOTS)
        try:
            canonical = parse_terrain(self.terrain).spec
        except ValueError as exc:  # its message names the part, its unit and range
            raise ValueError(f"ModelParams.terrain = {self.terrain!r} is invalid: {exc}") from None
        object.__setattr__(self, "terrain", canonical)

    @property
    def n_links(self) -> int:
        """Links including the head: n + 1 (the paper's "seven links" for n = 6)."""
        return self.n_units + 1

    @property
    def geometry(self) -> str:
        """Name of the :data:`GEOMETRIES` preset whose every field these parameters match, else
        :data:`CUSTOM_GEOMETRY` (derived, so it can never disagree with the fields)."""
        for name, fields in GEOMETRIES.items():
            if all(getattr(self, f) == v for f, v in fields.items()):
                return name
        return CUSTOM_GEOMETRY

    def with_geometry(self, name: str) -> ModelParams:
        """These parameters with the fields of preset ``name`` (``"paper"`` or ``"clear"``)."""
        if name not in GEOMETRIES:
            raise ValueError(
                f"ModelParams geometry {name!r} is unknown: allowed " + ", ".join(repr(g) for g in GEOMETRIES)
            )
        return dataclasses.replace(self, **GEOMETRIES[name])

    def as_dict(self) -> dict[str, Any]:
        """Plain dict of every field (tuples kept), for saving beside outputs."""
        return dataclasses.asdict(self)


def _fail(name: str, value: Any, allowed: str) -> None:
    unit = FIELD_DOCS[name][0]
    raise ValueError(f"ModelParams.{name} = {value!r} [{unit}] is invalid: allowed {allowed}")


def _finite(name: str, value: Any) -> float:
    if isinstance(value, bool) or not isinstance(value, (int, float)):
        _fail(name, value, "a finite real number")
    if not math.isfinite(value):
        _fail(name, value, "a finite real number")
    return float(value)


def _int_at_least(name: str, value: Any, lo: int) -> None:
    if isinstance(value, bool) or not isinstance(value, int) or value < lo:
        _fail(name, value, f"an integer >= {lo}")


def _positive(name: str, value: Any) -> None:
    if _finite(name, value) <= 0.0:
        _fail(name, value, "(0, inf)")


def _non_negative(name: str, value: Any) -> None:
    if _finite(name, value) < 0.0:
        _fail(name, value, "[0, inf)")


def _in_interval(
    name: str, value: Any, lo: float, hi: float, allowed: str, lo_open: bool = False, hi_open: bool = False
) -> None:
    v = _finite(name, value)
    below = v <= lo if lo_open else v < lo
    above = v >= hi if hi_open else v > hi
    if below or above:
        _fail(name, value, allowed)


def _pair(name: str, value: Any, size: int) -> tuple[float, ...]:
    if not isinstance(value, (tuple, list)) or len(value) != size:
        _fail(name, value, f"a tuple of {size} finite numbers")
    out = []
    for v in value:
        if isinstance(v, bool) or not isinstance(v, (int, float)) or not math.isfinite(v):
            _fail(name, value, f"a tuple of {size} finite numbers")
        out.append(float(v))
    return tuple(out)


def _choice(name: str, value: Any, allowed: tuple[str, ...]) -> None:
    if value not in allowed:
        _fail(name, value, "one of " + ", ".join(repr(a) for a in allowed))
