"""The snake's ``dm_control`` Physics: named planar quantities in stated frames, read by element name.

Frames and conventions (those of snake.model.builder and the MuJoCo backend's readout):

* **world**: x, y in the ground plane, z up. Angles in the plane are measured from world +x, counter-clockwise,
  wrapped to [-pi, pi).
* **head pose** omega = (x_h, y_h, theta_h): the head body's origin (the head point of eq. (4)) and the world
  angle of the head link's axis (its local +y).
* **link heading** psi_i: world angle of unit i's axis (its local +y, pointing away from the head) projected on
  the ground plane; **relative angle** phi_i = psi_i - psi_{i-1} (psi_{-1} = theta_h), wrapped.
* **world roll** gamma_i: the angle of unit i's +z axis about its own axis from the vertical (the ring carrier:
  the unit body in the chain layout, the shell body in the shell layout), wrapped. The kinematic model's
  gamma is unwrapped; a policy that needs whole turns counts them itself.
* **unit frame** (planar): axial = along psi_i, (cos psi_i, sin psi_i); lateral = the unit's local +x projected,
  (sin psi_i, -cos psi_i), the direction eq. (5) rolls it (lateral speed = R gammadot).

Every accessor returns a new array (never a view into ``MjData``) and reads by the names of
:mod:`snake.model.names`: ids looked up from those names once per model (dm_control's ``physics.named`` string
keys give the same values, tests/test_env.py checks it, at ~70 us per read).
"""

from __future__ import annotations

import math

import mujoco
import numpy as np
from dm_control import mujoco as dm_mujoco
from dm_control.mujoco import wrapper

from snake.core.angles import wrap_angle
from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams

__all__ = ["SnakePhysics"]

_SITE = mujoco.mjtObj.mjOBJ_SITE
_BODY = mujoco.mjtObj.mjOBJ_BODY


class SnakePhysics(dm_mujoco.Physics):
    """Physics of the omnisnake model with the planar quantities of the paper (shapes for n units).

    Build it with :meth:`from_params` (the project's MjSpec builder, robot in its scene); the number of units,
    the roll radius and the layout are read back from the model by name, so a copy or an unpickled instance
    has them too.
    """

    @classmethod
    def from_params(cls, params: ModelParams) -> SnakePhysics:
        """The model of ``params`` compiled by snake.model.builder.build_model (robot in its scene).

        The accessors read the world frame, so a terrain whose reference ground plane is tilted (slope) is
        refused; on the others (flat, rough, steps, pegs) the plane is the world's z = 0."""
        if params.terrain.startswith("slope"):
            raise ValueError(
                f"the dm_control environment reads the planar state in the world frame; terrain "
                f"{params.terrain!r} has a tilted ground plane: use the MuJoCo backend (python -m snake run)"
            )
        model, _ = build_model(params)
        return cls.from_model(wrapper.MjModel(model))

    def _reload_from_data(self, data: wrapper.MjData) -> None:
        super()._reload_from_data(data)
        # Every element is looked up by its snake.model.names name once per model; the accessors index MjData
        # with those ids (dm_control's string keys cost ~70 us per read, a fifth of an environment step).
        m = self.model.ptr
        n = 0
        while mujoco.mj_name2id(m, _BODY, names.unit_body(n)) >= 0:
            n += 1
        self._n = n
        shell = mujoco.mj_name2id(m, _BODY, names.shell_body(0)) >= 0
        roll_body = names.shell_body if shell else names.unit_body
        self._layout = "shell" if shell else "chain"
        self._head_id = m.body(names.HEAD_BODY).id
        self._unit_ids = np.array([m.body(names.unit_body(i)).id for i in range(n)], dtype=int)
        self._roll_ids = np.array([m.body(roll_body(i)).id for i in range(n)], dtype=int)
        self._centre_ids = np.array([m.site(names.unit_centre_site(i)).id for i in range(n)], dtype=int)
        joints = [m.joint(j) for i in range(n) for j in names.unit_joints(i)]
        self._qpos_adr = np.array([int(j.qposadr[0]) for j in joints], dtype=int)
        self._dof_adr = np.array([int(j.dofadr[0]) for j in joints], dtype=int)
        self._actuators = [names.actuator(i, k) for i in range(n) for k in range(3)]
        self._actuator_ids = np.array([m.actuator(a).id for a in self._actuators], dtype=int)
        self._roll_radius = float(m.body(names.HEAD_BODY).pos[2])
        self._vel6 = np.zeros(6)

    # ------------------------------------------------------------------------------------------- model
    @property
    def n_units(self) -> int:
        """n: rolling units (bodies named snake.model.names.unit_body(0 .. n-1))."""
        return self._n

    @property
    def layout(self) -> str:
        """'chain' or 'shell' (a shell body present)."""
        return self._layout

    @property
    def roll_radius(self) -> float:
        """R [m]: the head body's rest height (the builder puts the head point at axis height R)."""
        return self._roll_radius

    @property
    def actuator_names(self) -> list[str]:
        """The 3n motors, unit-major (unit i's motors 0, 1, 2): the order of the raw action."""
        return list(self._actuators)

    def set_motor_ctrl(self, ctrl: np.ndarray) -> None:
        """Write motor ctrl (n, 3) rad/s, column k = motor k of the unit (snake.model.names.actuator), by name."""
        self.data.ctrl[self._actuator_ids] = np.asarray(ctrl, dtype=float).reshape(-1)

    # ----------------------------------------------------------------------------------------- readout
    def head_pose(self) -> np.ndarray:
        """omega = (x_h, y_h, theta_h): (3,) [m, m, rad], world; theta_h wrapped to [-pi, pi)."""
        xpos = self.data.xpos[self._head_id]
        axis = self.data.xmat[self._head_id].reshape(3, 3)[:, 1]
        return np.array([xpos[0], xpos[1], wrap_angle(math.atan2(axis[1], axis[0]))])

    def head_velocity(self) -> np.ndarray:
        """omegadot = (xdot_h, ydot_h, thetadot_h): (3,) [m/s, m/s, rad/s], world, of the head point."""
        mujoco.mj_objectVelocity(self.model.ptr, self.data.ptr, _BODY, self._head_id, self._vel6, 0)
        return np.array([self._vel6[3], self._vel6[4], self._vel6[2]])

    def _unit_axes(self) -> np.ndarray:
        """(n, 3) world direction of every unit's local +y axis."""
        return self.data.xmat[self._unit_ids].reshape(-1, 3, 3)[:, :, 1]

    def link_headings(self) -> np.ndarray:
        """psi: (n,) rad, world angle of each unit axis projected on the ground, wrapped."""
        axes = self._unit_axes()
        return np.arctan2(axes[:, 1], axes[:, 0])

    def relative_angles(self) -> np.ndarray:
        """phi: (n,) rad, phi_i = psi_i - psi_{i-1} with psi_{-1} = theta_h, wrapped (eq. (4)'s joint angles)."""
        psi = self.link_headings()
        prev = np.concatenate([[self.head_pose()[2]], psi[:-1]])
        return wrap_angle(psi - prev)

    def world_rolls(self) -> np.ndarray:
        """gamma: (n,) rad, each ring carrier's roll about its own axis from upright, wrapped."""
        frames = self.data.xmat[self._roll_ids].reshape(-1, 3, 3)
        return np.arctan2(-frames[:, 2, 0], frames[:, 2, 2])  # z-components of the body x and z axes

    def tilt(self) -> np.ndarray:
        """(n,) rad, each unit axis out of the ground plane (positive: pointing up)."""
        return np.arcsin(np.clip(self._unit_axes()[:, 2], -1.0, 1.0))

    def unit_positions(self) -> np.ndarray:
        """(n, 2) m, world x, y of every unit centre (site snake.model.names.unit_centre_site)."""
        return self.data.site_xpos[self._centre_ids, :2]  # fancy indexing: a copy

    def unit_velocities(self) -> np.ndarray:
        """(n, 2) m/s, every unit centre's velocity in its planar unit frame: columns (axial, lateral)."""
        m, d = self.model.ptr, self.data.ptr
        world = np.empty((self._n, 2))
        for i, site in enumerate(self._centre_ids):
            mujoco.mj_objectVelocity(m, d, _SITE, site, self._vel6, 0)
            world[i] = self._vel6[3:5]
        psi = self.link_headings()
        c, s = np.cos(psi), np.sin(psi)
        return np.stack([world[:, 0] * c + world[:, 1] * s, world[:, 0] * s - world[:, 1] * c], axis=-1)

    def roll_rates(self) -> np.ndarray:
        """(n,) rad/s, each ring carrier's angular velocity about its own axis (world frame, projected)."""
        m, d = self.model.ptr, self.data.ptr
        axes = self.data.xmat[self._roll_ids].reshape(-1, 3, 3)[:, :, 1]
        rates = np.empty(self._n)
        for i, body in enumerate(self._roll_ids):
            mujoco.mj_objectVelocity(m, d, _BODY, body, self._vel6, 0)
            rates[i] = self._vel6[:3] @ axes[i]
        return rates

    def lateral_slip(self) -> np.ndarray:
        """(n,) m/s, lateral velocity of each unit centre minus R times its roll rate: eq. (5) violated by this
        much (0 = the ring rolls without slip)."""
        return self.unit_velocities()[:, 1] - self.roll_radius * self.roll_rates()

    def joint_angles(self) -> np.ndarray:
        """(n, 3) rad, (roll, pitch, yaw) joint angles of every unit (roll unwrapped, as MuJoCo integrates it)."""
        return self.data.qpos[self._qpos_adr].reshape(self._n, 3)

    def joint_velocities(self) -> np.ndarray:
        """(n, 3) rad/s, (roll, pitch, yaw) joint rates of every unit."""
        return self.data.qvel[self._dof_adr].reshape(self._n, 3)

    def centre_of_mass_velocity(self) -> np.ndarray:
        """(2,) m/s, world x, y velocity of the whole snake's centre of mass (the head's subtree holds every body
        of the robot)."""
        mujoco.mj_subtreeVel(self.model.ptr, self.data.ptr)  # computed on demand only
        return self.data.subtree_linvel[self._head_id, :2].copy()
