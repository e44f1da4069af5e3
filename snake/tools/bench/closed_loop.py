"""Section ``closed_loop``: ``snake.run.simulate`` on MuJoCo against a bare replay of the same physics steps."""

from __future__ import annotations

import time
from typing import Any

import mujoco
import numpy as np

from snake.model.pose import qpos_for_planar_state
from snake.run.runner import make_backend
from snake.run.simulate import simulate
from snake.scenarios import Scenario, get_scenario
from snake.tools.bench.budget import Budget
from snake.tools.bench.rows import make_row

__all__ = ["CLOSED_LOOP_SCENARIOS", "ControlRecorder", "bench_closed_loop"]

CLOSED_LOOP_SCENARIOS = ("fig9", "fig12")


class ControlRecorder:
    """Wraps a MuJoCo backend for one untimed run: records the state after reset (settle included), the ctrl
    applied over every control step and, where ``keep_after`` is given, the state after that many control steps
    (``kept``), so bare stepping can replay the same trajectory or a segment of it."""

    def __init__(self, backend: Any, keep_after: int | None = None) -> None:
        self.inner = backend
        self.name = backend.name
        self.control_dt = backend.control_dt
        self.ctrls: list[np.ndarray] = []
        self.post_settle: np.ndarray | None = None
        self.kept: np.ndarray | None = None
        self.keep_after = keep_after
        self.spec = mujoco.mjtState.mjSTATE_INTEGRATION

    def reset(self, state: Any) -> None:
        self.inner.reset(state)
        m, d = self.inner.model, self.inner.data
        self.post_settle = np.empty(mujoco.mj_stateSize(m, self.spec))
        mujoco.mj_getState(m, d, self.post_settle, self.spec)

    def state(self) -> Any:
        return self.inner.state()

    def observe(self, controller: Any, t: float) -> Any:
        return self.inner.observe(controller, t)

    def step(self, controller: Any, t: float, u: np.ndarray) -> None:
        self.inner.step(controller, t, u)
        self.ctrls.append(self.inner.data.ctrl.copy())
        if len(self.ctrls) == self.keep_after:
            m, d = self.inner.model, self.inner.data
            self.kept = np.empty(mujoco.mj_stateSize(m, self.spec))
            mujoco.mj_getState(m, d, self.kept, self.spec)


def _bare_replay(backend: Any, scenario: Scenario, rec: ControlRecorder) -> tuple[float, np.ndarray, int]:
    """Bare mj_step of the closed loop's physics steps: the settle steps from the posed initial state
    (ctrl 0), then the recorded ctrl sequence from the recorded post-settle state.

    Returns (wall s, final qpos, physics steps)."""
    m = backend.model
    d = mujoco.MjData(m)
    omega0, phi0, gamma0 = scenario.initial_state()
    d.qpos[:] = qpos_for_planar_state(m, backend.params, omega0, phi0, gamma0)
    mujoco.mj_forward(m, d)
    n_settle = int(round(backend.settings.settle_time / backend.params.timestep))
    substeps = backend.substeps
    t0 = time.perf_counter()
    for _ in range(n_settle):
        mujoco.mj_step(m, d)
    wall = time.perf_counter() - t0
    mujoco.mj_setState(m, d, rec.post_settle, rec.spec)
    t0 = time.perf_counter()
    for ctrl in rec.ctrls:
        d.ctrl[:] = ctrl
        for _ in range(substeps):
            mujoco.mj_step(m, d)
    wall += time.perf_counter() - t0
    return wall, d.qpos.copy(), n_settle + substeps * len(rec.ctrls)


def bench_closed_loop(budget: Budget) -> tuple[list[dict], dict[str, dict]]:
    """Closed loop (snake.run.simulate, MuJoCo backend) vs bare replay, interleaved per repeat."""
    setups = {}
    for name in CLOSED_LOOP_SCENARIOS:
        sc = get_scenario(name).replace(duration=budget.closed_loop_s)
        backend = make_backend("mujoco", sc)
        rec = ControlRecorder(backend)
        simulate(sc, rec, progress=False)  # untimed: warm-up and the ctrl sequence to replay
        setups[name] = (sc, backend, rec)
    cl = {n: [] for n in setups}
    bare = {n: [] for n in setups}
    exact = {n: True for n in setups}
    logs: dict[str, dict] = {}
    steps = {}
    for _ in range(budget.repeats):
        for name, (sc, backend, rec) in setups.items():
            t0 = time.perf_counter()
            log = simulate(sc, backend, progress=False)
            cl[name].append(time.perf_counter() - t0)
            wall, qpos, steps[name] = _bare_replay(backend, sc, rec)
            bare[name].append(wall)
            exact[name] = exact[name] and bool(np.array_equal(qpos, log["qpos"][-1]))
            logs[name] = {"t": log["t"], "qpos": log["qpos"], "model": backend.model}
    rows = []
    for name, (sc, backend, _) in setups.items():
        n_ctrl = sc.n_steps
        ratios = [a / b for a, b in zip(cl[name], bare[name], strict=True)]
        common = {"scenario": name, "law": sc.controller.law, "n_units": sc.geometry.n_units,
                  "simulated_s": sc.duration, "physics_steps": steps[name], "control_steps": n_ctrl,
                  "replay_exact": exact[name]}
        case = f"{name} ({sc.controller.law}, n={sc.geometry.n_units}, {sc.duration:g} s)"
        rows.append(make_row("closed_loop", case, "closed loop / bare mj_step", "x", ratios, **common))
        rows.append(make_row("closed_loop", case, "closed loop wall", "s", cl[name], **common))
        rows.append(make_row("closed_loop", case, "bare replay wall", "s", bare[name], **common))
        rows.append(make_row("closed_loop", case, "bare physics per control step", "us",
                             [1e6 * b / steps[name] * backend.substeps for b in bare[name]], **common))
        rows.append(make_row("closed_loop", case, "overhead per control step", "us",
                             [1e6 * (a - b) / n_ctrl for a, b in zip(cl[name], bare[name], strict=True)],
                             **common))
    return rows, logs
