"""The contact-dynamics backend: the paper's controllers on the MuJoCo model through velocity actuators.

Per control step (``control_dt``, several physics steps of ``params.timestep``):

1. **Measure** the planar state by name (:class:`~snake.backends.mujoco_readout.MujocoReadout`, the readout
   the dm_control environment shares, giving a :class:`PlanarReadout`): head pose omega (head body origin = the head
   point of eq. (4), heading from its +y axis, unwrapped), relative angles phi between neighbouring link axes
   projected on the ground plane, and every unit's world roll gamma (the angle of its +z axis about its own
   axis from the vertical, unwrapped so it is continuous over many turns).
2. The controller maps the measured state to the command (the same code as the ideal backend; the command
   pipeline of :mod:`snake.run.pipeline`, applied identically to both backends, is part of the controller it
   is given).
3. **Actuate** (:meth:`MujocoBackend.step`): the joint servo (:mod:`snake.backends.joint_servo`, the robot's
   low-level actuation) turns the command, held over the control step, into motor ctrl.

Terrain (``params.terrain``, :mod:`snake.model.terrain`): the readout projects onto the terrain's reference
ground plane (R, o) of :func:`snake.model.terrain.ground_frame`, read back from the compiled model: positions
R^T (p - o), orientations R^T xmat, velocities R^T v (snake.backends.mujoco_kernels, the one place), so heading,
phi, roll and tilt are measured relative to the plane and the paper's controllers run unchanged on a slope.
Where the plane is the world's z = 0 (flat, rough, steps, pegs) the MuJoCo arrays are read as they are, without a
transform.
"""

from __future__ import annotations

import math
from dataclasses import dataclass

import mujoco
import numpy as np

from controllers.base import Controller
from snake.backends import mujoco_kernels as kernels
from snake.io.log_schema import MUJOCO_FIELDS
from snake.backends.base import Backend, PlanarState, StepRecord
from snake.backends.joint_servo import JointServo, robot_joint_limit
from snake.backends.mujoco_readout import MujocoReadout, PlanarReadout
from snake.core.kinematics import constraint_matrices
from snake.model import names
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.model.query import actuator_ids, ground_geoms, servo_joints

__all__ = [
    "MujocoSettings",
    "MujocoBackend",
    "PlanarReadout",
    "SimulationDiverged",
    "UnitTipped",
    "check_rates",
]

_WARNINGS = {
    mujoco.mjtWarning.mjWARN_BADQACC: "bad qacc (simulation unstable)",
    mujoco.mjtWarning.mjWARN_CONTACTFULL: "contact buffer full",
    mujoco.mjtWarning.mjWARN_CNSTRFULL: "constraint buffer full",
    mujoco.mjtWarning.mjWARN_INERTIA: "bad inertia",
}


#: Per-step fields the MuJoCo backend adds to the log (snake.io.log_schema.COMMON has the common ones).
#: name -> shape, unit and meaning of the MuJoCo backend's own log fields (snake.io.log_schema.MUJOCO)
MUJOCO_LOG_FIELDS = MUJOCO_FIELDS

_WARNING_INDEX = np.array([int(w) for w in _WARNINGS], dtype=np.int64)
_WARNING_TEXT = list(_WARNINGS.values())


class SimulationDiverged(RuntimeError):
    """The MuJoCo simulation became invalid; the message says when, where and what."""


class UnitTipped(SimulationDiverged):
    """A unit's axis left the ground plane by more than MujocoSettings.max_tilt. t: s, the time of the check;
    unit: 0-based unit index; tilt: rad."""

    def __init__(self, message: str, *, t: float, unit: int, tilt: float) -> None:
        super().__init__(message)
        self.t, self.unit, self.tilt = t, unit, tilt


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
        # the planar readout shared with the environment: ids by name, the ground frame from the model
        self._map = MujocoReadout(m)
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
        self._elliptic = m.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
        self._heading = 0.0
        self._rolls = np.zeros(n)
        self._readout: PlanarReadout | None = None
        self._axes = np.zeros((n, 3))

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
        targets = self.servo.joint_targets()  # held: the desired state does not move while settling
        for k in range(int(round(self.settings.settle_time / self.params.timestep))):
            d.ctrl[self._actuators] = self.servo.hold(d.qpos[self._qpos_adr], targets)
            mujoco.mj_step(m, d)
            if k % self.substeps == 0:
                self._track_angles()
        d.time = 0.0
        self._readout = self._read()
        self._check(0.0, self._readout.tilt)

    # ------------------------------------------------------------------------------------------ reading
    def _track_angles(self) -> None:
        """Advance the unwrapped heading and rolls by their wrapped change since the last call."""
        self._heading, self._rolls = self._map.track(self.data, self._heading, self._rolls)

    def _read(self) -> PlanarReadout:
        """The planar state and its rates in the ground frame (MujocoReadout), heading and rolls unwrapped."""
        r = self._map.read(self.data, self._heading, self._rolls)
        self._heading = float(r.omega[2])
        self._rolls = r.gamma.copy()
        self._axes = r.link_axes
        return r

    def _contact_forces(self) -> tuple[np.ndarray, np.ndarray, float, np.ndarray]:
        """(axial ground-contact force on each ring along its unit axis (n,) N: the axial drag the ideal model
        leaves out; normal force between neighbouring links (n,) N, joint k: links k - 1 and k; normal force
        between links further apart, N; the ground's normal force on each unit (n,) N), from the current contacts (snake.backends.mujoco_kernels.contact_forces;
        a pyramidal cone goes through mj_contactForce, which converts its pyramid forces)."""
        d = self.data
        c = d.contact
        if self._elliptic:
            return kernels.contact_forces(d.ncon, c.geom, c.efc_address, c.frame, c.dim, d.efc_force,
                                          self._geom_unit, self._geom_link, self._axes)
        force = np.zeros((d.ncon, 6))
        for k in range(d.ncon):
            mujoco.mj_contactForce(self.model, d, k, force[k])
        # the rotation to world of a pyramidal contact's force, as the elliptic one's: frame rows weighted
        dims = np.full(d.ncon, 3, dtype=np.int32)
        adr = 3 * np.arange(d.ncon, dtype=np.int32)
        return kernels.contact_forces(d.ncon, c.geom, adr, c.frame, dims, force[:, :3].ravel(), self._geom_unit,
                                      self._geom_link, self._axes)

    def state(self) -> PlanarState:
        r = self._readout
        return PlanarState.trusted(r.omega.copy(), r.phi.copy(), r.gamma.copy())

    @property
    def readout(self) -> PlanarReadout:
        """Everything the last state read measured, in the terrain's ground frame (PlanarReadout: the planar
        state, tilts, unit positions and velocities, roll rates); read-only by convention, renewed every step."""
        if self._readout is None:
            raise RuntimeError("MujocoBackend.readout before reset()")
        return self._readout

    def observe(self, controller: Controller, t: float) -> StepRecord:
        """Command and per-unit contact diagnostics at the measured state (see the module docstring)."""
        r = self._readout
        u = controller(t, r.omega, r.phi, r.gamma)
        A, B = controller.info.A, controller.info.B  # eq. (6) at this state, as the controller just built it
        if A is None:
            A, B = constraint_matrices(r.omega, r.phi, self.params.half_length)
        d = self.data
        motion, residual, det_ATA, power = kernels.measured_motion(
            r.psi, r.unit_velocity, r.roll_rate, self.params.roll_radius, A, B, r.head_velocity, r.psi_rate,
            d.actuator_force, d.actuator_velocity)
        axial_force, ring_force, other_force, normal_force = self._contact_forces()
        extra = {
            "unit_xy": r.unit_xy,
            "lateral_velocity": motion[0],
            "axial_velocity": motion[1],
            "roll_velocity": motion[2],
            "slip": motion[3],
            "tilt": r.tilt,
            "actuator_force": d.actuator_force.copy(),
            "actuator_power": np.array(power),
            "axial_force": axial_force,
            "phi_desired": self.servo.phi_desired.copy(),
            "gamma_desired": self.servo.rho_desired.copy(),
            "qpos": d.qpos.copy(),
            "ring_contact_force": ring_force,
            "other_self_contact_force": np.array(other_force),
            "unit_normal_force": normal_force,
            "pitch": kernels.joint_pitch(self.data.xmat, self._map.head_body, r.link_axes, self._map.ground_R),
        }
        return StepRecord(
            u=u,
            omegadot=r.head_velocity.copy(),
            residual=residual,
            det_ATA=det_ATA,
            damped=controller.info.damped,
            extra=extra,
        )

    # ------------------------------------------------------------------------- the compiled loop's view
    @property
    def elliptic_cone(self) -> bool:
        """Whether the model's friction cone is elliptic (its contact forces are read from efc_force directly)."""
        return self._elliptic

    @property
    def heading(self) -> float:
        """The head heading of the last read [rad], unwrapped."""
        return self._heading

    @property
    def rolls(self) -> np.ndarray:
        """The world rolls of the last read (n,) rad, unwrapped (a copy)."""
        return self._rolls.copy()

    def loop_views(self) -> tuple:
        """What a compiled control step (snake.run.mujoco_rollout.mujoco_sample) reads and writes, in its order:
        MjData's arrays (qpos, qvel, xmat, xpos, cvel, subtree_com, site_xpos, actuator_force, actuator_velocity,
        ctrl, the warning counts: views, which stay valid for the backend's life), the readout's model indices
        (snake.backends.mujoco_readout.MujocoReadout), the checks' watched warnings and thresholds, each geom's
        unit and link (contact diagnostics) and R [m]."""
        d, r = self.data, self._map
        return (d.qpos, d.qvel, d.xmat, d.xpos, d.cvel, d.subtree_com, d.site_xpos, d.actuator_force,
                d.actuator_velocity, d.ctrl, d.warning.number, r.body_rootid, r.head_body, r.link_bodies,
                r.roll_bodies, r.centre_sites, r.site_bodies, r.ground_R, r.ground_o, r.flat, _WARNING_INDEX,
                float(self.settings.max_joint_speed), float(self.settings.max_tilt), self._geom_unit,
                self._geom_link, float(self.params.roll_radius))

    def servo_loop_arguments(self) -> tuple:
        """The joint servo as a compiled control step drives it: (phi_d (n,), rho_d (n,): copies of the desired
        state, advanced in place by the loop and handed back with :meth:`resume`; h s, gain 1/s, phi_limit rad,
        shell, wheeled, the coupling (3, 3); the servoed joints' qpos addresses, the motors' actuator ids and the
        joints' dof addresses, (n, k) each)."""
        s = self.servo
        return (s.phi_desired.astype(np.float64).copy(), s.rho_desired.astype(np.float64).copy(), s.control_dt,
                s.position_gain, s.phi_limit, s.layout == "shell", s.wheeled, s.coupling, self._qpos_adr,
                self._actuators, self._dof_adr)

    def resume(self, heading: float, rolls: np.ndarray, phi_desired: np.ndarray, rho_desired: np.ndarray,
               readout: PlanarReadout) -> None:
        """Take over the state a compiled loop left: the unwrapped heading [rad] and rolls (n,) rad of its last
        read, the servo's desired state (n,), (n,) rad and that read's readout (kept as given)."""
        self._heading = float(heading)
        self._rolls = np.array(rolls, dtype=np.float64)
        self.servo.phi_desired = np.array(phi_desired, dtype=np.float64)
        self.servo.rho_desired = np.array(rho_desired, dtype=np.float64)
        self._readout = readout
        self._axes = readout.link_axes

    def check(self, t: float) -> None:
        """The divergence checks of the current state at time t s (what each step runs): SimulationDiverged or
        UnitTipped with its message where one fails."""
        self._check(t, self.readout.tilt)

    # ---------------------------------------------------------------------------------------- actuating
    def step(self, controller: Controller, t: float, u: np.ndarray) -> None:
        """Hold the command u (2n,) rad/s over [t, t + control_dt): the joint servo's motor ctrl, then the
        physics steps."""
        m, d = self.model, self.data
        # a lifting law's lifts at t (None for a planar law, or without a controller): the servo realises them
        info = getattr(controller, "info", None)
        lift, lift_rate, lifted = (info.lift, info.lift_rate, info.lifted) if info is not None else (None,) * 3
        d.ctrl[self._actuators] = self.servo.step(u, d.qpos[self._qpos_adr], lift, lift_rate, lifted)
        # one call for the control step's physics steps (nothing reads the substeps); angles are unwrapped once
        # per control step (_read): a unit turns by <= ctrl_limit * control_dt (0.05 rad by default), far below pi
        mujoco.mj_step(m, d, nstep=self.substeps)
        self._readout = self._read()
        self._check(t + self.control_dt, self._readout.tilt)

    def _check(self, t: float, tilt: np.ndarray) -> None:
        """Stop with a clear message on NaN/Inf, a MuJoCo warning, a runaway joint or a unit off the ground
        plane (tilt: (n,) rad of the readout; snake.backends.mujoco_kernels.check_state)."""
        d = self.data
        code, i, k, value = kernels.check_state(d.qpos, d.qvel, d.warning.number, _WARNING_INDEX, self._dof_adr,
                                                self.settings.max_joint_speed, tilt, self.settings.max_tilt)
        if code in (kernels.CHECK_NONFINITE_QPOS, kernels.CHECK_NONFINITE_QVEL):
            where = "qvel"
            if code == kernels.CHECK_NONFINITE_QPOS:
                joint = int(np.searchsorted(self.model.jnt_qposadr, i, side="right") - 1)
                where = mujoco.mj_id2name(self.model, mujoco.mjtObj.mjOBJ_JOINT, joint)
            raise SimulationDiverged(f"t = {t:.3f} s: non-finite state at joint {where}")
        if code == kernels.CHECK_WARNING:
            raise SimulationDiverged(f"t = {t:.3f} s: MuJoCo warning: {_WARNING_TEXT[i]} (count {int(value)})")
        if code == kernels.CHECK_RUNAWAY:
            raise SimulationDiverged(
                f"t = {t:.3f} s: runaway joint {self._joint_names[i][k]} at "
                f"{value:.1f} rad/s (limit {self.settings.max_joint_speed})"
            )
        if code == kernels.CHECK_TILT:
            raise UnitTipped(
                f"t = {t:.3f} s: unit {i + 1} (paper numbering) left the ground plane: "
                f"tilt {math.degrees(value):.1f} deg > {math.degrees(self.settings.max_tilt):.1f}",
                t=t, unit=i, tilt=value,
            )
