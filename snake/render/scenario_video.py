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
import multiprocessing
import multiprocessing.connection
import os
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from snake.io import interrupt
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

__all__ = ["planar_qpos", "render_run_video", "render_run_videos", "render_preview_gif", "limit_note", "LIMIT_NOTE_TOL"]

#: A joint counts as "at its limit" within this angle of the collision-free bend limit [rad] (1 deg: the soft
#: ring-ring contact lets the MuJoCo shape sit a fraction of a degree past the touch angle).
LIMIT_NOTE_TOL = math.radians(1.0)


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

    One progress bar counts the frames of all videos. When a video fails the others are stopped and the
    error is raised here; on an interrupt (Ctrl-C, SIGTERM) every process is stopped. Either way each
    process removes its temporary file, so no final path ever holds a partial video.
    Returns {backend: RenderStats}."""
    backends = list(backends)
    workers = min(len(backends), workers or os.cpu_count() or 1)
    if workers <= 1:
        return {name: render_run_video(out_dir, name, logs, scenario_name=scenario_name, params=params,
                                       options=options, progress=progress) for name in backends}
    wanted = {name for name in backends} | ({"kinematic"} & set(logs))
    arrays = {name: logs[name] for name in wanted}  # the comparison and other results stay here
    totals = [_frame_count(logs[name]["t"], options) for name in backends]
    ctx = multiprocessing.get_context("spawn")  # a fresh interpreter: no GL, thread or lock state inherited
    done = ctx.Array("q", len(backends), lock=False)
    jobs = []
    for slot, name in enumerate(backends):
        receive, send = ctx.Pipe(duplex=False)
        proc = ctx.Process(target=_video_process, name=f"render {name}", daemon=True,
                           args=(send, done, slot, out_dir, name, arrays, scenario_name, params, options))
        jobs.append((name, proc, receive))
    stats: dict[str, RenderStats] = {}
    try:
        for _, proc, _ in jobs:
            proc.start()
        waiting = {receive: name for name, _, receive in jobs}
        with Progress(sum(totals), f"render {', '.join(f'{n}.mp4' for n in backends)}", enabled=progress,
                      unit="frames") as bar:
            while waiting:
                for ready in multiprocessing.connection.wait(list(waiting), timeout=0.2):
                    name = waiting.pop(ready)
                    try:
                        kind, value = ready.recv()
                    except EOFError:
                        kind, value = "error", RuntimeError(f"the process rendering {name}.mp4 died")
                    if kind == "error":
                        raise value
                    stats[name] = value
                bar.update(sum(done[:]))
    finally:
        for _, proc, _ in jobs:
            if proc.is_alive():
                proc.terminate()  # SIGTERM: its KeyboardInterrupt removes its temporary file
        for _, proc, receive in jobs:
            if proc.pid is not None:
                proc.join()
            receive.close()
    return {name: stats[name] for name in backends}


def _frame_count(times: np.ndarray, options: VideoOptions) -> int:
    t0 = times[0] if options.t_start is None else options.t_start
    t1 = times[-1] if options.t_end is None else options.t_end
    return len(frame_times(t0, t1, options.fps))


def _video_process(send, done, slot: int, out_dir, backend: str, logs: dict, scenario_name: str,
                   params: ModelParams, options: VideoOptions) -> None:
    """One video in its own process (render_run_videos): frames written go to ``done[slot]``, the
    RenderStats or the error down ``send``."""
    interrupt.install_sigterm_handler()

    def count(frames: int) -> None:
        done[slot] = frames

    try:
        stats = render_run_video(out_dir, backend, logs, scenario_name=scenario_name, params=params,
                                 options=options, progress=False, on_progress=count)
        send.send(("ok", stats))
    except BaseException as exc:  # KeyboardInterrupt too: the parent stopped us, or the user did
        try:
            send.send(("error", exc))
        except Exception:  # an exception that does not pickle
            send.send(("error", RuntimeError(f"{backend}.mp4: {type(exc).__name__}: {exc}")))
        if not isinstance(exc, Exception):
            raise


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
