"""The one MuJoCo readout of the snake: (MjModel, MjData, the terrain's ground frame) -> the paper's planar
quantities. The MuJoCo backend (:mod:`snake.backends.mujoco_backend`) and the dm_control environment
(:mod:`snake.env.physics`) both read the state through :class:`MujocoReadout`.

Everything is found from the compiled model alone, by the names of :mod:`snake.model.names`: the number of
units, the robot (a wheel body present: the passive-wheel robot of :mod:`snake.model.wheeled`), the body whose
world roll is gamma (the shell body in the shell layout, else the unit body; the wheeled robot's links do not
roll, their gamma stays ~0) and the terrain (:func:`snake.model.terrain.terrain_of_model`), whose reference
ground plane (R, o) of :func:`snake.model.terrain.ground_frame` is the frame of every quantity: positions
R^T (p - o), directions and velocities R^T v. Where the plane is the world's z = 0 (flat, rough, steps, pegs)
the MuJoCo arrays are read as they are, without a transform. The arithmetic is compiled
(:func:`snake.backends.mujoco_kernels.planar_readout`, :func:`~snake.backends.mujoco_kernels.unit_motion`).

Angles: the head heading and the world rolls are continuous quantities the caller may unwrap: :meth:`read`
advances the previous (heading, rolls) by their wrapped change (the backend keeps them unwrapped over many
turns); from (0, 0) they come out wrapped to [-pi, pi) (the environment's convention). phi is always wrapped.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import mujoco
import numpy as np

from snake.backends import mujoco_kernels as kernels
from snake.model import names
from snake.model.terrain import Terrain, ground_frame, terrain_of_model

__all__ = ["PlanarReadout", "MujocoReadout"]

_BODY = mujoco.mjtObj.mjOBJ_BODY


@dataclass
class PlanarReadout:
    """Everything read from MjData at one state, in the ground frame (copies). Shapes for n units."""

    omega: np.ndarray  # (3,) [m, m, rad] head point and heading (unwrapped from the previous heading)
    phi: np.ndarray  # (n,) rad relative angles, wrapped to [-pi, pi)
    gamma: np.ndarray  # (n,) rad world rolls (unwrapped from the previous rolls)
    psi: np.ndarray  # (n,) rad absolute link angles, theta_h + cumsum(phi)
    tilt: np.ndarray  # (n,) rad unit axis out of the ground plane
    unit_xy: np.ndarray  # (n, 2) m unit centres
    unit_velocity: np.ndarray  # (n, 2) m/s unit centre velocities in the plane
    head_velocity: np.ndarray  # (3,) [m/s, m/s, rad/s]
    psi_rate: np.ndarray  # (n,) rad/s
    roll_rate: np.ndarray  # (n,) rad/s, angular velocity about the unit's own axis
    link_axes: np.ndarray  # (n, 3) unit axes (+y of each unit body), world frame
    extra: dict[str, np.ndarray] = field(default_factory=dict)


class MujocoReadout:
    """The planar readout of one compiled snake model (module docstring). model: a ``mujoco.MjModel`` built
    by :func:`snake.model.builder.build_model` (either robot, any terrain)."""

    def __init__(self, model: mujoco.MjModel) -> None:
        n = 0
        while mujoco.mj_name2id(model, _BODY, names.unit_body(n)) >= 0:
            n += 1
        if n == 0:
            raise ValueError(f"the model has no body named {names.unit_body(0)!r}: not a snake of the builder")
        #: n: rolling units (bodies snake.model.names.unit_body(0 .. n-1))
        self.n_units = n
        #: "wheeled" (wheel bodies present, snake.model.wheeled) or "omni"
        self.robot = "wheeled" if mujoco.mj_name2id(model, _BODY, names.wheel_body(0, 0)) >= 0 else "omni"
        #: "shell" (a shell body present) or "chain"
        self.layout = "shell" if mujoco.mj_name2id(model, _BODY, names.shell_body(0)) >= 0 else "chain"
        roll_body = names.shell_body if self.layout == "shell" else names.unit_body
        self.head_body = model.body(names.HEAD_BODY).id
        self.link_bodies = np.array([model.body(names.unit_body(i)).id for i in range(n)])
        self.roll_bodies = np.array([model.body(roll_body(i)).id for i in range(n)])
        self.centre_sites = np.array([model.site(names.unit_centre_site(i)).id for i in range(n)])
        self.site_bodies = model.site_bodyid[self.centre_sites].copy()
        self.body_rootid = model.body_rootid.copy()
        #: the terrain the model was built on, and its reference ground plane (R (3, 3), origin (3,) m)
        self.terrain: Terrain = terrain_of_model(model)
        self.ground_R, self.ground_o = ground_frame(self.terrain)
        #: the ground frame is the world's: MjData is read as it is (bit for bit the flat readout)
        self.flat = bool(np.array_equal(self.ground_R, np.eye(3)) and not self.ground_o.any())
        self._data: mujoco.MjData | None = None  # the MjData whose array views _views holds (read)
        self._views: tuple = ()

    def track(self, data: mujoco.MjData, heading: float, rolls: np.ndarray) -> tuple[float, np.ndarray]:
        """Advance the unwrapped heading [rad] and world rolls (n,) rad by their wrapped change since they were
        measured (snake.backends.mujoco_kernels.track_angles). Returns (heading, rolls (n,) new array)."""
        return kernels.track_angles(data.xmat, self.head_body, self.roll_bodies, self.ground_R, self.flat,
                                    heading, rolls)

    def read(self, data: mujoco.MjData, heading: float = 0.0, rolls: np.ndarray | None = None) -> PlanarReadout:
        """The planar state and its rates in the ground frame (snake.backends.mujoco_kernels.planar_readout),
        the heading and rolls unwrapped from ``heading`` [rad] and ``rolls`` (n,) rad (default 0: wrapped to
        [-pi, pi)). Needs positions and velocities up to date (mj_forward or a step)."""
        n = self.n_units
        rolls = np.zeros(n) if rolls is None else rolls
        if self._data is not data:  # MjData's arrays: views of its buffers, which never move (one lookup each)
            self._data = data
            self._views = (data.xmat, data.xpos, data.cvel, data.subtree_com, data.site_xpos)
        omega, phi, gamma, psi, tilt = np.empty(3), np.empty(n), np.empty(n), np.empty(n), np.empty(n)
        unit_xy, unit_velocity, head_velocity = np.empty((n, 2)), np.empty((n, 2)), np.empty(3)
        psi_rate, roll_rate, axes = np.empty(n), np.empty(n), np.empty((n, 3))
        kernels.planar_readout_into(
            *self._views, self.body_rootid, self.head_body, self.link_bodies, self.roll_bodies, self.centre_sites,
            self.site_bodies, self.ground_R, self.ground_o, self.flat, float(heading), rolls, omega, phi, gamma,
            psi, tilt, unit_xy, unit_velocity, head_velocity, psi_rate, roll_rate, axes)
        return PlanarReadout(omega=omega, phi=phi, gamma=gamma, psi=psi, tilt=tilt, unit_xy=unit_xy,
                             unit_velocity=unit_velocity, head_velocity=head_velocity, psi_rate=psi_rate,
                             roll_rate=roll_rate, link_axes=axes)

    @staticmethod
    def unit_motion(readout: PlanarReadout, roll_radius: float) -> np.ndarray:
        """Eq. (5) on the measured motion (snake.backends.mujoco_kernels.unit_motion): (4, n) m/s, rows lateral
        velocity along (sin psi, -cos psi), axial velocity, R times the roll rate, slip. roll_radius: R m."""
        return kernels.unit_motion(readout.psi, readout.unit_velocity, readout.roll_rate, roll_radius)

    def to_ground(self, vector: np.ndarray) -> np.ndarray:
        """A world vector (3,) (a velocity or a direction) in ground-frame components R^T v: (3,), a new array."""
        v = np.array(vector, dtype=float)
        return v if self.flat else self.ground_R.T @ v
