"""The snake's dm_control tasks: ``track`` (follow the scenario's omega_d) and ``sideways`` (roll sideways fast).

Both share the episode set-up and the action path of :class:`SnakeTask`:

* **initial state**: the scenario's head pose omega_0 and world rolls gamma_0, and a relative-angle shape
  phi = phi_0 + U(-shape_spread, shape_spread) per unit drawn from the task's ``random`` (dm_control's
  ``numpy.random.RandomState``), which must stay inside the joints' usable range (the command pipeline's
  ``joint_range``: ``PipelineSettings.joint_limit_margin`` inside +-pi/2); the snake is posed there and
  settled on the ground with the joints held, exactly as the MuJoCo backend's ``reset`` does, and time
  restarts at 0.
* **action** ``"rates"`` (default): the paper's u = [thetadot; gammadot] (2n,) rad/s, through the same
  command path as the closed loop (snake.env.actions); on the wheeled robot the gammadot half is accepted and
  ignored, as the MuJoCo backend's joint servo ignores it. ``"actuators"``: the motor ctrl directly (omni: 3n
  tendon rates; wheeled: n yaw-joint rates; rad/s, bounded by the motors' ctrlrange), the dm_control suite's
  default.

Every quantity (observations, rewards, the target) is in the terrain's ground frame (snake.env.physics).
"""

from __future__ import annotations

import collections
import math
from typing import Any

import numpy as np
from dm_control.suite import base
from dm_control.utils import rewards
from dm_env import specs

from snake.backends.mujoco_backend import MujocoSettings
from snake.core.angles import wrap_angle
from snake.env.actions import RateCommandPath
from snake.env.physics import SnakePhysics
from snake.model.params import ModelParams
from snake.run.pipeline import PipelineSettings
from snake.scenarios import Scenario

__all__ = [
    "ACTION_MODES",
    "SnakeTask",
    "Track",
    "Sideways",
    "TRACK_POSITION_MARGIN",
    "TRACK_HEADING_MARGIN",
    "TRACK_VALUE_AT_MARGIN",
    "SIDEWAYS_SPEED",
    "DEFAULT_SHAPE_SPREAD",
]

ACTION_MODES = ("rates", "actuators")

#: Head position error [m] at which the track reward's position factor falls to TRACK_VALUE_AT_MARGIN: one
#: half unit length l of the paper's snake, the scale of its shape (a head one link-half off the target is
#: far off; the MuJoCo closed loop of fig9 stays within 22 mm of omega_d during its start transient).
TRACK_POSITION_MARGIN = 0.05
#: Heading error [rad] at which the heading factor falls to TRACK_VALUE_AT_MARGIN: 1 rad, just under the
#: paper's initial heading error pi/3 (omega_0 = 2 pi/3 against omega_d = pi), so the start earns a little.
TRACK_HEADING_MARGIN = 1.0
#: Value of each gaussian factor at its margin (dm_control.utils.rewards.tolerance, bounds (0, 0): 1 only at
#: exact tracking).
TRACK_VALUE_AT_MARGIN = 0.1
#: Sideways task: centre-of-mass speed [m/s] perpendicular to the body that earns reward 1: R * 2 rad/s, a
#: roll rate the motors (5 rad/s) keep with margin (the notes' single-unit rig ran at it with 0.06 % slip).
SIDEWAYS_SPEED = 0.2
#: Half-width [rad] of the uniform random perturbation of each initial relative angle around phi_0: the
#: paper's phi_0 = pi/10 .. pi/15 (0.31 .. 0.21 rad) stay an arc of one sign (never the singular straight
#: snake) within +-0.1 rad.
DEFAULT_SHAPE_SPREAD = 0.1


class SnakeTask(base.Task):
    """Common part of the snake tasks (see the module docstring). Subclasses implement ``get_reward`` and
    may add observations in ``_task_observations``."""

    def __init__(
        self,
        scenario: Scenario,
        params: ModelParams,
        *,
        action: str = "rates",
        shape_spread: float = DEFAULT_SHAPE_SPREAD,
        pipeline: PipelineSettings | None = None,
        settings: MujocoSettings | None = None,
        random: Any = None,
    ) -> None:
        if action not in ACTION_MODES:
            raise ValueError(f"action must be one of {ACTION_MODES}, got {action!r}")
        if not (math.isfinite(shape_spread) and shape_spread >= 0):
            raise ValueError(f"shape_spread must be finite and >= 0 rad, got {shape_spread!r}")
        if getattr(scenario.make_controller(), "lifts", False):
            raise ValueError(f"scenario {scenario.name!r}: its law lifts units with the pitch joints, and the "
                             "environment's action has no lift (u = [thetadot; gammadot] of a planar law); run it "
                             "with `python -m snake run`")
        super().__init__(random=random)
        #: the scenario (its initial state, target and control law)
        self.scenario = scenario
        self.params = params
        self.action_mode = action
        self.shape_spread = float(shape_spread)
        self.commands = RateCommandPath(params=params, control_dt=scenario.control_dt, pipeline=pipeline,
                                        settings=settings)
        lo, hi = self.commands.phi_range
        phi0 = np.asarray(scenario.phi0, dtype=float)
        if np.any(phi0 - shape_spread < lo) or np.any(phi0 + shape_spread > hi):
            raise ValueError(
                f"phi0 +- shape_spread = {shape_spread} rad leaves the usable joint range [{lo:.3f}, {hi:.3f}] rad "
                f"(phi0 = {np.round(phi0, 3).tolist()})"
            )

    # ------------------------------------------------------------------------------------------ episode
    def initial_state(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """(omega (3,), phi (n,), gamma (n,)) of a new episode, drawn from ``self.random``."""
        omega, phi0, gamma = self.scenario.initial_state()
        phi = phi0 + self.random.uniform(-self.shape_spread, self.shape_spread, size=phi0.shape)
        return omega, phi, gamma

    def initialize_episode(self, physics: SnakePhysics) -> None:
        omega, phi, gamma = self.initial_state()
        self.commands.reset(physics, omega, phi, gamma)
        super().initialize_episode(physics)

    # ------------------------------------------------------------------------------------------- action
    def action_spec(self, physics: SnakePhysics) -> specs.BoundedArray:
        """rates: (2n,) rad/s, [thetadot_1..n; gammadot_1..n], each within +-ctrl_limit; actuators: (3n,) motor
        ctrl ((n,) on the wheeled robot) within the motors' ctrlrange, order :attr:`SnakePhysics.actuator_names`."""
        if self.action_mode == "actuators":
            spec = super().action_spec(physics)
            return specs.BoundedArray(
                shape=spec.shape, dtype=spec.dtype, minimum=spec.minimum, maximum=spec.maximum, name="ctrl"
            )
        return self.commands.rate_spec()

    def action_names(self, physics: SnakePhysics) -> list[str]:
        """One label per action component: rates: thetadot1..n, gammadot1..n (paper numbering); actuators:
        the motor names."""
        if self.action_mode == "actuators":
            return physics.actuator_names
        n = physics.n_units
        return [f"thetadot{i + 1}" for i in range(n)] + [f"gammadot{i + 1}" for i in range(n)]

    def before_step(self, action: np.ndarray, physics: SnakePhysics) -> None:
        if self.action_mode == "actuators":
            super().before_step(action, physics)
        else:
            self.commands.apply(physics, np.asarray(action, dtype=float))

    # -------------------------------------------------------------------------------------- observation
    def get_observation(self, physics: SnakePhysics) -> collections.OrderedDict:
        """Named quantities of :class:`SnakePhysics` (all copies); docs/env.md has the table."""
        obs = collections.OrderedDict()
        obs["time"] = np.array([physics.data.time])
        obs["head_pose"] = physics.head_pose()
        obs.update(self._task_observations(physics))
        obs["relative_angles"] = physics.relative_angles()
        obs["world_rolls"] = physics.world_rolls()
        obs["head_velocity"] = physics.head_velocity()
        obs["unit_velocities"] = physics.unit_velocities()
        obs["lateral_slip"] = physics.lateral_slip()
        obs["tilt"] = physics.tilt()
        return obs

    def _task_observations(self, physics: SnakePhysics) -> dict[str, np.ndarray]:
        return {}


class Track(SnakeTask):
    """Follow the scenario's desired head pose omega_d(t) (section 4: omega_d = [0.1 t, 0, pi]).

    Reward = tolerance(|p - p_d|; margin TRACK_POSITION_MARGIN) * tolerance(|wrap(theta - theta_d)|; margin
    TRACK_HEADING_MARGIN), gaussian, bounds (0, 0), value TRACK_VALUE_AT_MARGIN at the margin: in [0, 1], 1 only
    at exact tracking."""

    def target_pose(self, physics: SnakePhysics) -> np.ndarray:
        """omega_d(t): (3,) [m, m, rad], ground frame, heading wrapped to [-pi, pi)."""
        pose = np.array(self.scenario.target.pose(physics.data.time), dtype=float)
        pose[2] = wrap_angle(pose[2])
        return pose

    def head_errors(self, physics: SnakePhysics) -> tuple[float, float]:
        """(|p - p_d| [m], |wrap(theta - theta_d)| [rad]) of the head against omega_d(t)."""
        error = physics.head_pose() - self.target_pose(physics)
        heading = abs(wrap_angle(error[2]))
        return float(np.hypot(error[0], error[1])), float(heading)

    def _task_observations(self, physics: SnakePhysics) -> dict[str, np.ndarray]:
        return {"target_pose": self.target_pose(physics)}

    def get_reward(self, physics: SnakePhysics) -> float:
        position, heading = self.head_errors(physics)
        return float(
            rewards.tolerance(position, bounds=(0.0, 0.0), margin=TRACK_POSITION_MARGIN, sigmoid="gaussian",
                              value_at_margin=TRACK_VALUE_AT_MARGIN)
            * rewards.tolerance(heading, bounds=(0.0, 0.0), margin=TRACK_HEADING_MARGIN, sigmoid="gaussian",
                                value_at_margin=TRACK_VALUE_AT_MARGIN)
        )


class Sideways(SnakeTask):
    """Move the snake perpendicular to its body, fast: the omni-wheel rings' own gait (eq. (5): each ring
    rolls its unit sideways at R gammadot).

    The body's direction is the chord from the head point to the last unit centre; the reward is
    tolerance(|v_com . n|, bounds (SIDEWAYS_SPEED, inf), margin SIDEWAYS_SPEED, linear): 0 at rest, 1 from
    SIDEWAYS_SPEED on, with n the chord's unit normal (either side counts)."""

    def sideways_speed(self, physics: SnakePhysics) -> float:
        """|v_com . n| [m/s]: centre-of-mass speed perpendicular to the head-to-tail chord."""
        chord = physics.unit_positions()[-1] - physics.head_pose()[:2]
        normal = np.array([-chord[1], chord[0]]) / np.linalg.norm(chord)
        return float(abs(physics.centre_of_mass_velocity() @ normal))

    def _task_observations(self, physics: SnakePhysics) -> dict[str, np.ndarray]:
        return {"com_velocity": physics.centre_of_mass_velocity()}

    def get_reward(self, physics: SnakePhysics) -> float:
        return float(rewards.tolerance(self.sideways_speed(physics), bounds=(SIDEWAYS_SPEED, math.inf),
                                       margin=SIDEWAYS_SPEED, sigmoid="linear", value_at_margin=0.0))
