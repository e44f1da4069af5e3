"""The environment's action path: the paper's u through the closed loop's command path into motor ctrl.

PROVISIONAL: replaced by snake.run.pipeline + snake.backends.joint_servo once they land.
"""

from __future__ import annotations

import math

import numpy as np
from dm_env import specs

from snake.backends.mujoco_backend import MujocoSettings, check_rates, joint_angles_for_planar_state
from snake.model.coupling import actuator_targets_from_joint_rates, coupling_matrix
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state

__all__ = ["RateCommandPath"]


class RateCommandPath:
    """u (2n,) rad/s -> motor ctrl (3n,), holding the desired planar state between steps."""

    def __init__(self, *, params: ModelParams, control_dt: float, settings: MujocoSettings | None = None) -> None:
        self.params = params
        self.control_dt = float(control_dt)
        self.substeps = check_rates(control_dt, params.timestep)
        self.settings = settings or MujocoSettings()
        margin = self.settings.joint_limit_margin
        self.phi_range = (max(params.yaw_range[0], -math.pi / 2) + margin,
                          min(params.yaw_range[1], math.pi / 2) - margin)
        self._C = coupling_matrix(params)
        n = params.n_units
        self._phi_d = np.zeros(n)
        self._rho_d = np.zeros(n)
        self.command_scale = 1.0

    def rate_spec(self) -> specs.BoundedArray:
        n, limit = self.params.n_units, self.params.ctrl_limit
        return specs.BoundedArray(shape=(2 * n,), dtype=float, minimum=-limit, maximum=limit, name="u")

    def _set_joint_rates(self, physics, joint_rates: np.ndarray) -> None:
        physics.named.data.ctrl[physics.actuator_names] = actuator_targets_from_joint_rates(
            joint_rates, C=self._C).reshape(-1)

    def reset(self, physics, omega: np.ndarray, phi: np.ndarray, gamma: np.ndarray) -> None:
        m = physics.model.ptr
        physics.data.qpos[:] = qpos_for_planar_state(m, self.params, omega, phi, gamma)
        physics.forward()
        self._phi_d = np.asarray(phi, dtype=float).copy()
        self._rho_d = np.asarray(gamma, dtype=float).copy()
        target = joint_angles_for_planar_state(self._phi_d, self._rho_d, self.params.layout)
        for _ in range(int(round(self.settings.settle_time / self.params.timestep))):
            self._set_joint_rates(physics, self.settings.position_gain * (target - physics.joint_angles()))
            physics.step()
        physics.data.time = 0.0
        self.command_scale = 1.0

    def apply(self, physics, u: np.ndarray) -> None:
        n, h, layout = self.params.n_units, self.control_dt, self.params.layout
        t = physics.data.time
        T = self.settings.start_ramp
        ramp = 1.0 if T <= 0 or t >= T else 0.5 * (1.0 - math.cos(math.pi * max(t, 0.0) / T))
        u = ramp * u
        now = joint_angles_for_planar_state(self._phi_d, self._rho_d, layout)
        budget = self.settings.motor_rate_budget * self.params.ctrl_limit
        scale = 1.0
        lo, hi = self.phi_range
        for _ in range(3):
            phi_next = np.clip(self._phi_d + h * scale * u[:n], lo, hi)
            rho_next = self._rho_d + h * scale * u[n:]
            nxt = joint_angles_for_planar_state(phi_next, rho_next, layout)
            feedforward = (nxt - now) / h
            peak = float(np.abs(actuator_targets_from_joint_rates(feedforward, C=self._C)).max())
            if peak <= budget:
                break
            scale *= budget / peak
        self.command_scale = scale
        self._phi_d, self._rho_d = phi_next, rho_next
        self._set_joint_rates(physics, feedforward + self.settings.position_gain * (now - physics.joint_angles()))
