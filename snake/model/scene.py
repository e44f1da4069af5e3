"""The scene around the robot (menagerie style): floor, lights, cameras and, in ONE place, the solver and
contact settings.

Solver and contact settings (every value a field of :class:`~snake.model.params.ModelParams`):

* option: timestep 2 ms, integrator implicitfast (Euler went unstable with the velocity servos), solver
  Newton, cone elliptic, impratio 10 (cuts soft-contact creep ~10x at ~no cost), iterations 100,
  ls_iterations 50, noslip off.
* roller-floor contacts: condim 3 (condim 4/6 adds torsional friction on tilted hand-off rollers: axial
  drag x50), friction (1, 0.005, 0.0001), solref (0.005, 1) (time constant >= 2 timestep; 0.02 lets the
  chain layout drift in yaw), default solimp. These live on the floor geom, which has priority 1 > the
  rollers' 0, so every roller contact takes the floor's parameters.
* head-support contacts: condim 1 (frictionless: ideal omni casters) with priority 2 > the floor's, set on
  the supports by the robot builder because they are part of the mechanism; their solref comes from
  :func:`contact_solref`, the same as the floor's.

Terrain (``params.terrain``, :mod:`snake.model.terrain`): the floor plane is always added; ``flat`` (default)
leaves it as it is, the other kinds tilt it (slope), lower it under a height field (rough) or add boxes (steps)
and posts (pegs) on it, all with the floor's contact parameters.

Cameras: ``side`` (``names.SIDE_CAMERA``, the videos' default), ``track`` (``names.TRACK_CAMERA``) and ``top``
(``names.TOP_CAMERA``) are world-body cameras in
``trackcom`` mode: they keep their offset from the centre of mass of the world body's subtree, i.e. of the
whole snake, so they follow it wherever it goes. ``side`` looks down at 55 deg from the robot's right (its
zig-zag reads best), ``track`` obliquely from the front-right from about 1.2 m, ``top`` straight down, and
``low`` (``names.LOW_CAMERA``) from the right at 12 deg, where a lifted unit's gap to the floor shows (the
default video camera of a lifting law: snake.scenarios.catalog.default_camera).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from snake.model import names
from snake.model.params import ModelParams
from snake.model.terrain import add_terrain, parse_terrain

__all__ = ["add_scene", "apply_options", "contact_solref", "build_scene_only_spec", "FLOOR_PRIORITY"]

#: Priority of the floor geom: above the rollers (0), below the frictionless head supports (2).
FLOOR_PRIORITY = 1

_INTEGRATORS = {
    "implicitfast": mujoco.mjtIntegrator.mjINT_IMPLICITFAST,
    "implicit": mujoco.mjtIntegrator.mjINT_IMPLICIT,
    "RK4": mujoco.mjtIntegrator.mjINT_RK4,
}
_CONES = {"elliptic": mujoco.mjtCone.mjCONE_ELLIPTIC, "pyramidal": mujoco.mjtCone.mjCONE_PYRAMIDAL}


def contact_solref(params: ModelParams) -> list[float]:
    """Contact solref (time constant [s], damping ratio [-]) shared by all ground contacts."""
    return [params.contact_timeconst, params.contact_dampratio]


def apply_options(spec: mujoco.MjSpec, params: ModelParams) -> None:
    """Write the solver options of ``params`` into ``spec.option`` (see the module docstring)."""
    opt = spec.option
    opt.timestep = params.timestep
    opt.integrator = _INTEGRATORS[params.integrator]
    opt.solver = mujoco.mjtSolver.mjSOL_NEWTON
    opt.cone = _CONES[params.cone]
    opt.impratio = params.impratio
    opt.iterations = params.iterations
    opt.ls_iterations = params.ls_iterations
    opt.noslip_iterations = params.noslip_iterations


def add_scene(spec: mujoco.MjSpec, params: ModelParams) -> mujoco.MjSpec:
    """Add options, visual settings, floor, the terrain of ``params.terrain`` (:func:`snake.model.terrain.
    add_terrain`: nothing for flat), lights and cameras to ``spec`` (in place; also returned)."""
    apply_options(spec, params)
    vis = spec.visual
    vis.global_.offwidth = 1280
    vis.global_.offheight = 720
    vis.global_.azimuth = 135.0
    vis.global_.elevation = -30.0
    vis.headlight.ambient = [0.3, 0.3, 0.3]
    vis.headlight.diffuse = [0.5, 0.5, 0.5]
    vis.headlight.specular = [0.0, 0.0, 0.0]
    vis.rgba.haze = [0.15, 0.25, 0.35, 1.0]
    spec.add_texture(
        name="skybox",
        type=mujoco.mjtTexture.mjTEXTURE_SKYBOX,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_GRADIENT,
        rgb1=[0.3, 0.5, 0.7],
        rgb2=[0.0, 0.0, 0.0],
        width=512,
        height=3072,
    )
    spec.add_texture(
        name="groundplane",
        type=mujoco.mjtTexture.mjTEXTURE_2D,
        builtin=mujoco.mjtBuiltin.mjBUILTIN_CHECKER,
        mark=mujoco.mjtMark.mjMARK_EDGE,
        rgb1=[0.2, 0.3, 0.4],
        rgb2=[0.1, 0.2, 0.3],
        markrgb=[0.8, 0.8, 0.8],
        width=300,
        height=300,
    )
    mat = spec.add_material(name="groundplane", texrepeat=[5.0, 5.0], texuniform=True, reflectance=0.2)
    mat.textures[mujoco.mjtTextureRole.mjTEXROLE_RGB] = "groundplane"

    world = spec.worldbody
    world.add_light(
        name=names.TOP_LIGHT,
        pos=[0.0, 0.0, 3.0],
        dir=[0.0, 0.0, -1.0],
        type=mujoco.mjtLightType.mjLIGHT_DIRECTIONAL,
        diffuse=[0.6, 0.6, 0.6],
    )
    world.add_light(
        name=names.FILL_LIGHT,
        pos=[1.0, -1.0, 2.0],
        dir=[-0.4, 0.4, -0.8],
        diffuse=[0.3, 0.3, 0.3],
        castshadow=False,
    )
    world.add_geom(
        name=names.FLOOR_GEOM,
        type=mujoco.mjtGeom.mjGEOM_PLANE,
        size=[0.0, 0.0, 0.05],
        material="groundplane",
        contype=1,
        conaffinity=1,
        condim=3,
        priority=FLOOR_PRIORITY,
        friction=list(params.friction),
        solref=contact_solref(params),
    )
    add_terrain(spec, parse_terrain(params.terrain))

    com = _straight_com(params)
    span = 2.0 * params.half_length * params.n_links
    dist = max(1.2, 1.2 * span)
    az, el = math.radians(-45.0), math.radians(-32.0)  # look direction: from the front-right, downward
    look = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    right = np.cross(look, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    up = np.cross(right, look)
    world.add_camera(
        name=names.TRACK_CAMERA,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
        pos=_rounded(com - dist * look),
        xyaxes=_rounded(np.concatenate([right, up])),
    )
    # side: from the robot's right (the paper's runs go along +x), steep enough that the units do not hide each
    # other and the zig-zag of the shape reads at a glance
    _add_right_camera(world, names.SIDE_CAMERA, com, 1.1 * dist, elevation_deg=55.0)
    # low: from the robot's right, 12 deg above the ground, so a unit lifted by a few millimetres shows a gap
    _add_right_camera(world, names.LOW_CAMERA, com, 0.9 * dist, elevation_deg=12.0)
    world.add_camera(
        name=names.TOP_CAMERA,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
        pos=_rounded(com + [0.0, 0.0, max(1.5, 1.6 * span)]),
        xyaxes=[1.0, 0.0, 0.0, 0.0, 1.0, 0.0],
    )
    return spec


def _add_right_camera(world, name: str, com: np.ndarray, distance: float, *, elevation_deg: float) -> None:
    """A ``trackcom`` camera looking at com (3,) m from the robot's right (+y towards -y) and elevation_deg above
    the ground, from ``distance`` m, its image rows horizontal."""
    az, el = math.radians(90.0), math.radians(-elevation_deg)
    look = np.array([math.cos(el) * math.cos(az), math.cos(el) * math.sin(az), math.sin(el)])
    right = np.cross(look, [0.0, 0.0, 1.0])
    right /= np.linalg.norm(right)
    world.add_camera(
        name=name,
        mode=mujoco.mjtCamLight.mjCAMLIGHT_TRACKCOM,
        pos=_rounded(com - distance * look),
        xyaxes=_rounded(np.concatenate([right, np.cross(right, look)])),
    )


def build_scene_only_spec(params: ModelParams) -> mujoco.MjSpec:
    """The scene without the robot (what ``models/sceneN.xml`` adds around its ``<include>`` of the robot)."""
    spec = mujoco.MjSpec()
    spec.modelname = f"{names.SCENE_MODEL}{params.n_links}"
    spec.compiler.degree = False
    return add_scene(spec, params)


def _straight_com(params: ModelParams) -> np.ndarray:
    """Centre of mass [m] of the default pose (straight along +y from the origin, axis height R)."""
    hl = params.half_length
    n_ring = params.n_rollers * params.roller_mass
    m_unit = params.unit_mass + n_ring
    y = params.head_mass * hl + sum(m_unit * (2 * hl * (i + 1) + hl) for i in range(params.n_units))
    y /= params.head_mass + params.n_units * m_unit
    return np.array([0.0, y, params.roll_radius])


def _rounded(v: np.ndarray) -> list[float]:
    return [round(float(x), 6) for x in v]
