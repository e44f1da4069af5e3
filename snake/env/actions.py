"""The environment's action path: the paper's u through the closed loop's own command path into motor ctrl.

Per environment step (one control step of ``control_dt``), exactly what the MuJoCo closed loop does between its
law and the physics (snake.run.simulate with snake.backends.mujoco_backend), with the same objects:

1. the **command pipeline** (:class:`snake.run.pipeline.CommandPipeline`: start ramp, joint range, motor limit)
   shapes the action u at the measured planar state into u_applied;
2. the **joint servo** (:class:`snake.backends.joint_servo.JointServo`) integrates u_applied into the desired
   planar state, decouples it into roll/pitch/yaw targets by eq. (1)-(3) and returns feed-forward plus position
   correction through the **coupled drive** as motor ctrl;
3. the ctrl is written to the actuators by name and held over the physics steps (dm_control's
   ``n_sub_steps``), a zero-order hold like the backend's.

Episode start as in ``MujocoBackend.reset``: pose the planar state (snake.model.pose), hold it with the servo for
``MujocoSettings.settle_time`` on the ground, restart time at 0.
"""

from __future__ import annotations

import numpy as np
from dm_env import specs

from snake.backends.joint_servo import JointServo, robot_joint_limit
from snake.backends.mujoco_backend import MujocoSettings, check_rates
from snake.env.physics import SnakePhysics
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.run.pipeline import CommandPipeline, PipelineSettings, ShapedCommand

__all__ = ["RateCommandPath"]


class RateCommandPath:
    """u (2n,) rad/s -> motor ctrl of one snake. params: the robot; control_dt: s, a whole number of physics
    steps; pipeline: the shaping (default PipelineSettings(), the closed loop's); settings: the MuJoCo side
    (servo gain and settle time; default MujocoSettings())."""

    def __init__(
        self,
        *,
        params: ModelParams,
        control_dt: float,
        pipeline: PipelineSettings | None = None,
        settings: MujocoSettings | None = None,
    ) -> None:
        check_rates(control_dt, params.timestep)
        self.params = params
        self.settings = settings or MujocoSettings()
        self.pipeline = CommandPipeline(pipeline or PipelineSettings(), params, control_dt)
        self.servo = JointServo(
            params, control_dt, self.settings.position_gain, robot_joint_limit(params, self.settings.joint_limit)
        )
        #: (lo, hi) rad, the relative angles the pipeline keeps the joints within
        self.phi_range = self.pipeline.joint_range
        #: the pipeline's output of the latest step (None before the first)
        self.last: ShapedCommand | None = None

    def rate_spec(self) -> specs.BoundedArray:
        """(2n,) rad/s, each component within +-ctrl_limit (the motors' speed limit)."""
        n, limit = self.params.n_units, self.params.ctrl_limit
        return specs.BoundedArray(shape=(2 * n,), dtype=float, minimum=-limit, maximum=limit, name="u")

    def reset(self, physics: SnakePhysics, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        """Pose omega (3,) [m, m, rad], phi (n,) rad, gamma (n,) rad, settle with the joints held, time = 0."""
        physics.data.qpos[:] = qpos_for_planar_state(physics.model.ptr, self.params, omega, phi, gamma)
        physics.forward()
        self.servo.reset(phi, gamma)
        for _ in range(int(round(self.settings.settle_time / self.params.timestep))):
            physics.set_motor_ctrl(self.servo.hold(physics.joint_angles()))
            physics.step()
        physics.data.time = 0.0
        self.last = None

    def apply(self, physics: SnakePhysics, u: np.ndarray) -> None:
        """Shape u (2n,) rad/s at the measured state and write the servo's motor ctrl for the next step."""
        shaped = self.pipeline.shape(physics.data.time, physics.relative_angles(), physics.world_rolls(), u)
        physics.set_motor_ctrl(self.servo.step(shaped.u_applied, physics.joint_angles()))
        self.last = shaped
