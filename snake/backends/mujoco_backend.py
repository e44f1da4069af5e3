"""The contact-dynamics backend: the paper's controllers on the MuJoCo model through velocity actuators.

Per control step (``control_dt``, several physics steps of ``params.timestep``):

1. **Measure** the planar state by name (:class:`PlanarReadout`): head pose omega (head body origin = the head
   point of eq. (4), heading from its +y axis, unwrapped), relative angles phi between neighbouring link axes
   projected on the ground plane, and every unit's world roll gamma (the angle of its +z axis about its own
   axis from the vertical, unwrapped so it is continuous over many turns).
2. The controller maps the measured state to the command (the same code as the ideal backend; the command
   pipeline of :mod:`snake.run.pipeline`, applied identically to both backends, is part of the controller it
   is given).
3. **Actuate** (:meth:`MujocoBackend.step`): the joint servo (:mod:`snake.backends.joint_servo`, the robot's
   low-level actuation) turns the command, held over the control step, into motor ctrl.

Terrain (``params.terrain``, :mod:`snake.model.terrain`): the readout projects onto the terrain's reference
ground plane (R, o) of :func:`snake.model.terrain.ground_frame`: positions R^T (p - o), orientations R^T xmat,
velocities R^T v (:meth:`MujocoBackend._ground_arrays`, the one place), so heading, phi, roll and tilt are
measured relative to the plane and the paper's controllers run unchanged on a slope. Where the plane is the
world's z = 0 (flat, rough, steps, pegs) the MuJoCo arrays are read as they are, without a transform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field

import mujoco
import numpy as np

from controllers.base import Controller
from snake.backends.base import Backend, PlanarState, StepRecord
from snake.backends.joint_servo import JointServo, robot_joint_limit
from snake.core.angles import wrap_angle
from snake.core.kinematics import constraint_matrices
from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.model.query import actuator_ids, ground_geoms, servo_joints
from snake.model.terrain import ground_frame, parse_terrain

__all__ = [
    "MujocoSettings",
    "MujocoBackend",
    "SimulationDiverged",
    "check_rates",
]

_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: "bad qacc (simulation unstable)",
    mujoco.mjtWarning.mjWARN_CONTACTFULL: "contact buffer full",
    mujoco.mjtWarning.mjWARN_CNSTRFULL: "constraint buffer full",
    mujoco.mjtWarning.mjWARN_INERTIA: "bad inertia",
}


#: Per-step fields the MuJoCo backend adds to the log (snake.run.simulate.LOG_FIELDS has the common ones).
MUJOCO_LOG_FIELDS = {
    "unit_xy": "(T, n, 2) m unit centres",
    "lateral_velocity": "(T, n) m/s unit centre velocity along +x_local = (sin psi, -cos psi)",
    "axial_velocity": "(T, n) m/s unit centre velocity along the unit axis",
    "roll_velocity": "(T, n) m/s R times the measured roll rate about the unit axis",
    "slip": "(T, n) m/s lateral_velocity - roll_velocity (eq. (5) on the measured motion)",
    "tilt": "(T, n) rad unit axis out of the ground plane",
    "actuator_force": "(T, n_motors) N m motor forces (3n omni, n wheeled)",
    "actuator_power": "(T,) W sum over the motors of |force * velocity| (mechanical power drawn, no recovery)",
    "axial_force": "(T, n) N ground-contact force on each ring along its unit axis",
    "qpos": "(T, nq) MuJoCo qpos (for rendering)",
    "ring_contact_force": "(T, n) N normal force between the parts of links k - 1 and k (paper joint k; link 0 "
    "is the head), summed over their contacts: neighbouring rings pressing on each other",
    "other_self_contact_force": "(T,) N normal force of the robot-robot contacts between links further apart",
    "phi_desired": "(T, n) rad desired relative angles the joints are servoed to",
    "gamma_desired": "(T, n) rad desired world rolls",
}

_WARNING_INDEX = np.array([int(w) for w in _WARNINGS])
_WARNING_TEXT = list(_WARNINGS.values())


class SimulationDiverged(RuntimeError):
    """The MuJoCo simulation became invalid; the message says when, where and what."""


@dataclass(frozen=True, kw_only=True)
class MujocoSettings:
    """Settings of the MuJoCo side on top of the model parameters (the command shaping is the pipeline's,
    :class:`snake.run.pipeline.PipelineSettings`).

    position_gain: 1/s, joint-angle correction of the joint servo; settle_time: s of physics before t = 0 with
    the joints held at the initial shape; max_tilt: rad, a unit axis further out of the ground plane stops the
    run; max_joint_speed: rad/s, runaway threshold; joint_limit: the joint servo stops the desired relative
    angles at the collision-free bend of the rings (the robot's software joint limit; with self-collision only).
    """

    position_gain: float = 20.0
    settle_time: float = 0.5
    max_tilt: float = 0.5
    max_joint_speed: float = 100.0
    joint_limit: bool = True

    def __post_init__(self) -> None:
        for name in ("position_gain", "settle_time"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value >= 0):
                raise ValueError(f"{name} must be finite and >= 0, got {value!r}")
        for name in ("max_tilt", "max_joint_speed"):
            value = getattr(self, name)
            if not (math.isfinite(value) and value > 0):
                raise ValueError(f"{name} must be finite and > 0, got {value!r}")


def check_rates(control_dt: float, timestep: float) -> int:
    """Physics steps per control step; ValueError unless control_dt is a whole multiple of the timestep."""
    ratio = control_dt / timestep
    if not (
        math.isfinite(ratio) and abs(ratio - round(ratio)) <= 1e-9 * max(ratio, 1.0) and round(ratio) >= 1
    ):
        raise ValueError(
            f"control_dt = {control_dt!r} s must be a whole multiple (>= 1) of the physics timestep "
            f"{timestep!r} s"
        )
    return int(round(ratio))


@dataclass
class PlanarReadout:
    """Everything read from MjData in one control step (copies). Shapes for n units."""

    omega: np.ndarray  # (3,) [m, m, rad]
    phi: np.ndarray  # (n,) rad
    gamma: np.ndarray  # (n,) rad, world roll, unwrapped
    psi: np.ndarray  # (n,) rad absolute link angles
    tilt: np.ndarray  # (n,) rad unit axis out of the ground plane
    unit_xy: np.ndarray  # (n, 2) m unit centres
    unit_velocity: np.ndarray  # (n, 2) m/s unit centre velocities in the plane
    head_velocity: np.ndarray  # (3,) [m/s, m/s, rad/s]
    psi_rate: np.ndarray  # (n,) rad/s
    roll_rate: np.ndarray  # (n,) rad/s, angular velocity about the unit's own axis
    extra: dict[str, np.ndarray] = field(default_factory=dict)


class MujocoBackend(Backend):
    """MuJoCo backend. params: the model (its n_units, half_length, roll_radius must match the scenario's
    geometry); control_dt must be a whole multiple of params.timestep."""

    name = "mujoco"

    def __init__(
        self, *, params: ModelParams, control_dt: float, settings: MujocoSettings | None = None
    ) -> None:
        super().__init__(control_dt)
        self.substeps = check_rates(control_dt, params.timestep)
        self.params = params
        self.settings = settings or MujocoSettings()
        self.model, _ = build_model(params)
        self.data = mujoco.MjData(self.model)
        n = params.n_units
        self.n = n
        m = self.model
        # the body whose world roll is gamma: the shell (shell layout), else the link (the wheeled robot's ~0)
        roll_body = names.shell_body if params.layout == "shell" and params.robot == "omni" else names.unit_body
        self._head_body = m.body(names.HEAD_BODY).id
        self._link_bodies = np.array([m.body(names.unit_body(i)).id for i in range(n)])
        self._roll_bodies = np.array([m.body(roll_body(i)).id for i in range(n)])
        self._centre_sites = np.array([m.site(names.unit_centre_site(i)).id for i in range(n)])
        self._site_bodies = m.site_bodyid[self._centre_sites].copy()
        self._head_body_array = np.array([self._head_body])
        # the servoed joints (snake.model.query.servo_joints): (n, 3) roll, pitch, yaw; wheeled robot (n, 1) yaw
        self._joint_names = [servo_joints(params, i) for i in range(n)]
        joints = [[m.joint(j) for j in row] for row in self._joint_names]
        self._qpos_adr = np.array([[int(j.qposadr[0]) for j in row] for row in joints])
        self._dof_adr = np.array([[int(j.dofadr[0]) for j in row] for row in joints])
        self._actuators = actuator_ids(m, n, params)
        phi_limit = robot_joint_limit(params, self.settings.joint_limit)
        self.servo = JointServo(params, control_dt, self.settings.position_gain, phi_limit)
        # unit index of every ground-contact geom (rollers or wheels; -1 for other geoms), to sum forces per unit
        self._geom_unit = np.full(m.ngeom, -1)
        for i in range(n):
            for g in ground_geoms(params, i):
                self._geom_unit[m.geom(g).id] = i
        # link of every geom: 0 head, i + 1 unit i (its shell and rollers included), -1 world
        body_link = np.full(m.nbody, -1)
        link_of = {m.body(names.HEAD_BODY).id: 0} | {m.body(names.unit_body(i)).id: i + 1 for i in range(n)}
        for b in range(1, m.nbody):  # MuJoCo orders parents before children
            body_link[b] = link_of.get(b, body_link[m.body_parentid[b]])
        self._geom_link = body_link[m.geom_bodyid]
        self._force6 = np.zeros(6)
        self._vel6 = np.zeros(6)
        self._heading = 0.0
        self._rolls = np.zeros(n)
        self._readout: PlanarReadout | None = None
        self._axes = np.zeros((n, 3))
        R, origin = ground_frame(parse_terrain(params.terrain))
        # None: the ground frame is the world's, read MjData as it is (bit for bit the flat readout)
        self._ground = None if (np.array_equal(R, np.eye(3)) and not origin.any()) else (R, origin)

    # ----------------------------------------------------------------------------------------- set-up
    def reset(self, state: PlanarState) -> None:
        """Pose the snake at ``state``, then settle it on the ground for settings.settle_time with the joints
        held; time restarts at 0 afterwards."""
        m, d = self.model, self.data
        mujoco.mj_resetData(m, d)
        d.qpos[:] = qpos_for_planar_state(m, self.params, state.omega, state.phi, state.gamma)
        mujoco.mj_forward(m, d)
        self._heading = float(state.omega[2])
        self._rolls = state.gamma.astype(float).copy()
        self.servo.reset(state.phi, state.gamma)
        self._readout = self._read()
        for k in range(int(round(self.settings.settle_time / self.params.timestep))):
            d.ctrl[self._actuators] = self.servo.hold(d.qpos[self._qpos_adr])
            mujoco.mj_step(m, d)
            if k % self.substeps == 0:
                self._track_angles()
        self._check(0.0)
        d.time = 0.0
        self._readout = self._read()

    # ------------------------------------------------------------------------------------------ reading
    def _track_angles(self) -> None:
        """Advance the unwrapped heading and rolls by their wrapped change since the last call."""
        xmat = self._ground_arrays()[1]
        head = xmat[self._head_body].reshape(3, 3)
        heading = math.atan2(head[1, 1], head[0, 1])
        self._heading += float(wrap_angle(heading - self._heading))
        frames = xmat[self._roll_bodies].reshape(-1, 3, 3)
        rolls = np.arctan2(-frames[:, 2, 0], frames[:, 2, 2])  # z-components of the body x and z axes
        self._rolls = self._rolls + wrap_angle(rolls - self._rolls)

    def _ground_arrays(self) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        """(xpos (nbody, 3) m, xmat (nbody, 9), site_xpos (nsite, 3) m, cvel (nbody, 6) [rad/s, m/s],
        subtree_com (nbody, 3) m) in the terrain's ground frame (module docstring): MjData's own arrays when
        the ground frame is the world's, else transformed copies."""
        d = self.data
        if self._ground is None:
            return d.xpos, d.xmat, d.site_xpos, d.cvel, d.subtree_com
        R, o = self._ground
        xmat = np.einsum("ji,bjk->bik", R, d.xmat.reshape(-1, 3, 3)).reshape(-1, 9)  # R^T xmat
        cvel = (d.cvel.reshape(-1, 2, 3) @ R).reshape(-1, 6)  # rows v -> (R^T v)^T
        return (d.xpos - o) @ R, xmat, (d.site_xpos - o) @ R, cvel, (d.subtree_com - o) @ R

    def _read(self) -> PlanarReadout:
        self._track_angles()
        xpos, xmat, site_xpos, cvel, subtree_com = self._ground_arrays()
        head = xmat[self._head_body].reshape(3, 3)
        links = xmat[self._link_bodies].reshape(-1, 3, 3)
        axes = links[:, :, 1]  # (n, 3) link axes (+y) in world
        psi_wrapped = np.arctan2(axes[:, 1], axes[:, 0])
        prev = np.concatenate([[math.atan2(head[1, 1], head[0, 1])], psi_wrapped[:-1]])
        phi = wrap_angle(psi_wrapped - prev)
        psi = self._heading + np.cumsum(phi)
        tilt = np.arcsin(np.clip(axes[:, 2], -1.0, 1.0))
        unit_xy = site_xpos[self._centre_sites, :2].copy()
        # Velocities from cvel (spatial velocity [rot; lin] about the subtree com of each body's root), the
        # computation of mj_objectVelocity done for all objects at once.
        centres = site_xpos[self._centre_sites]
        unit_vel = self._point_velocity(self._site_bodies, centres, cvel, subtree_com)[:, :2]
        head = self._head_body_array
        head_lin = self._point_velocity(head, xpos[head], cvel, subtree_com)[0]
        head_velocity = np.array([head_lin[0], head_lin[1], cvel[self._head_body, 2]])
        psi_rate = cvel[self._link_bodies, 2].copy()
        roll_frames = xmat[self._roll_bodies].reshape(-1, 3, 3)
        roll_rate = np.einsum("ij,ij->i", cvel[self._roll_bodies, :3], roll_frames[:, :, 1])
        # world link axes for the contact forces (MjData's contact frames are in world)
        self._axes = axes if self._ground is None else axes @ self._ground[0].T
        return PlanarReadout(
            omega=np.array([xpos[self._head_body, 0], xpos[self._head_body, 1], self._heading]),
            phi=phi,
            gamma=self._rolls.copy(),
            psi=psi,
            tilt=tilt,
            unit_xy=unit_xy,
            unit_velocity=unit_vel,
            head_velocity=head_velocity,
            psi_rate=psi_rate,
            roll_rate=roll_rate,
        )

    def _point_velocity(
        self, bodies: np.ndarray, points: np.ndarray, cvel: np.ndarray, subtree_com: np.ndarray
    ) -> np.ndarray:
        """Linear velocity (k, 3) m/s of points (k, 3) fixed to bodies (k,), from cvel (nbody, 6) and
        subtree_com (nbody, 3), all in one frame (:meth:`_ground_arrays`)."""
        cvel = cvel[bodies]
        w = cvel[:, :3]
        r = points - subtree_com[self.model.body_rootid[bodies]]
        v = cvel[:, 3:].copy()  # + w x r, written out: np.cross costs ~50 us on these small arrays
        v[:, 0] += w[:, 1] * r[:, 2] - w[:, 2] * r[:, 1]
        v[:, 1] += w[:, 2] * r[:, 0] - w[:, 0] * r[:, 2]
        v[:, 2] += w[:, 0] * r[:, 1] - w[:, 1] * r[:, 0]
        return v

    def _axial_contact_force(self, axes: np.ndarray) -> np.ndarray:
        """Sum over each ring's ground contacts of the contact force on the rollers along the unit axis, (n,) N:
        the axial drag the ideal model (axial motion free) leaves out."""
        m, d = self.model, self.data
        force = np.zeros(self.n)
        if d.ncon == 0:
            return force
        geoms = d.contact.geom  # (ncon, 2)
        unit2 = self._geom_unit[geoms[:, 1]]
        unit = np.where(unit2 >= 0, unit2, self._geom_unit[geoms[:, 0]])
        roller = unit >= 0
        if self.model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC:
            # elliptic cone: efc_force holds the roller contacts' (condim 3) force in the contact frame directly
            sign = np.where(unit2 >= 0, 1.0, -1.0)[roller]
            adr = d.contact.efc_address[roller]
            local = d.efc_force[adr[:, None] + np.arange(3)]  # (k, 3): normal, tangent 1, tangent 2
            frames = d.contact.frame[roller].reshape(-1, 3, 3)  # rows: the same three directions
            world = np.einsum("kij,ki->kj", frames, local)
            np.add.at(force, unit[roller], sign * np.einsum("kj,kj->k", world, axes[unit[roller]]))
            return force
        for c in np.flatnonzero(roller):
            mujoco.mj_contactForce(m, d, int(c), self._force6)  # pyramidal cone: let MuJoCo convert
            world = d.contact.frame[c].reshape(3, 3).T @ self._force6[:3]
            force[unit[c]] += (1.0 if unit2[c] >= 0 else -1.0) * world @ axes[unit[c]]
        return force

    def _self_contact_forces(self) -> tuple[np.ndarray, float]:
        """Normal contact force [N] between neighbouring links (n,) (joint k: links k - 1 and k) and between
        links further apart (scalar), from the current contacts (mj_contactForce: either friction cone)."""
        d = self.data
        neighbours, other = np.zeros(self.n), 0.0
        if d.ncon == 0:
            return neighbours, other
        links = self._geom_link[d.contact.geom]  # (ncon, 2)
        for c in np.flatnonzero((links >= 0).all(axis=1)):
            mujoco.mj_contactForce(self.model, d, int(c), self._force6)
            a, b = sorted(int(x) for x in links[c])
            if b - a == 1:
                neighbours[a] += self._force6[0]
            else:
                other += float(self._force6[0])
        return neighbours, other

    def state(self) -> PlanarState:
        r = self._readout
        return PlanarState(r.omega.copy(), r.phi.copy(), r.gamma.copy())

    def observe(self, controller: Controller, t: float) -> StepRecord:
        """Command and per-unit contact diagnostics at the measured state (see the module docstring)."""
        r = self._readout
        u = controller(t, r.omega, r.phi, r.gamma)
        l, R = self.params.half_length, self.params.roll_radius
        A, B = controller.info.A, controller.info.B  # eq. (6) at this state, as the controller just built it
        if A is None:
            A, B = constraint_matrices(r.omega, r.phi, l)
        lateral_dir = np.stack([np.sin(r.psi), -np.cos(r.psi)], axis=-1)
        axial_dir = np.stack([np.cos(r.psi), np.sin(r.psi)], axis=-1)
        lateral = np.einsum("ij,ij->i", r.unit_velocity, lateral_dir)
        axial = np.einsum("ij,ij->i", r.unit_velocity, axial_dir)
        roll_velocity = R * r.roll_rate
        phi_rate = np.diff(np.concatenate([[r.head_velocity[2]], r.psi_rate]))
        residual = A @ r.head_velocity - B @ phi_rate - roll_velocity  # eq. (5)-(6) on the measured motion
        ring_force, other_force = self._self_contact_forces()
        extra = {
            "unit_xy": r.unit_xy,
            "lateral_velocity": lateral,
            "axial_velocity": axial,
            "roll_velocity": roll_velocity,
            "slip": lateral - roll_velocity,
            "tilt": r.tilt,
            "actuator_force": self.data.actuator_force.copy(),
            "actuator_power": np.array(float(np.abs(self.data.actuator_force * self.data.actuator_velocity).sum())),
            "axial_force": self._axial_contact_force(self._axes),
            "phi_desired": self.servo.phi_desired.copy(),
            "gamma_desired": self.servo.rho_desired.copy(),
            "qpos": self.data.qpos.copy(),
            "ring_contact_force": ring_force,
            "other_self_contact_force": np.array(other_force),
        }
        return StepRecord(
            u=u,
            omegadot=r.head_velocity.copy(),
            residual=float(np.linalg.norm(residual)),
            det_ATA=float(np.linalg.det(A.T @ A)),
            damped=controller.info.damped,
            extra=extra,
        )

    # ---------------------------------------------------------------------------------------- actuating
    def step(self, controller: Controller, t: float, u: np.ndarray) -> None:
        """Hold the command u (2n,) rad/s over [t, t + control_dt): the joint servo's motor ctrl, then the
        physics steps."""
        m, d = self.model, self.data
        d.ctrl[self._actuators] = self.servo.step(u, d.qpos[self._qpos_adr])
        # one call for the control step's physics steps (nothing reads the substeps); angles are unwrapped once
        # per control step (_read): a unit turns by <= ctrl_limit * control_dt (0.05 rad by default), far below pi
        mujoco.mj_step(m, d, nstep=self.substeps)
        self._check(t + self.control_dt)
        self._readout = self._read()

    def _check(self, t: float) -> None:
        """Stop with a clear message on NaN/Inf, a MuJoCo warning, a runaway joint or a unit off the plane."""
        d = self.data
        if not (np.all(np.isfinite(d.qpos)) and np.all(np.isfinite(d.qvel))):
            bad = np.flatnonzero(~np.isfinite(d.qpos))
            where = (
                mujoco.mj_id2name(
                    self.model,
                    mujoco.mjtObj.mjOBJ_JOINT,
                    int(np.searchsorted(self.model.jnt_qposadr, bad[0], side="right") - 1),
                )
                if bad.size
                else "qvel"
            )
            raise SimulationDiverged(f"t = {t:.3f} s: non-finite state at joint {where}")
        counts = d.warning.number[_WARNING_INDEX]
        if counts.any():
            k = int(np.argmax(counts > 0))
            raise SimulationDiverged(f"t = {t:.3f} s: MuJoCo warning: {_WARNING_TEXT[k]} (count {counts[k]})")
        speeds = np.abs(d.qvel[self._dof_adr])
        if speeds.max() > self.settings.max_joint_speed:
            i, k = np.unravel_index(int(np.argmax(speeds)), speeds.shape)
            raise SimulationDiverged(
                f"t = {t:.3f} s: runaway joint {self._joint_names[int(i)][k]} at "
                f"{speeds[i, k]:.1f} rad/s (limit {self.settings.max_joint_speed})"
            )
        axes_z = self._ground_arrays()[1][self._link_bodies, 7]  # normal component of each link's +y axis
        tilt = np.abs(np.arcsin(np.clip(axes_z, -1.0, 1.0)))
        if tilt.max() > self.settings.max_tilt:
            i = int(np.argmax(tilt))
            raise SimulationDiverged(
                f"t = {t:.3f} s: unit {i + 1} (paper numbering) left the ground plane: "
                f"tilt {math.degrees(tilt[i]):.1f} deg > {math.degrees(self.settings.max_tilt):.1f}"
            )
