"""Run a scenario's controller on a backend and collect the trajectory log.

Sample k (k = 0..n_steps) holds the state at t_k = k * control_dt, the law's command u_k evaluated there and
u_applied_k, the command after the command pipeline (snake.run.pipeline), which is what the backend applies over
[t_k, t_k+1) (the ideal backend re-evaluates law and pipeline inside its RK4 step). The fields are those of
snake.io.log_schema.

The ideal backend always runs snake.run.ideal_rollout's loop (compiled for every law with a kernel and every
target; a Python law through the same step from Python); the MuJoCo backend runs snake.run.mujoco_rollout's loop
(one compiled call per control step) where it can (snake.run.mujoco_rollout.can_roll_out: a compiled law that
lifts nothing, an elliptic cone), else :func:`step_loop` (per sample: advance, observe, log the row, step), the
Python reference both compiled loops are held against bit for bit (tests/test_ideal_rollout.py,
tests/test_mujoco_rollout.py).
"""

from __future__ import annotations

import functools

import numpy as np
from threadpoolctl import ThreadpoolController

from snake.backends.base import Backend, PlanarState
from snake.backends.kinematic import KinematicBackend
from snake.io.log_schema import COMMON_FIELDS
from snake.io.progress import Progress
from snake.model.params import ModelParams, geometry_for_roll_radius
from snake.run.ideal_rollout import ideal_rollout
from snake.run.mujoco_rollout import can_roll_out, mujoco_rollout
from snake.run.pipeline import CommandPipeline, PipelineSettings, ShapedController
from snake.scenarios import Scenario

__all__ = ["simulate", "step_loop", "pipeline_for", "LOG_FIELDS", "RunAborted"]


class RunAborted(RuntimeError):
    """A backend stopped the run (divergence); ``log`` holds every sample up to the failure and ``cause`` the
    backend's exception (e.g. snake.backends.mujoco_backend.UnitTipped, with its time and unit)."""

    def __init__(self, message: str, log: dict[str, np.ndarray], cause: BaseException | None = None) -> None:
        super().__init__(message)
        self.log = log
        self.cause = cause

#: name -> shape, unit and meaning of every field both backends log (snake.io.log_schema.COMMON)
LOG_FIELDS = COMMON_FIELDS


def pipeline_for(scenario: Scenario, settings: PipelineSettings | None = None) -> CommandPipeline:
    """The command pipeline of ``settings`` (default PipelineSettings()) for ``scenario``'s geometry, the
    model's other parameters at their defaults (the geometry preset with the scenario's R, if there is one).
    ``pipeline_for(s, PipelineSettings.bare())`` is the paper's bare model. (The runner builds one pipeline from
    the run's model and gives it to both backends.)"""
    g = scenario.geometry
    if (geometry := geometry_for_roll_radius(g.roll_radius)) is not None:  # the preset's rings and range
        params = ModelParams(n_units=g.n_units, half_length=g.half_length).with_geometry(geometry)
    else:
        params = ModelParams(n_units=g.n_units, half_length=g.half_length, roll_radius=g.roll_radius)
    return CommandPipeline(settings or PipelineSettings(), params, scenario.control_dt)


def simulate(scenario: Scenario, backend: Backend, *, pipeline: CommandPipeline | None = None,
             progress: bool = True, label: str | None = None) -> dict[str, np.ndarray]:
    """Run ``scenario`` on ``backend`` with the command pipeline ``pipeline`` between the law and the backend
    (None: :func:`pipeline_for` the scenario); returns the log as a dict of arrays (see LOG_FIELDS, plus the backend's
    extra fields). Deterministic: same inputs, bit-identical arrays.

    BLAS runs single-threaded during the run (threadpoolctl): OpenBLAS threads matrices from ~48 x 48, and on two
    shared cores that made a 50 x 50 SVD 34 ms instead of 0.39 ms (docs/bench.md); the paper's n = 6, 9 never
    thread, so their results are unchanged to the bit."""
    with _blas_threads().limit(limits=1, user_api="blas"):
        return _simulate(scenario, backend, pipeline or pipeline_for(scenario), progress=progress, label=label)


@functools.cache
def _blas_threads() -> ThreadpoolController:
    """The process's thread pools, found once (threadpoolctl scans the loaded libraries: ~2.6 ms a time)."""
    return ThreadpoolController()


def _simulate(scenario: Scenario, backend: Backend, pipeline: CommandPipeline, *, progress: bool,
              label: str | None) -> dict[str, np.ndarray]:
    omega0, phi0, gamma0 = scenario.initial_state()
    try:
        backend.reset(PlanarState(omega0, phi0, gamma0))
    except RuntimeError as exc:  # diverged while settling: nothing to log yet
        raise RunAborted(f"{scenario.name} on {backend.name} stopped before t = 0: {exc}",
                         {"t": np.zeros(0)}, exc) from exc
    controller = ShapedController(scenario.make_controller(), pipeline)
    controller.reset(0.0, omega0, phi0, gamma0)
    n_samples = scenario.n_steps + 1
    with Progress(n_samples, label or f"{scenario.name} {backend.name}", enabled=progress) as bar:
        if isinstance(backend, KinematicBackend):  # the one ideal loop (snake.run.ideal_rollout)
            log, failure = ideal_rollout(backend, controller, n_samples, bar.update)
        elif can_roll_out(backend, controller):  # MuJoCo, one compiled call per step (snake.run.mujoco_rollout)
            log, failure = mujoco_rollout(scenario, backend, controller, n_samples, bar.update)
        else:
            log, failure = step_loop(scenario, backend, controller, n_samples, bar.update)
        if failure is not None:
            bar.stop()
    log.setdefault("t", np.zeros(0))
    log["switch_times"] = np.asarray(getattr(controller.law, "switch_times", []), dtype=float)
    if failure is not None:
        raise RunAborted(f"{scenario.name} on {backend.name} stopped: {failure}", log, failure) from failure
    return log


def step_loop(scenario: Scenario, backend: Backend, controller: ShapedController, n_samples: int,
              on_progress=None) -> tuple[dict[str, np.ndarray], Exception | None]:
    """The control loop in Python (per sample: advance, observe, log the row, step) from the backend's current
    state, the controller after its reset; on_progress(samples done) after each sample. Returns (log, failure):
    the rows filled and the error that stopped the run (None where it finished)."""
    dt = backend.control_dt
    # the target of every sample at once: the values scenario.target.pose(k dt) gives one at a time (evaluate's
    # arithmetic is elementwise), without a Python evaluation per sample
    omega_d = np.asarray(scenario.target.pose(np.arange(n_samples) * dt), dtype=np.float64)
    # Preallocated from the first row's shapes, so memory grows by the log's own size and nothing else.
    buffers: dict[str, np.ndarray] = {}
    filled = 0
    failure: Exception | None = None
    for k in range(n_samples):
        t = k * dt
        try:
            state = backend.state()
            controller.advance(t, state.omega, state.phi, state.gamma)
            record = backend.observe(controller, t)
            shaped = controller.last  # the pipeline pass of the command in record.u
        except (RuntimeError, FloatingPointError) as exc:  # non-finite command, divergence
            failure = exc
            break
        row = {
            "t": t, "omega": state.omega, "omega_d": omega_d[k], "phi": state.phi,
            "gamma": state.gamma, "u": shaped.u, "u_applied": record.u, "command_ramp": shaped.ramp,
            "command_scale": shaped.scale, "phi_at_limit": shaped.at_limit, "omegadot": record.omegadot,
            "det_ATA": record.det_ATA,
            "residual": record.residual, "damped": record.damped,
            "motion_group": controller.info.motion_group, "det_ATA_motion": controller.info.det_ATA_motion,
            "task_scale": controller.info.task_scale, "limit_saturated": controller.info.limit_saturated,
            **record.extra,
        }
        if getattr(controller.law, "lifts", False):  # a lifting law's own fields (snake.io.log_schema.LIFT)
            info = controller.info
            row["lifted"] = np.zeros(state.phi.size, bool) if info.lifted is None else info.lifted
            row["lift"] = np.zeros(state.phi.size) if info.lift is None else info.lift
        if not buffers:
            buffers = {key: np.empty((n_samples, *np.shape(value)), dtype=np.asarray(value).dtype)
                       for key, value in row.items()}
        for buffer, value in zip(buffers.values(), row.values()):  # the same keys in the same order every row
            buffer[k] = value
        filled = k + 1
        if k < n_samples - 1:
            try:
                backend.step(controller, t, record.u)
            except (RuntimeError, FloatingPointError) as exc:  # divergence detected by the backend
                failure = exc
                break
        if on_progress is not None:
            on_progress(k + 1)
    log = {key: buf[:filled].copy() if filled < n_samples else buf for key, buf in buffers.items()}
    return log, failure
