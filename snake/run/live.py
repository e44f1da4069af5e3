"""A scenario stepped one control step at a time, for the live viewer (snake.render.viewer).

:class:`LiveRun` runs the same loop as snake.run.simulate (state, ``controller.advance``, ``observe``, ``step``)
but hands control back after every control step, so a viewer can draw between steps, pause and restart. It
drives the MuJoCo backend and, optionally, the ideal backend in lockstep as a ghost, each law wrapped in the same
command pipeline (snake.run.pipeline) as a logged run. Nothing is logged.
"""

from __future__ import annotations

import mujoco
import numpy as np

from controllers.base import Geometry
from snake.backends.base import Backend, PlanarState
from snake.backends.kinematic import KinematicBackend
from snake.backends.mujoco_backend import MujocoBackend, MujocoSettings
from snake.model.params import ModelParams
from snake.run.pipeline import CommandPipeline, PipelineSettings, ShapedController
from snake.run.simulate import RunAborted
from snake.scenarios import Scenario

__all__ = ["LiveRun"]


class LiveRun:
    """``scenario`` on the MuJoCo model ``params`` (plus the ideal backend when ``ghost``), one control step
    per :meth:`step`. ``t`` is the simulated time [s] of the current state; :meth:`restart` goes back to t = 0.
    Implements snake.render.viewer.LiveSession."""

    def __init__(
        self,
        scenario: Scenario,
        params: ModelParams,
        *,
        settings: MujocoSettings | None = None,
        shaping: PipelineSettings | None = None,
        ghost: bool = True,
    ) -> None:
        self.scenario = scenario
        self.shaping = shaping or PipelineSettings()
        self.pipeline = CommandPipeline(self.shaping, params, scenario.control_dt)
        self.mujoco = MujocoBackend(params=params, control_dt=scenario.control_dt, settings=settings)
        self.ideal = (
            KinematicBackend(
                half_length=scenario.geometry.half_length,
                roll_radius=scenario.geometry.roll_radius,
                control_dt=scenario.control_dt,
            )
            if ghost
            else None
        )
        self.steps = 0
        self.restarts = -1
        self.restart()

    @property
    def model(self) -> mujoco.MjModel:
        """The MuJoCo backend's model (what a viewer shows)."""
        return self.mujoco.model

    @property
    def data(self) -> mujoco.MjData:
        """The MuJoCo backend's data, stepped in place (a viewer shows it; restart resets it in place)."""
        return self.mujoco.data

    @property
    def geometry(self) -> Geometry:
        return self.scenario.geometry

    @property
    def duration(self) -> float:
        """The scenario's duration, s."""
        return self.scenario.duration

    @property
    def t(self) -> float:
        """Simulated time of the current state, s (k * control_dt, as in the logs)."""
        return self.steps * self.scenario.control_dt

    @property
    def finished(self) -> bool:
        """Whether the scenario's duration has been simulated."""
        return self.steps >= self.scenario.n_steps

    def restart(self) -> None:
        """Both backends back at the scenario's initial state, fresh controllers, t = 0."""
        omega0, phi0, gamma0 = self.scenario.initial_state()
        self._pairs: list[tuple[Backend, ShapedController]] = []
        for backend in (self.mujoco, self.ideal):
            if backend is None:
                continue
            backend.reset(PlanarState(omega0, phi0, gamma0))
            controller = ShapedController(self.scenario.make_controller(), self.pipeline)
            controller.reset(0.0, omega0, phi0, gamma0)
            self._pairs.append((backend, controller))
        self.steps = 0
        self.restarts += 1

    def step(self) -> None:
        """Advance every backend by one control step (RunAborted if one diverges)."""
        t = self.t
        for backend, controller in self._pairs:
            try:
                state = backend.state()
                controller.advance(t, state.omega, state.phi, state.gamma)
                record = backend.observe(controller, t)
                backend.step(controller, t, record.u)
            except (RuntimeError, FloatingPointError) as exc:
                raise RunAborted(f"{self.scenario.name} on {backend.name} stopped at t = {t:.3f} s: {exc}",
                                 {"t": np.zeros(0)}, exc) from exc
        self.steps += 1

    def ideal_state(self) -> PlanarState | None:
        """The ghost's planar state (None without a ghost)."""
        return self.ideal.state() if self.ideal is not None else None

    def desired_pose(self, t: np.ndarray | float) -> np.ndarray:
        """omega_d at t: shape(t) + (3,) [m, m, rad] (targets are vectorised; the paper's line by rows)."""
        times = np.asarray(t, dtype=float)
        target = self.scenario.target
        try:
            out = np.asarray(target.pose(times), dtype=float)
            if out.shape == times.shape + (3,):
                return out
        except ValueError:
            pass
        return np.array([target.pose(float(x)) for x in times.reshape(-1)]).reshape(times.shape + (3,))
