"""The robot's low-level actuation on MuJoCo: applied planar rates -> joint-angle targets -> motor ctrl.

The backend receives u_applied = [thetadot; gammadot] (2n,) rad/s from the command pipeline and holds it over
a control step of h seconds (zero-order hold). The servo integrates it into a desired planar state
(phi_d, rho_d) <- (phi_d, rho_d) + h u, turns the desired state at both ends of the step into roll, pitch and
yaw angles of every joint by the chained decoupling of eq. (1)-(3)
(:func:`snake.model.pose.joint_angles_for_planar_state`), and commands each joint

    qdot_cmd = (q_d(t + h) - q_d(t)) / h + position_gain * (q_d(t) - q_measured)

(feed-forward plus position correction, which keeps the drift between commanded and actual joint angles
bounded; the link axes stay in the ground plane because q_d always satisfies eq. (1)-(3)). The desired relative
angles stop at the robot's joint limit ``phi_limit`` (its software limit: the collision-free bend of the rings
when they collide): the command pipeline limits the command at the measured angles, and without this the
desired state, which runs ahead of the lagging joints, would press neighbouring rings together. The coupled drive
(:mod:`snake.model.coupling`) maps the joint rates to motor (tendon) rates, the ctrl of the velocity actuators.
Compiled (:func:`servo_step_kernel`, :func:`hold_kernel`); reading and writing MjData is the backend's job.

The wheeled robot (``ModelParams.robot = "wheeled"``, snake.model.wheeled) has one yaw joint per unit with a
direct motor: its joint target is phi_d itself (q columns: (yaw,)), the motor ctrl the joint rate, and the roll
rates gammadot of u are ignored (its units cannot roll; the laws meant for it, eq. (8) with D = B and the
serpenoid gait, command u2 = 0, and the log's u_applied shows what was received).
"""

from __future__ import annotations

import math

import numpy as np

from snake.core.jit import njit
from snake.core.kinematics import joint_angles_kernel
from snake.core.lifted import joint_angles_anchored_kernel
from snake.model.bend_range import collision_free_range
from snake.model.coupling import actuator_targets_kernel, coupling_matrix
from snake.model.params import ModelParams

__all__ = ["JointServo", "robot_joint_limit", "servo_step_kernel", "servo_step_lifted_kernel", "hold_kernel",
           "joint_targets_kernel"]


def robot_joint_limit(params: ModelParams, enabled: bool = True) -> float:
    """The robot's software limit on |phi| [rad]: the collision-free bend of the rings when they collide
    (:func:`snake.model.bend_range.collision_free_range`), inf without self-collision or when not enabled."""
    if not (enabled and params.self_collision):
        return math.inf
    return collision_free_range(params).bend_limit


@njit
def joint_targets_kernel(phi_d: np.ndarray, rho_d: np.ndarray, shell: bool, wheeled: bool) -> np.ndarray:
    """Eq. (1)-(3): desired joint angles (n, 3) rad (roll, pitch, yaw) of the desired planar state phi_d, rho_d
    (n,) rad (snake.core.kinematics.joint_angles_kernel); wheeled robot: (n, 1), the yaw angles phi_d."""
    if wheeled:
        out = np.empty((phi_d.shape[0], 1))
        for i in range(phi_d.shape[0]):
            out[i, 0] = phi_d[i]
        return out
    return joint_angles_kernel(phi_d, rho_d, shell)


@njit
def _motor_ctrl(rates: np.ndarray, wheeled: bool, C: np.ndarray) -> np.ndarray:
    """Joint rates (n, k) rad/s -> motor ctrl: the coupled drive C (omni), the rates themselves (wheeled)."""
    return rates if wheeled else actuator_targets_kernel(rates, C)


@njit
def hold_kernel(targets: np.ndarray, q_measured: np.ndarray, gain: float, wheeled: bool,
                C: np.ndarray) -> np.ndarray:
    """Motor ctrl that holds the joint angles targets (n, k) rad: gain (1/s) * (targets - q_measured (n, k))."""
    return _motor_ctrl(gain * (targets - q_measured), wheeled, C)


@njit
def servo_step_kernel(phi_d: np.ndarray, rho_d: np.ndarray, u: np.ndarray, q_measured: np.ndarray, h: float,
                      gain: float, phi_limit: float, shell: bool, wheeled: bool, C: np.ndarray):
    """One control step of the servo (module docstring): phi_d <- clip(phi_d + h u1, +-phi_limit), rho_d <- rho_d
    + h u2 (omni), and the motor ctrl (q_d(t + h) - q_d(t)) / h + gain (q_d(t) - q_measured).

    phi_d, rho_d: (n,) rad; u: (2n,) rad/s; q_measured: (n, 3) rad ((n, 1) wheeled); h: s; gain: 1/s; phi_limit:
    rad; C: (3, 3) coupling. Returns (phi_d (n,), rho_d (n,), ctrl (n, 3) rad/s ((n, 1) wheeled)), new arrays."""
    n = phi_d.shape[0]
    now = joint_targets_kernel(phi_d, rho_d, shell, wheeled)
    new_phi = np.empty(n)
    new_rho = rho_d.copy()
    for i in range(n):
        new_phi[i] = min(max(phi_d[i] + h * u[i], -phi_limit), phi_limit)
        if not wheeled:
            new_rho[i] = rho_d[i] + h * u[n + i]
    feedforward = (joint_targets_kernel(new_phi, new_rho, shell, wheeled) - now) / h
    return new_phi, new_rho, _motor_ctrl(feedforward + gain * (now - q_measured), wheeled, C)


@njit
def servo_step_lifted_kernel(phi_d: np.ndarray, rho_d: np.ndarray, u: np.ndarray, lift: np.ndarray,
                             lift_rate: np.ndarray, lifted: np.ndarray, q_measured: np.ndarray, h: float, gain: float,
                             phi_limit: float, shell: bool, C: np.ndarray):
    """:func:`servo_step_kernel` of the omni robot with lifted units (a lifting law, docs/sinus-lifting.md): the
    joint targets are eq. (2')-(3')'s chained decoupling with the relative lifts (snake.core.lifted.
    joint_angles_anchored_kernel: the chain anchored at its first grounded unit of lifted (n,) bool, so a lifted
    head pitches about joint 1 while that unit stays flat), lift (n,) rad at t and lift + h lift_rate at t + h
    (the law's lifts are a function of time: its rate is held over the step as u is); otherwise the same step.
    Returns (phi_d (n,), rho_d (n,), ctrl (n, 3) rad/s)."""
    n = phi_d.shape[0]
    now = joint_angles_anchored_kernel(phi_d, lift, lifted, rho_d, shell)
    new_phi = np.empty(n)
    new_rho = np.empty(n)
    new_lift = np.empty(n)
    for i in range(n):
        new_phi[i] = min(max(phi_d[i] + h * u[i], -phi_limit), phi_limit)
        new_rho[i] = rho_d[i] + h * u[n + i]
        new_lift[i] = lift[i] + h * lift_rate[i]
    feedforward = (joint_angles_anchored_kernel(new_phi, new_lift, lifted, new_rho, shell) - now) / h
    return new_phi, new_rho, actuator_targets_kernel(feedforward + gain * (now - q_measured), C)


class JointServo:
    """Joint servo of one snake. params: the robot; control_dt: h s; position_gain: 1/s, >= 0; phi_limit: rad,
    > 0, the desired relative angles stay within +-phi_limit (inf: no limit)."""

    def __init__(
        self, params: ModelParams, control_dt: float, position_gain: float, phi_limit: float = math.inf
    ) -> None:
        if not (math.isfinite(position_gain) and position_gain >= 0):
            raise ValueError(f"position_gain={position_gain!r} 1/s: need a finite value >= 0")
        if not phi_limit > 0:
            raise ValueError(f"phi_limit={phi_limit!r} rad: need a value > 0 (inf for none)")
        self.phi_limit = float(phi_limit)
        self.layout = params.layout
        self.wheeled = params.robot == "wheeled"
        self.control_dt = float(control_dt)
        self.position_gain = float(position_gain)
        self._coupling = coupling_matrix(params)
        self.phi_desired = np.zeros(params.n_units)
        self.rho_desired = np.zeros(params.n_units)

    @property
    def coupling(self) -> np.ndarray:
        """The coupled drive's matrix (3, 3) (snake.model.coupling.coupling_matrix; joint rates -> motor rates)."""
        return self._coupling

    def reset(self, phi: np.ndarray, rho: np.ndarray) -> None:
        """Desired shape phi (n,) rad and world rolls rho (n,) rad to start from (copies are kept)."""
        self.phi_desired = np.array(phi, dtype=float)
        self.rho_desired = np.array(rho, dtype=float)

    def joint_targets(self) -> np.ndarray:
        """Desired joint angles (n, 3) rad (roll, pitch, yaw) of the current desired planar state; wheeled
        robot: (n, 1), the yaw angles phi_d."""
        return joint_targets_kernel(self.phi_desired, self.rho_desired, self.layout == "shell", self.wheeled)

    def hold(self, q_measured: np.ndarray, targets: np.ndarray | None = None) -> np.ndarray:
        """Motor ctrl (n, 3) rad/s ((n, 1) wheeled) that holds the desired joint angles: position correction
        only. q_measured: (n, 3) rad joint angles (roll, pitch, yaw); wheeled: (n, 1) yaw. targets: the
        :meth:`joint_targets` of the current desired state, if the caller holds them already."""
        targets = self.joint_targets() if targets is None else targets
        return hold_kernel(targets, np.ascontiguousarray(q_measured, dtype=np.float64), self.position_gain,
                           self.wheeled, self._coupling)

    def step(self, u: np.ndarray, q_measured: np.ndarray, lift: np.ndarray | None = None,
             lift_rate: np.ndarray | None = None, lifted: np.ndarray | None = None) -> np.ndarray:
        """Advance the desired state by one control step of u (2n,) rad/s and return the motor ctrl (n, 3)
        rad/s for that step (module docstring). q_measured: (n, 3) rad joint angles (roll, pitch, yaw); wheeled:
        (n, 1) yaw, ctrl (n, 1), gammadot ignored. lift, lift_rate: a lifting law's relative lifts (n,) rad at
        the step's start and their rates (n,) rad/s, lifted (n,) bool the units off the ground (None: none;
        :func:`servo_step_lifted_kernel`); lift None: planar."""
        if lift is not None:
            if self.wheeled:
                raise ValueError("the wheeled robot has no pitch joints: a lifting law needs the omni robot")
            self.phi_desired, self.rho_desired, ctrl = servo_step_lifted_kernel(
                self.phi_desired, self.rho_desired, np.ascontiguousarray(u, dtype=np.float64),
                np.ascontiguousarray(lift, dtype=np.float64), np.ascontiguousarray(lift_rate, dtype=np.float64),
                np.zeros(len(lift), dtype=np.bool_) if lifted is None else np.ascontiguousarray(lifted, dtype=np.bool_),
                np.ascontiguousarray(q_measured, dtype=np.float64), self.control_dt, self.position_gain,
                self.phi_limit, self.layout == "shell", self._coupling)
            return ctrl
        self.phi_desired, self.rho_desired, ctrl = servo_step_kernel(
            self.phi_desired, self.rho_desired, np.ascontiguousarray(u, dtype=np.float64),
            np.ascontiguousarray(q_measured, dtype=np.float64), self.control_dt, self.position_gain,
            self.phi_limit, self.layout == "shell", self.wheeled, self._coupling)
        return ctrl
