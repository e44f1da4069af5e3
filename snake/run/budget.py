"""What a run will cost, estimated from its settings before anything runs or is written, and the limits it must
keep: the supported number of units per backend, physics steps, log memory, video frames and disk.

:func:`check_run` is called by :func:`snake.run.runner.run_scenario` after the other checks and before the output
directory is touched; a run over a limit is refused with one ValueError line giving the estimate, the limit and
the environment variable that raises it (:class:`Limits`, docs/robustness.md, "Resource bounds").
:func:`check_view` holds the live viewer (``python -m snake view``) to the units and steps before any window
opens; :func:`check_runs` holds many runs together (a sweep: snake.tools.sweep.check_sweep) to the same limits.

The estimates:

- control steps: duration / control_dt (the log has one sample more); the ideal backend takes one RK4 step
  (four law evaluations) per control step, the MuJoCo backend control_dt / timestep physics steps;
- log memory: the exact size of the arrays both loops preallocate, from the log schema (snake.io.log_schema):
  samples times the bytes of one sample, whose shapes depend on n, the motor count and MuJoCo's qpos size;
- video frames: ceil(window * fps) per backend (snake.render.video.frame_times);
- disk: the logs (written uncompressed), :data:`FIGURE_BYTES` per figure and :data:`VIDEO_BYTES_PER_PIXEL`
  per pixel of every video frame, against the free space of the file system that holds the output directory.
"""

from __future__ import annotations

import math
import os
import shutil
from collections.abc import Mapping, Sequence
from dataclasses import dataclass, field
from pathlib import Path

from snake.io.log_schema import COMMON, MUJOCO

__all__ = ["N_UNITS_RANGE", "Limits", "RunEstimate", "TotalEstimate", "check_sizes", "estimate_run", "check_run",
           "check_view", "check_runs", "disk_limit_of", "sample_bytes", "LIMIT_VARIABLES", "FIGURE_BYTES",
           "VIDEO_BYTES_PER_PIXEL", "MEMORY_SHARE"]

#: backend -> (fewest, most) units n it supports. Fewest: eq. (7) needs n >= 3 rows (controllers.base.Geometry).
#: Most on MuJoCo: 29, the collision bits of the self-collision model (snake.model.builder: units 29 apart
#: would share a bit and pass through each other). Most on the ideal backend: 100, the largest n tested
#: (tests/test_budget.py runs both ends of both ranges); eq. (6)-(7)'s solves grow as n^3.
N_UNITS_RANGE: dict[str, tuple[int, int]] = {"kinematic": (3, 100), "mujoco": (3, 29)}

#: the environment variable that sets each limit of :class:`Limits`
LIMIT_VARIABLES: dict[str, str] = {
    "max_steps": "OMNISNAKE_MAX_STEPS",
    "max_log_bytes": "OMNISNAKE_MAX_LOG_BYTES",
    "max_frames": "OMNISNAKE_MAX_FRAMES",
    "max_disk_bytes": "OMNISNAKE_MAX_DISK_BYTES",
}

MEMORY_SHARE = 0.5
"""Share of the machine's available memory the logs of one run may take by default (the rest is left for the
interpreter, MuJoCo, the figures and the comparison, which reads the logs back)."""

FIGURE_BYTES = 1_000_000
"""Bytes allowed per PNG figure on disk (the figures in renders/ are 0.1-0.2 MB)."""

VIDEO_BYTES_PER_PIXEL = 0.01
"""Bytes allowed per pixel of each video frame on disk: about 10x the 0.0011 B/px of the 640x480 videos measured in
docs/video.md (99 kB for 300 frames)."""

_DTYPE_BYTES = {"float64": 8, "int64": 8, "bool": 1}


def _available_memory() -> int:
    """Bytes of memory available to a new allocation (Linux MemAvailable, else free physical pages)."""
    try:
        with open("/proc/meminfo", encoding="ascii") as meminfo:
            for line in meminfo:
                if line.startswith("MemAvailable:"):
                    return int(line.split()[1]) * 1024
    except OSError:
        pass
    try:
        return os.sysconf("SC_AVPHYS_PAGES") * os.sysconf("SC_PAGE_SIZE")
    except (ValueError, OSError, AttributeError):
        return 2**63 - 1


def _free_disk(path: Path) -> int:
    """Free bytes on the file system that holds ``path`` (or its nearest existing parent)."""
    path = path.absolute()
    while not path.exists() and path != path.parent:
        path = path.parent
    try:
        return shutil.disk_usage(path).free
    except OSError:
        return 2**63 - 1


def _limit_from_env(name: str, default: float) -> float:
    variable = LIMIT_VARIABLES[name]
    text = os.environ.get(variable)
    if text is None or not text.strip():
        return default
    try:
        value = float(text)
    except ValueError:
        value = math.nan
    if not (math.isfinite(value) and value > 0):
        raise ValueError(f"{variable} = {text!r}: need a number > 0 (for example 1e9)")
    return value


@dataclass(frozen=True, kw_only=True)
class Limits:
    """What one run may take (each field's environment variable in :data:`LIMIT_VARIABLES` sets it).

    max_steps: steps per backend, > 0: MuJoCo physics steps, or the ideal backend's RK4 steps (default 1e8, about
        2.4 h at the 11,600 mj_step/s docs/bench.md measured for n = 6).
    max_log_bytes: bytes, > 0, of the logs held in memory (default :data:`MEMORY_SHARE` of the available memory).
    max_frames: video frames per video, > 0 (default 1e6: 9.3 h of video at 30 fps).
    max_disk_bytes: bytes, > 0, written under the output directory (default the free space of its file system).
    """

    max_steps: float = 1e8
    max_log_bytes: float = field(default_factory=lambda: MEMORY_SHARE * _available_memory())
    max_frames: float = 1e6
    max_disk_bytes: float | None = None  # None: the free space where the outputs go, looked up when checked

    def __post_init__(self) -> None:
        for name in ("max_steps", "max_log_bytes", "max_frames", "max_disk_bytes"):
            value = getattr(self, name)
            if value is None and name == "max_disk_bytes":
                continue
            if isinstance(value, bool) or not isinstance(value, (int, float)) or not (
                    math.isfinite(value) and value > 0):
                raise ValueError(f"Limits.{name} = {value!r}: need a finite number > 0")

    @classmethod
    def from_env(cls) -> Limits:
        """The defaults, each replaced by its environment variable where set (ValueError naming a bad one)."""
        return cls(
            max_steps=_limit_from_env("max_steps", cls.max_steps),
            max_log_bytes=_limit_from_env("max_log_bytes", MEMORY_SHARE * _available_memory()),
            max_frames=_limit_from_env("max_frames", cls.max_frames),
            max_disk_bytes=(_limit_from_env("max_disk_bytes", 1.0)
                            if os.environ.get(LIMIT_VARIABLES["max_disk_bytes"], "").strip() else None),
        )


def sample_bytes(backend: str, model) -> int:  # noqa: ANN001  (snake.model.params.ModelParams)
    """Bytes of one log sample of ``backend`` for the robot ``model``: the schema's fields at n units, n_motors
    motors (3n omni, n wheeled) and MuJoCo's qpos size nq (7 for the head's free joint, then per unit: the three
    joints and N rollers of an omni unit, the yaw joint and two wheels of a wheeled one)."""
    n = model.n_units
    wheeled = model.robot == "wheeled"
    sizes = {"3": 3, "2": 2, "n": n, "2n": 2 * n, "n_motors": n if wheeled else 3 * n,
             "nq": 7 + n * (3 if wheeled else 3 + model.n_rollers)}
    fields = COMMON + (MUJOCO if backend == "mujoco" else ())
    return sum(_DTYPE_BYTES[f.dtype] * math.prod(sizes[d] for d in f.shape) for f in fields)


@dataclass(frozen=True)
class RunEstimate:
    """A run's estimated cost (module docstring). control_steps: per backend; steps: backend -> physics steps
    (RK4 steps on the ideal backend); log_bytes: backend -> bytes of its log in memory; frames: frames per video
    (0 without video); disk_bytes: bytes written under the output directory."""

    control_steps: float
    steps: Mapping[str, float]
    log_bytes: Mapping[str, float]
    frames: float
    disk_bytes: float


def check_sizes(n_units: int, backends: Sequence[str]) -> None:
    """ValueError (one line) unless every backend in ``backends`` supports n_units (:data:`N_UNITS_RANGE`)."""
    for name in backends:
        low, high = N_UNITS_RANGE[name]
        if not low <= n_units <= high:
            raise ValueError(f"n_units = {n_units} is outside the range the {name} backend supports: "
                             f"{low}..{high} units")


def _video_frames(scenario, video) -> float:  # noqa: ANN001
    """Frames of each video (snake.render.video.frame_times) and ValueError where the window is not in the run."""
    if video is None:
        return 0.0
    t0 = 0.0 if video.t_start is None else video.t_start
    t1 = scenario.duration if video.t_end is None else video.t_end
    if not (0.0 <= t0 < t1 <= scenario.duration):
        raise ValueError(f"video window t_start = {t0:g} s .. t_end = {t1:g} s (--t-start, --t-end) must lie in "
                         f"the run: 0 <= t_start < t_end <= duration = {scenario.duration:g} s")
    return max(1.0, math.ceil((t1 - t0) * video.fps))


def estimate_run(scenario, backends: Sequence[str], model, video=None) -> RunEstimate:  # noqa: ANN001
    """The :class:`RunEstimate` of ``scenario`` on ``backends`` with the MuJoCo robot ``model`` (ModelParams)
    and ``video`` (snake.render.video.VideoOptions or None). Floats throughout: a duration of 1e300 s gives
    estimates of inf rather than an overflow."""
    control_steps = scenario.duration / scenario.control_dt
    samples = control_steps + 1.0
    steps = {name: control_steps * (scenario.control_dt / model.timestep if name == "mujoco" else 1.0)
             for name in backends}
    log_bytes = {name: samples * sample_bytes(name, model) for name in backends}
    frames = _video_frames(scenario, video)
    figures = len(backends) + (1 if {"kinematic", "mujoco"} <= set(backends) else 0)
    video_bytes = 0.0 if video is None else frames * video.width * video.height * VIDEO_BYTES_PER_PIXEL
    disk = sum(log_bytes.values()) + figures * FIGURE_BYTES + len(backends) * video_bytes
    return RunEstimate(control_steps=control_steps, steps=steps, log_bytes=log_bytes, frames=frames,
                       disk_bytes=disk)


def _raise_it(name: str) -> str:
    return f"set {LIMIT_VARIABLES[name]} to raise it"


def _bytes(x: float) -> str:
    return f"{x / 1e9:.3g} GB" if x >= 1e8 else f"{x / 1e6:.3g} MB"


def _check_steps(where: str, span: str, control_dt: float, steps: Mapping[str, float], model,  # noqa: ANN001
                 limits: Limits) -> None:
    """ValueError (one line: estimate, how it comes about, limit) where a backend's steps exceed max_steps;
    ``span``: the simulated time they cover, as the message names it ("duration 60 s")."""
    for name, count in steps.items():
        if not count <= limits.max_steps:
            how = (f"{span} / timestep {model.timestep:g} s" if name == "mujoco"
                   else f"{span} / control_dt {control_dt:g} s")
            kind = "physics steps" if name == "mujoco" else "control steps"
            raise ValueError(f"{where} on {name} needs {count:.3g} {kind} ({how}), more than the limit "
                             f"{limits.max_steps:.3g}; {_raise_it('max_steps')}")


def check_run(scenario, backends: Sequence[str], model, video=None, out_dir=None,  # noqa: ANN001
              limits: Limits | None = None) -> RunEstimate:
    """Refuse (ValueError, one line with the estimate and the limit) a run of ``scenario`` on ``backends`` that
    exceeds the supported units or a :class:`Limits` (default :meth:`Limits.from_env`); the estimate otherwise.
    ``out_dir``: where the outputs go (its file system's free space is the default disk limit)."""
    check_sizes(scenario.geometry.n_units, backends)
    limits = limits or Limits.from_env()
    est = estimate_run(scenario, backends, model, video)
    where = scenario.name
    _check_steps(where, f"duration {scenario.duration:g} s", scenario.control_dt, est.steps, model, limits)
    memory = sum(est.log_bytes.values())
    if not memory <= limits.max_log_bytes:
        raise ValueError(f"{where} needs {_bytes(memory)} of memory for its logs ({est.control_steps + 1:.3g} "
                         f"samples on {', '.join(backends)}), more than the limit {_bytes(limits.max_log_bytes)}; "
                         f"{_raise_it('max_log_bytes')} (bytes)")
    if video is not None and not est.frames <= limits.max_frames:
        raise ValueError(f"{where} needs {est.frames:.3g} video frames per backend ({video.fps:g} fps), more than "
                         f"the limit {limits.max_frames:.3g}; pass --no-video, a shorter --t-start/--t-end window, "
                         f"or {_raise_it('max_frames')}")
    disk_limit, source = disk_limit_of(limits, out_dir)
    if not est.disk_bytes <= disk_limit:
        raise ValueError(f"{where} needs about {_bytes(est.disk_bytes)} of disk, more than the limit "
                         f"{_bytes(disk_limit)} ({source}); free space, or {_raise_it('max_disk_bytes')} (bytes)")
    return est


def disk_limit_of(limits: Limits, out_dir=None) -> tuple[float, str]:  # noqa: ANN001
    """(bytes that may be written under ``out_dir``, where that limit comes from): max_disk_bytes where set,
    else the free space of the file system that holds ``out_dir`` (inf without one)."""
    if limits.max_disk_bytes is not None:
        return limits.max_disk_bytes, LIMIT_VARIABLES["max_disk_bytes"]
    return (_free_disk(Path(out_dir)) if out_dir is not None else math.inf,
            "the free space where the output directory is")


def check_view(scenario, model, *, ghost: bool = True, seconds: float | None = None,  # noqa: ANN001
               episodes: int = 1, what: str = "view", duration_name: str = "duration",
               limits: Limits | None = None) -> dict[str, float]:
    """Refuse (ValueError, one line) a live view (snake.run.live.LiveRun) of ``scenario`` on the MuJoCo robot
    ``model`` that exceeds the supported units or the step limit; {backend: steps} otherwise.

    The view steps MuJoCo (and the ideal backend as a ghost, when ``ghost``) over min(duration, ``seconds``) s,
    seconds the viewer's --seconds [s] or None (the whole scenario), ``episodes`` (>= 1) times (env-view
    --headless); a restart repeats that, paced by the user. A view writes nothing and logs nothing, so the log,
    frame and disk limits do not apply. ``what`` names the command in the message ("view", "env-view"), and
    ``duration_name`` the scenario's duration (env-view: "--time-limit", which sets it)."""
    backends = ["mujoco", "kinematic"] if ghost else ["mujoco"]
    check_sizes(scenario.geometry.n_units, backends)
    limits = limits or Limits.from_env()
    if seconds is None or seconds >= scenario.duration:
        window, span = scenario.duration, f"{duration_name} {scenario.duration:g} s"
    else:
        window, span = seconds, f"--seconds {seconds:g} s"
    if episodes > 1:
        span = f"{episodes} episodes x {span}"
    control_steps = episodes * window / scenario.control_dt
    steps = {name: control_steps * (scenario.control_dt / model.timestep if name == "mujoco" else 1.0)
             for name in backends}
    _check_steps(f"{scenario.name} {what}", span, scenario.control_dt, steps, model, limits)
    return steps


@dataclass(frozen=True)
class TotalEstimate:
    """The cost of many runs together (a sweep): runs: how many; steps: all their steps, MuJoCo physics steps
    and ideal RK4 steps added; log_bytes: all their logs, bytes (each run holds its own in memory, then writes
    it); concurrent: runs at once (0: not known here, memory not checked as a whole); concurrent_log_bytes:
    bytes of the ``concurrent`` largest logs, the memory they may hold at once; disk_bytes: bytes written, the
    runs' outputs plus the extra of :func:`check_runs`."""

    runs: int
    steps: float
    log_bytes: float
    concurrent: int
    concurrent_log_bytes: float
    disk_bytes: float


def check_runs(where: str, estimates: Sequence[RunEstimate], *, concurrent: int = 0, out_dir=None,  # noqa: ANN001
               extra_disk_bytes: float = 0.0, fewer: str = "run fewer at once",
               limits: Limits | None = None) -> TotalEstimate:
    """Refuse (ValueError, one line with the estimate and the limit) runs whose :func:`estimate_run`s
    ``estimates`` together exceed a :class:`Limits` (default :meth:`Limits.from_env`): all their steps against
    max_steps, the logs of the ``concurrent`` (>= 0; 0: unknown, not checked) largest against max_log_bytes,
    their disk plus ``extra_disk_bytes`` [B] against max_disk_bytes (default: the free space where ``out_dir``
    is). ``where`` names them in the message ("sweep fig9 (12 points)"), ``fewer`` says how to run fewer at once
    (said where more than one run at a time is too many).
    The :class:`TotalEstimate` otherwise."""
    limits = limits or Limits.from_env()
    logs = sorted((sum(e.log_bytes.values()) for e in estimates), reverse=True)
    total = TotalEstimate(
        runs=len(estimates),
        steps=sum(sum(e.steps.values()) for e in estimates),
        log_bytes=sum(logs),
        concurrent=min(concurrent, len(estimates)),
        concurrent_log_bytes=sum(logs[:concurrent]),
        disk_bytes=sum(e.disk_bytes for e in estimates) + extra_disk_bytes,
    )
    if not total.steps <= limits.max_steps:
        raise ValueError(f"{where} needs {total.steps:.3g} steps in all (MuJoCo physics steps and ideal RK4 steps "
                         f"of every run added), more than the limit {limits.max_steps:.3g}; "
                         f"{_raise_it('max_steps')}")
    if total.concurrent and not total.concurrent_log_bytes <= limits.max_log_bytes:
        raise ValueError(f"{where} needs {_bytes(total.concurrent_log_bytes)} of memory for the logs of the "
                         f"{total.concurrent} runs at once, more than the limit {_bytes(limits.max_log_bytes)}; "
                         f"{fewer + ', or ' if fewer and total.concurrent > 1 else ''}"
                         f"{_raise_it('max_log_bytes')} (bytes)")
    disk_limit, source = disk_limit_of(limits, out_dir)
    if not total.disk_bytes <= disk_limit:
        raise ValueError(f"{where} needs about {_bytes(total.disk_bytes)} of disk in all, more than the limit "
                         f"{_bytes(disk_limit)} ({source}); free space, or {_raise_it('max_disk_bytes')} (bytes)")
    return total
