"""Videos of a run: pose the MuJoCo model at each backend's logged state and hand the frames to snake.render.video.

* ``DIR/kinematic.mp4``: the model posed at the ideal state (qpos from the planar state by the chained
  decoupling, snake.model.pose), so both backends look alike; no physics is stepped.
* ``DIR/mujoco.mp4``: the logged MuJoCo qpos, with the ideal snake of the same instant as a ghost (by default
  its centre line on the ground, VideoOptions.ghost_style)
  (when the kinematic log exists) and the desired head path as a line on the ground.
Both carry a caption with scenario, backend and simulated time, and a note while the shape sits at the
geometry's collision-free bend limit (snake.model.bend_range) or past it (the ideal backend has no rings), or
while the limit-aware resolution (``--limits avoid``, docs/limits.md) holds joints inside it.
With ``VideoOptions(show_contacts=True)`` (CLI ``--show-contacts``) contacts between parts of the robot are
drawn with their forces.
"""

from __future__ import annotations

import math
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from snake.io.progress import Progress
from snake.model.bend_range import collision_free_range
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.model.pose import qpos_for_planar_state
from snake.render.figures import snake_polyline
from snake.render.video import (
    RenderStats,
    VideoOptions,
    frame_times,
    render_trajectory,
    sample_indices,
    save_preview_gif,
)
from snake.render.workers import run_in_processes

__all__ = ["planar_qpos", "render_run_video", "render_run_videos", "render_preview_gif", "limit_note", "LIMIT_NOTE_TOL"]

#: A joint counts as "at its limit" within this angle of the collision-free bend limit [rad] (1 deg: the soft
#: ring-ring contact lets the MuJoCo shape sit a fraction of a degree past the touch angle).
LIMIT_NOTE_TOL = math.radians(1.0)
#: llvmpipe threads per render process when the processes fill the cores (worker_env; docs/video.md)
RENDER_THREADS_PER_PROCESS = 1


def limit_note(phi: np.ndarray, bend_limit: float) -> str:
    """Caption note for the relative joint angles ``phi`` (n,) rad against ``bend_limit`` rad: '' when every
    |phi_i| is below bend_limit - LIMIT_NOTE_TOL, else the paper's joint number (1-based) of the largest
    |phi_i| with its angle, 'at' or 'past' the limit."""
    k = int(np.argmax(np.abs(phi)))
    a = abs(float(phi[k]))
    if a < bend_limit - LIMIT_NOTE_TOL:
        return ""
    where = "at" if a <= bend_limit + LIMIT_NOTE_TOL else "past"
    return f"joint {k + 1} {where} bend limit: {math.degrees(a):.0f} deg (limit {math.degrees(bend_limit):.0f})"


def resolution_note(held: int, bend_limit: float) -> str:
    """Caption note while the limit-aware resolution (controllers.limits, ``--limits avoid``) holds ``held``
    joints at their bound inside the range (bend_limit rad); '' when it holds none."""
    if held <= 0:
        return ""
    joints = "joint" if held == 1 else "joints"
    return f"limit-aware: {held} {joints} held inside the {math.degrees(bend_limit):.0f} deg bend"


def planar_qpos(model, params: ModelParams, log: dict[str, np.ndarray], indices: np.ndarray) -> np.ndarray:
    """qpos (len(indices), nq) of the model posed at the log's planar states (omega, phi, gamma).

    Relative angles beyond the decoupling's domain |phi| < pi/2 (the ideal model has no joint limits) are
    drawn at the limit (+-(pi/2 - 1e-6))."""
    limit = np.pi / 2 - 1e-6
    return np.array(
        [
            qpos_for_planar_state(
                model, params, log["omega"][k], np.clip(log["phi"][k], -limit, limit), log["gamma"][k]
            )
            for k in indices
        ]
    )


def _frame_inputs(
    backend: str, logs: dict[str, dict], *, scenario_name: str, params: ModelParams, options: VideoOptions
):
    """(model, times, qpos, ghost_qpos, ghost_xy, path_xy, caption) for the frames of ``options``' window: only
    the logged samples the frames show, plus the window's end so the frame count is ceil(window * fps)."""
    model, _ = build_model(params)
    log = logs[backend]
    times = log["t"]
    t0 = times[0] if options.t_start is None else options.t_start
    t1 = times[-1] if options.t_end is None else options.t_end
    end = int(sample_indices(times, np.array([t1]))[0])  # the same 1 ns tolerance as the frames
    idx = np.unique(np.append(sample_indices(times, frame_times(t0, t1, options.fps)), end))
    qpos = log["qpos"][idx] if backend == "mujoco" else planar_qpos(model, params, log, idx)
    ghost = ghost_xy = None
    if backend == "mujoco" and "kinematic" in logs and options.ghost_style != "none":
        kin = logs["kinematic"]
        at = np.minimum(idx, kin["t"].size - 1)
        if options.ghost_style == "solid":
            ghost = planar_qpos(model, params, kin, at)
        else:  # the ideal snake's centre line (head point, joints 1 .. n + 1) on the ground
            l = params.half_length
            ghost_xy = np.stack([snake_polyline(kin["omega"][k], kin["phi"][k], l) for k in at])

    bend_limit = collision_free_range(params).bend_limit
    phi = log["phi"][idx]
    held = log["limit_saturated"][idx] if "limit_saturated" in log else np.zeros(idx.size, dtype=np.int64)
    shown = times[idx]

    def caption(k: int, t: float) -> str:
        shown_ghost = "  (green: ideal)" if ghost is not None or ghost_xy is not None else ""
        text = f"{scenario_name}  {backend}{shown_ghost}  t = {t:5.2f} s"
        at = int(sample_indices(shown, np.array([t]))[0])
        note = limit_note(phi[at], bend_limit) or resolution_note(int(held[at]), bend_limit)
        return f"{text}  {note}" if note else text

    return model, times[idx], qpos, ghost, ghost_xy, log["omega_d"][:, :2], caption


def render_run_video(
    out_dir: str | os.PathLike,
    backend: str,
    logs: dict[str, dict],
    *,
    scenario_name: str,
    params: ModelParams,
    options: VideoOptions,
    progress: bool = True,
    on_progress: Callable[[int], None] | None = None,
) -> RenderStats:
    """Write DIR/<backend>.mp4 from ``logs[backend]`` (ghost from ``logs["kinematic"]`` for MuJoCo);
    on_progress(frames written) after each frame."""
    model, times, qpos, ghost, ghost_xy, path, caption = _frame_inputs(
        backend, logs, scenario_name=scenario_name, params=params, options=options
    )
    return render_trajectory(
        model,
        times,
        qpos,
        Path(out_dir) / f"{backend}.mp4",
        options,
        ghost_qpos=ghost,
        ghost_xy=ghost_xy,
        path_xy=path,
        caption=caption,
        progress=progress,
        on_progress=on_progress,
    )


def render_run_videos(
    out_dir: str | os.PathLike,
    backends: Sequence[str],
    logs: dict[str, dict],
    *,
    scenario_name: str,
    params: ModelParams,
    options: VideoOptions,
    progress: bool = True,
    workers: int | None = None,
) -> dict[str, RenderStats]:
    """Write DIR/<backend>.mp4 for each backend (:func:`render_run_video`), the videos at once in up to
    ``workers`` processes (default: one per video, at most os.cpu_count()): each process makes its own GL
    context and encoder, so two videos take the time of one on two cores (docs/video.md). A video's frames do
    not depend on which process draws it (the same inputs, the same pixels as a render in this process).
    Each process gets :func:`worker_env` (the software rasteriser's threads: the processes fill the cores).

    One progress bar counts the frames of all videos. When a video fails the others are stopped and the
    error is raised here; on an interrupt (Ctrl-C, SIGTERM) every process is stopped. Either way each
    process removes its temporary file, so no final path ever holds a partial video; a process that finished
    its video is never stopped (snake.render.workers). Returns {backend: RenderStats}."""
    backends = list(backends)
    workers = min(len(backends), workers or os.cpu_count() or 1)
    if workers <= 1:
        return {name: render_run_video(out_dir, name, logs, scenario_name=scenario_name, params=params,
                                       options=options, progress=progress) for name in backends}
    wanted = {name for name in backends} | ({"kinematic"} & set(logs))
    arrays = {name: logs[name] for name in wanted}  # the comparison and other results stay here
    total = sum(_frame_count(logs[name]["t"], options) for name in backends)
    jobs = [(out_dir, name, arrays, scenario_name, params, options) for name in backends]
    with Progress(total, f"render {', '.join(f'{n}.mp4' for n in backends)}", enabled=progress,
                  unit="frames") as bar:
        stats = run_in_processes(_video_job, jobs, names=[f"render {n}.mp4" for n in backends],
                                 env=worker_env(workers), on_progress=bar.update)
    return dict(zip(backends, stats, strict=True))


def worker_env(workers: int) -> dict[str, str]:
    """Environment of each of ``workers`` render processes: Mesa llvmpipe's rasteriser threads per process
    (``LP_NUM_THREADS``, by default one per core in every process) set to RENDER_THREADS_PER_PROCESS when
    the processes are at least as many as the cores, so they do not oversubscribe them (docs/video.md); a
    value the user set wins. The pixels do not depend on it."""
    if "LP_NUM_THREADS" in os.environ or workers < (os.cpu_count() or 1):
        return {}
    return {"LP_NUM_THREADS": str(RENDER_THREADS_PER_PROCESS)}


def _frame_count(times: np.ndarray, options: VideoOptions) -> int:
    t0 = times[0] if options.t_start is None else options.t_start
    t1 = times[-1] if options.t_end is None else options.t_end
    return len(frame_times(t0, t1, options.fps))


def _video_job(report: Callable[[int], None], out_dir, backend: str, logs: dict, scenario_name: str,
               params: ModelParams, options: VideoOptions) -> RenderStats:
    """One video in its own process (render_run_videos); report(frames written) after each frame."""
    return render_run_video(out_dir, backend, logs, scenario_name=scenario_name, params=params,
                            options=options, progress=False, on_progress=report)


def render_preview_gif(
    out_path: str | os.PathLike,
    logs: dict[str, dict],
    *,
    scenario_name: str,
    params: ModelParams,
    options: VideoOptions,
) -> RenderStats:
    """A small looping GIF of the MuJoCo run with the ideal ghost (for the README)."""
    model, times, qpos, ghost, ghost_xy, path, caption = _frame_inputs(
        "mujoco", logs, scenario_name=scenario_name, params=params, options=options
    )
    return save_preview_gif(
        model, times, qpos, out_path, options, ghost_qpos=ghost, ghost_xy=ghost_xy, path_xy=path,
        caption=caption,
    )
