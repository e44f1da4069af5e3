"""Section ``cli``: the closed loop end to end through ``python -m snake run`` in new processes, against a bare
replay of the very physics steps (states and ctrl) the timed runs took."""

from __future__ import annotations

import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import mujoco
import numpy as np

from snake.io.cpu import children_cpu_s
from snake.run.pipeline import CommandPipeline, PipelineSettings
from snake.run.runner import make_backend, model_params_for
from snake.run.simulate import simulate
from snake.scenarios import get_scenario
from snake.tools.bench.budget import Budget
from snake.tools.bench.closed_loop import ControlRecorder
from snake.tools.bench.rows import make_row

__all__ = ["CLI_SCENARIO", "ReplaySegment", "bench_cli_end_to_end"]

CLI_SCENARIO = "fig9"


def _cli_run(duration: float) -> tuple[float, float, np.ndarray]:
    """(wall s, CPU s (user + sys), the log's last qpos) of `python -m snake run fig9 --backend mujoco --no-video
    --duration DURATION` in a new process."""
    with tempfile.TemporaryDirectory() as out:
        cmd = [sys.executable, "-m", "snake", "run", CLI_SCENARIO, "--backend", "mujoco", "--no-video",
               "--duration", f"{duration:g}", "--out", out, "--quiet", "--force"]
        cpu0, t0 = children_cpu_s(), time.perf_counter()
        subprocess.run(cmd, check=True, capture_output=True, timeout=900)
        wall, cpu = time.perf_counter() - t0, children_cpu_s() - cpu0
        with np.load(Path(out) / "mujoco.npz") as log:
            return wall, cpu, log["qpos"][-1].copy()


class ReplaySegment:
    """Bare mj_step of control steps short / dt .. long / dt of the CLI's run (fig9 on MuJoCo with the run's
    model, settings and pipeline, as snake.run.runner.run_scenario builds them; a run is deterministic, so this
    process's run visits the CLI's states bit for bit, which the caller checks on the final qpos): the state
    after short / dt control steps, then the recorded ctrl of each later step held over its physics steps, as
    the backend steps them. Recorded once at construction; :meth:`time_once` replays it."""

    def __init__(self, short: float, long: float) -> None:
        sc = get_scenario(CLI_SCENARIO).replace(duration=long)
        model = model_params_for(sc)
        k_short = int(round(short / sc.control_dt))
        rec = ControlRecorder(make_backend("mujoco", sc, model), keep_after=k_short)
        simulate(sc, rec, pipeline=CommandPipeline(PipelineSettings(), model, sc.control_dt), progress=False)
        self._model = rec.inner.model
        self._data = mujoco.MjData(self._model)
        self._substeps = rec.inner.substeps
        self._state, self._spec = rec.kept, rec.spec
        self._ctrls = rec.ctrls[k_short:]
        self.steps = len(self._ctrls)
        """control steps replayed"""

    def time_once(self) -> tuple[float, float, np.ndarray]:
        """(wall s, CPU s of one replay, its final qpos)."""
        m, d, substeps = self._model, self._data, self._substeps
        mujoco.mj_setState(m, d, self._state, self._spec)
        cpu0, t0 = time.process_time(), time.perf_counter()
        for ctrl in self._ctrls:
            d.ctrl[:] = ctrl
            mujoco.mj_step(m, d, nstep=substeps)
        wall, cpu = time.perf_counter() - t0, time.process_time() - cpu0
        return wall, cpu, d.qpos.copy()


def bench_cli_end_to_end(budget: Budget) -> tuple[list[dict], float | None]:
    """The closed loop end to end through the CLI by the difference method: the wall time of the extra simulated
    seconds of a long `run fig9 --backend mujoco --no-video` over a short one (start-up, settle, compile-cache
    loads and the fixed part of the output cancel; what is left is the loop's per-step cost, its log rows and the
    longer figure), against a bare replay of the same physics steps of that run (:class:`ReplaySegment`: the
    states and ctrl the long run visited between the two durations, checked to the bit on the final qpos of
    the CLI's own log).

    Returns (rows, end to end / replayed physics), the ratio None where the section is skipped."""
    if budget.cli_repeats == 0:
        return [], None
    short, long = budget.cli_s
    _cli_run(0.1)  # untimed: the JIT cache and the OS file cache warm, as for every later run
    replay = ReplaySegment(short, long)
    replay.time_once()  # untimed: the replay's first pass warms the model's memory as the CLI's runs do theirs
    walls: dict[float, list[float]] = {short: [], long: []}
    cpus: dict[float, list[float]] = {short: [], long: []}
    bare: list[float] = []
    bare_cpu: list[float] = []
    final = qpos = None
    for _ in range(budget.cli_repeats):  # interleaved: short, long, replay, so the machine's drift hits all three
        for d in (short, long):
            wall, cpu, last = _cli_run(d)
            walls[d].append(wall)
            cpus[d].append(cpu)
            if d == long:
                final = last
        wall, cpu, qpos = replay.time_once()
        bare.append(wall)
        bare_cpu.append(cpu)
    steps = replay.steps
    # medians first: a start-up that happens to be slow in one process must not make a pair's difference < 0
    extra = statistics.median(walls[long]) - statistics.median(walls[short])
    extra_cpu = statistics.median(cpus[long]) - statistics.median(cpus[short])
    replayed = statistics.median(bare)
    case = f"{CLI_SCENARIO} mujoco, {long:g} s - {short:g} s through `python -m snake run --no-video`"
    common = {"control_steps": steps, "replay_exact": bool(final is not None and np.array_equal(qpos, final))}
    rows = [make_row("cli", case, "short run, wall", "s", walls[short], **common),
            make_row("cli", case, "long run, wall", "s", walls[long], **common),
            make_row("cli", case, "extra simulated time, wall", "s", [extra], **common),
            make_row("cli", case, "bare replay of the same steps (states and ctrl)", "s", bare, **common),
            make_row("cli", case, "end to end / replayed physics", "x", [extra / b for b in bare], **common),
            make_row("cli", case, "the same in CPU time (user + sys)", "x", [extra_cpu / b for b in bare_cpu],
                     **common),
            make_row("cli", case, "ours per control step", "us", [1e6 * (extra - replayed) / steps], **common)]
    return rows, extra / replayed
