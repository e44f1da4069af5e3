"""Put the MuJoCo snake at a planar state of the kinematic model (eq. (1)-(4)), and read it back.

Chain layout: the roll joints follow from the world rolls by the chained decoupling of
:mod:`snake.core.kinematics` (g_i = rho_{i-1} + gamma_joint_i, rho_{-1} = 0 for the head), and pitch/yaw from
eq. (2)-(3) for the total roll g_i: (alpha_i, beta_i) = decouple(g_i, phi_i). Shell layout: the spine is
upright, so pitch = 0, yaw = phi_i and the shell's roll joint is the world roll rho_i itself. The wheeled robot
(``ModelParams.robot = "wheeled"``) has yaw joints only: yaw = phi_i, and its units cannot roll (rho is ignored).

Terrain (``params.terrain``, :mod:`snake.model.terrain`): the planar state lives in the terrain's reference
ground plane (:func:`snake.model.terrain.ground_frame`, (R, o)): the head is placed at o + R (x, y, R_roll + lift)
with orientation R Rz(theta - pi/2), i.e. on a slope the whole snake lies rotated onto the plane. On rough
ground, steps and posts, lift = the highest terrain surface under the snake's footprint
(:func:`snake.model.terrain.max_height_in` over every robot geom's bounding sphere) + :data:`LIFT_CLEARANCE`, so
no roller starts inside the terrain (the backend's settle time lets it drop). ``flat`` runs the same code as
before terrain existed, bit for bit.
"""

from __future__ import annotations

import math

import mujoco
import numpy as np

from snake.core import kinematics
from snake.model import names
from snake.model.params import ModelParams
from snake.model.terrain import Terrain, ground_frame, max_height_in, parse_terrain

__all__ = [
    "joint_angles_for_planar_state",
    "qpos_for_planar_state",
    "unit_centres",
    "head_state",
    "LIFT_CLEARANCE",
]

#: Gap [m] between the highest terrain under the snake and the ring's mean contact circle at the start: far
#: below R (the drop takes sqrt(2 * 2e-3 / g) = 20 ms of the settle time), above the contact's penetration.
LIFT_CLEARANCE = 0.002


def joint_angles_for_planar_state(phi: np.ndarray, rho: np.ndarray, layout: str) -> np.ndarray:
    """Eq. (1)-(3): joint angles (n, 3) rad, columns (roll, pitch, yaw), that realise the relative angles
    phi (n,) rad and world rolls rho (n,) rad (module docstring: chained decoupling for the chain layout;
    pitch 0, yaw phi, roll rho for the shell layout)."""
    return kinematics.joint_angles_kernel(np.ascontiguousarray(phi, dtype=np.float64),
                                          np.ascontiguousarray(rho, dtype=np.float64), layout == "shell")


def qpos_for_planar_state(
    model: mujoco.MjModel, params: ModelParams, omega: np.ndarray, phi: np.ndarray, rho: np.ndarray
) -> np.ndarray:
    """qpos (nq,) that puts the snake at the planar state (omega, phi, rho), every unit axis at height R.

    omega: (3,) [m, m, rad] head point and heading; phi: (n,) rad relative joint angles (|phi| < pi/2);
    rho: (n,) rad world roll of each unit, all in the terrain's ground frame (module docstring). Roller hinges
    0; every other qpos entry from ``model.qpos0``. Returns a new array.
    """
    omega = np.asarray(omega, dtype=float).reshape(3)
    phi = np.asarray(phi, dtype=float).reshape(-1)
    rho = np.asarray(rho, dtype=float).reshape(-1)
    n = params.n_units
    if phi.shape != (n,) or rho.shape != (n,):
        raise ValueError(f"phi and rho must have shape ({n},), got {phi.shape} and {rho.shape}")
    qpos = model.qpos0.copy()
    adr = int(model.joint(names.HEAD_JOINT).qposadr[0])
    half = 0.5 * (omega[2] - math.pi / 2)  # head orientation Rz(theta_h - pi/2)
    qpos[adr : adr + 7] = [omega[0], omega[1], params.roll_radius, math.cos(half), 0.0, 0.0, math.sin(half)]
    if params.robot == "wheeled":
        _set_wheeled_joints(model, params, qpos, phi)
    else:
        angles = joint_angles_for_planar_state(phi, rho, params.layout)
        for i in range(n):
            for joint, value in zip(names.unit_joints(i), angles[i], strict=True):
                qpos[int(model.joint(joint).qposadr[0])] = value
            for j in range(params.n_rollers):
                qpos[int(model.joint(names.roller_joint(i, j)).qposadr[0])] = 0.0
    terrain = parse_terrain(params.terrain)
    if not terrain.is_flat:
        _place_on_terrain(model, terrain, qpos[adr : adr + 7], qpos)
    return qpos


def _set_wheeled_joints(model: mujoco.MjModel, params: ModelParams, qpos: np.ndarray, phi: np.ndarray) -> None:
    """Wheeled robot: yaw joint i = phi_i, wheel axles 0 (in place)."""
    for i in range(params.n_units):
        qpos[int(model.joint(names.yaw_joint(i)).qposadr[0])] = phi[i]
        for s in names.WHEEL_SIDES:
            qpos[int(model.joint(names.wheel_joint(i, s)).qposadr[0])] = 0.0


def _place_on_terrain(model: mujoco.MjModel, terrain: Terrain, head: np.ndarray, qpos: np.ndarray) -> None:
    """Move the head's free joint ``head`` (7,) (a view into ``qpos``) from ground to world coordinates, lifted
    off the terrain (module docstring)."""
    R, origin = ground_frame(terrain)
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_kinematics(model, data)
    robot = model.geom_bodyid != 0
    points, radius = data.geom_xpos[robot], model.geom_rbound[robot]  # ground frame = world here (not moved yet)
    lo = (points[:, :2] - radius[:, None]).min(axis=0)
    hi = (points[:, :2] + radius[:, None]).max(axis=0)
    top = max_height_in(terrain, lo, hi)
    lift = top + LIFT_CLEARANCE if top > 0.0 else 0.0
    local = head[:3] + [0.0, 0.0, lift]
    quat = np.zeros(4)
    mujoco.mju_mat2Quat(quat, R.ravel())
    turned = np.zeros(4)
    mujoco.mju_mulQuat(turned, quat, head[3:7].copy())
    head[:3] = origin + R @ local
    head[3:7] = turned


def unit_centres(model: mujoco.MjModel, data: mujoco.MjData, params: ModelParams) -> np.ndarray:
    """World positions of the unit centre sites, (n, 3) m (a copy; needs kinematics computed in ``data``)."""
    return np.array([data.site(names.unit_centre_site(i)).xpos for i in range(params.n_units)])


def head_state(model: mujoco.MjModel, data: mujoco.MjData) -> np.ndarray:
    """omega = [x_h, y_h, theta_h] (3,) [m, m, rad] of the head body (heading from its local +y axis)."""
    head = data.body(names.HEAD_BODY)
    y_axis = head.xmat.reshape(3, 3)[:, 1]
    return np.array([head.xpos[0], head.xpos[1], math.atan2(y_axis[1], y_axis[0])])
