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

import dataclasses
import functools
import math
import os
import shutil
import tempfile
import time
from collections.abc import Callable, Sequence
from pathlib import Path

import numpy as np

from snake.io.progress import Progress
from snake.model.bend_range import collision_free_range
from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.core.kinematics import snake_polyline
from snake.model.pose import qpos_for_planar_state
from snake.render.video import (
    RenderStats,
    VideoOptions,
    concat_videos,
    frame_times,
    render_trajectory,
    sample_indices,
    save_preview_gif,
)
from snake.render.workers import WorkerPool

__all__ = ["planar_qpos", "video_payload", "render_segment", "RunVideos", "render_run_video", "render_run_videos",
           "render_preview_gif", "limit_note", "LIMIT_NOTE_TOL", "SEGMENT_FRAMES"]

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


#: Frames per segment of a run's video: each segment is rendered and encoded by itself (in whichever process is
#: free) and the segments are joined without re-encoding (snake.render.video.concat_videos). Fixed, so a video's
#: bytes do not depend on how many processes drew it. 450 frames (15 s at 30 fps): a segment costs ~0.6 s of
#: start-up (GL context, renderer, encoder), and the main job's two 1800-frame videos make 8 segments, 4 rounds
#: of 2 on 2 cores (docs/video.md).
SEGMENT_FRAMES = 450

_VIDEO_FIELDS = {"mujoco": ("t", "qpos", "phi", "limit_saturated"),
                 "kinematic": ("t", "omega", "phi", "gamma", "limit_saturated")}
_GHOST_FIELDS = ("t", "omega", "phi")


def _window(log: dict, options: VideoOptions) -> tuple[float, float]:
    times = log["t"]
    return (float(times[0]) if options.t_start is None else float(options.t_start),
            float(times[-1]) if options.t_end is None else float(options.t_end))


def video_payload(backend: str, logs: dict[str, dict], options: VideoOptions,
                  frames: range | None = None) -> dict[str, dict]:
    """The part of ``logs`` that frames ``frames`` (None: all) of ``backend``'s video show: the fields the video
    draws, at the logged samples those frames show (plus the window's first and last, so the window stays inside
    the samples), and for the MuJoCo video the ideal log at the same sample numbers (its ghost); the desired path
    (``omega_d``) whole. Drawing the frames from the payload gives the pixels drawing them from the logs gives:
    what a render process is sent instead of the whole logs."""
    log = logs[backend]
    times = log["t"]
    t0, t1 = _window(log, options)
    idx = sample_indices(times, frame_times(t0, t1, options.fps))
    frames = range(idx.size) if frames is None else frames
    end = int(sample_indices(times, np.array([t1]))[0])  # the same 1 ns tolerance as the frames
    need = np.unique(np.concatenate([idx[:1], idx[frames.start:frames.stop], [end]]))
    out = {backend: {f: log[f][need] for f in _VIDEO_FIELDS.get(backend, ()) if f in log}}
    out[backend]["omega_d"] = log["omega_d"]
    if backend == "mujoco" and "kinematic" in logs and options.ghost_style != "none":
        kin = logs["kinematic"]
        out["kinematic"] = {f: kin[f][np.minimum(need, kin["t"].size - 1)] for f in _GHOST_FIELDS}
    return out


@functools.lru_cache(maxsize=4)
def _model(params: ModelParams):
    """The MuJoCo model of ``params`` (built once per process: a render process draws many segments)."""
    return build_model(params)[0]


def _frame_inputs(
    backend: str, logs: dict[str, dict], *, scenario_name: str, params: ModelParams, options: VideoOptions,
    frames: range | None = None,
):
    """(model, times, qpos, ghost_qpos, ghost_xy, path_xy, caption, options) for frames ``frames`` (None: all)
    of ``options``' window: only the logged samples those frames show (:func:`video_payload`), and options
    with the window made explicit (so a segment's frames are numbered as in the whole video)."""
    model = _model(params)
    t0, t1 = _window(logs[backend], options)
    options = dataclasses.replace(options, t_start=t0, t_end=t1)
    logs = video_payload(backend, logs, options, frames)
    log = logs[backend]
    times = log["t"]
    idx = np.arange(times.size)
    qpos = log["qpos"] if backend == "mujoco" else planar_qpos(model, params, log, idx)
    ghost = ghost_xy = None
    if backend == "mujoco" and "kinematic" in logs:
        kin = logs["kinematic"]
        if options.ghost_style == "solid":
            ghost = planar_qpos(model, params, kin, idx)
        else:  # the ideal snake's centre line (head point, joints 1 .. n + 1) on the ground
            l = params.half_length
            ghost_xy = np.stack([snake_polyline(kin["omega"][k], kin["phi"][k], l) for k in idx])

    bend_limit = collision_free_range(params).bend_limit
    phi = log["phi"]
    held = log["limit_saturated"] if "limit_saturated" in log else np.zeros(times.size, dtype=np.int64)

    def caption(k: int, t: float) -> str:
        shown_ghost = "  (green: ideal)" if ghost is not None or ghost_xy is not None else ""
        text = f"{scenario_name}  {backend}{shown_ghost}  t = {t:5.2f} s"
        at = int(sample_indices(times, np.array([t]))[0])
        note = limit_note(phi[at], bend_limit) or resolution_note(int(held[at]), bend_limit)
        return f"{text}  {note}" if note else text

    return model, times, qpos, ghost, ghost_xy, log["omega_d"][:, :2], caption, options


def _segments(n_frames: int) -> list[range]:
    """The window's frames in segments of SEGMENT_FRAMES (the last one shorter)."""
    return [range(a, min(a + SEGMENT_FRAMES, n_frames)) for a in range(0, n_frames, SEGMENT_FRAMES)]


def _frame_count(log: dict, options: VideoOptions) -> int:
    return len(frame_times(*_window(log, options), options.fps))


def render_segment(
    path: str | os.PathLike,
    backend: str,
    logs: dict[str, dict],
    frames: range,
    *,
    scenario_name: str,
    params: ModelParams,
    options: VideoOptions,
    on_progress: Callable[[int], None] | None = None,
) -> RenderStats:
    """Frames ``frames`` of ``backend``'s video (ghost from ``logs["kinematic"]`` for MuJoCo) as an MP4 at
    ``path``: one segment, for :func:`snake.render.video.concat_videos`; on_progress(frames written)."""
    model, times, qpos, ghost, ghost_xy, path_xy, caption, options = _frame_inputs(
        backend, logs, scenario_name=scenario_name, params=params, options=options, frames=frames
    )
    return render_trajectory(model, times, qpos, path, options, ghost_qpos=ghost, ghost_xy=ghost_xy,
                             path_xy=path_xy, caption=caption, progress=False, on_progress=on_progress,
                             frames=frames)


def _segment_job(report: Callable[[int], None], path, backend: str, logs: dict, frames: range,
                 scenario_name: str, params: ModelParams, options: VideoOptions) -> RenderStats:
    """One segment in a render process (RunVideos); report(frames written) after each frame."""
    return render_segment(path, backend, logs, frames, scenario_name=scenario_name, params=params,
                          options=options, on_progress=report)


class RunVideos:
    """The videos of a run, DIR/<backend>.mp4, rendered while the run goes on; a context manager.

    Each video is cut into segments of SEGMENT_FRAMES frames; the segments go to a pool of ``workers``
    render processes (default os.cpu_count(); snake.render.workers) as soon as their logs exist
    (:meth:`submit_ready`), so the ideal video renders while MuJoCo simulates and both cores stay busy to the
    end; :meth:`finish` waits for them and joins each video's segments without re-encoding. Each process makes
    its own GL context and encoder and gets :func:`worker_env`. With ``workers=1`` the segments are drawn in
    this process, one after the other, when finish is called. The segments do not depend on the number of
    processes or on which process draws them, so neither does a video's file, byte for byte.

    Segments are written into a hidden folder in DIR (``.videos-XXXX``), removed on the way out whatever
    happens; a final path only ever holds a whole video (written atomically). When a segment fails the other
    processes are stopped and the error is raised; on an interrupt (Ctrl-C, SIGTERM) every process is
    stopped and removes its temporary file; a process that finished its segment is never stopped.

    >>> with RunVideos(out, ["kinematic", "mujoco"], scenario_name="fig9", params=p, options=o) as videos:
    ...     videos.submit_ready({"kinematic": kin_log})              # doctest: +SKIP
    ...     videos.submit_ready({"kinematic": kin_log, "mujoco": mj_log})
    ...     stats = videos.finish()                                   # {backend: RenderStats}
    """

    def __init__(self, out_dir: str | os.PathLike, backends: Sequence[str], *, scenario_name: str,
                 params: ModelParams, options: VideoOptions, progress: bool = True,
                 workers: int | None = None) -> None:
        self.out_dir = Path(out_dir)
        self.backends = list(backends)
        self.scenario_name, self.params, self.options, self.progress = scenario_name, params, options, progress
        self.workers = max(1, workers or os.cpu_count() or 1)
        self._videos: dict[str, tuple[list[int], list[Path], int, float]] = {}  # slots, parts, frames, t0
        self._serial: list[tuple] = []
        self.out_dir.mkdir(parents=True, exist_ok=True)  # a new DIR is made, as a run's output folder is
        self._tmp = Path(tempfile.mkdtemp(prefix=".videos-", dir=self.out_dir))
        try:
            self._pool = WorkerPool(self.workers, env=worker_env(self.workers)) if self.workers > 1 else None
        except BaseException:  # no context manager yet to clean up after us
            shutil.rmtree(self._tmp, ignore_errors=True)
            raise

    def __enter__(self) -> RunVideos:
        return self

    def __exit__(self, exc_type, exc, tb) -> None:
        try:
            if self._pool is not None:
                self._pool.close(graceful=exc_type is None)
        finally:
            shutil.rmtree(self._tmp, ignore_errors=True)

    def _needs(self, backend: str) -> set[str]:
        """Logs the video of ``backend`` draws from: its own, and the ideal one for MuJoCo's ghost when the run
        has it."""
        ghost = backend == "mujoco" and self.options.ghost_style != "none"
        return {backend} | ({"kinematic"} & set(self.backends) if ghost else set())

    def submit_ready(self, logs: dict[str, dict]) -> list[str]:
        """Hand every video whose logs are all in ``logs`` and that was not handed in yet to the render
        processes; returns their backends."""
        ready = [b for b in self.backends if b not in self._videos and self._needs(b) <= set(logs)]
        for backend in ready:
            slots, parts = [], []
            n_frames = _frame_count(logs[backend], self.options)
            for k, frames in enumerate(_segments(n_frames)):
                part = self._tmp / f"{backend}-{k:04d}.mp4"
                args = (part, backend, video_payload(backend, logs, self.options, frames), frames,
                        self.scenario_name, self.params, self.options)
                if self._pool is None:
                    self._serial.append(args)
                    slots.append(len(self._serial) - 1)
                else:
                    slots.append(self._pool.submit(_segment_job, args, name=f"{backend}.mp4 frames "
                                                   f"{frames.start}-{frames.stop - 1}"))
                parts.append(part)
            self._videos[backend] = (slots, parts, n_frames, time.perf_counter())
        return ready

    def finish(self) -> dict[str, RenderStats]:
        """Wait for every video handed in (one progress bar over all their frames), join each one's segments
        into DIR/<backend>.mp4; {backend: RenderStats} with the segments' times summed, wall_s from the
        video's hand-in to its file."""
        missing = [b for b in self.backends if b not in self._videos]
        if missing:
            raise ValueError(f"RunVideos.finish: no logs were handed in for {', '.join(missing)}")
        total = sum(frames for _, _, frames, _ in self._videos.values())
        names = ", ".join(f"{b}.mp4" for b in self._videos)
        with Progress(total, f"render {names}", enabled=self.progress, unit="frames") as bar:
            if self._pool is not None:
                results = self._pool.gather(on_progress=bar.update)
            else:
                results, done = [], 0
                for args in self._serial:
                    results.append(_segment_job(lambda n, base=done: bar.update(base + n), *args))
                    done += results[-1].frames
        out = {}
        for backend, (slots, parts, n_frames, t0) in self._videos.items():
            stats = [results[s] for s in slots]
            path = self.out_dir / f"{backend}.mp4"
            size = concat_videos(parts, path)
            out[backend] = RenderStats(
                path=path, frames=n_frames, width=self.options.width, height=self.options.height,
                render_s=sum(x.render_s for x in stats), encode_s=sum(x.encode_s for x in stats),
                encoder_cpu_s=sum(x.encoder_cpu_s for x in stats), wall_s=time.perf_counter() - t0,
                file_bytes=size)
        return out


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
    """Write DIR/<backend>.mp4 for each backend from finished logs (ghost from ``logs["kinematic"]`` for
    MuJoCo): :class:`RunVideos` with every log at once. Returns {backend: RenderStats}."""
    with RunVideos(out_dir, backends, scenario_name=scenario_name, params=params, options=options,
                   progress=progress, workers=workers) as videos:
        videos.submit_ready(logs)
        return videos.finish()


def render_run_video(out_dir: str | os.PathLike, backend: str, logs: dict[str, dict], *, scenario_name: str,
                     params: ModelParams, options: VideoOptions, progress: bool = True) -> RenderStats:
    """Write DIR/<backend>.mp4 from ``logs[backend]`` (:func:`render_run_videos` of one backend)."""
    return render_run_videos(out_dir, [backend], logs, scenario_name=scenario_name, params=params,
                             options=options, progress=progress)[backend]


def worker_env(workers: int) -> dict[str, str]:
    """Environment of each of ``workers`` render processes: Mesa llvmpipe's rasteriser threads per process
    (``LP_NUM_THREADS``, by default one per core in every process) set to RENDER_THREADS_PER_PROCESS when
    the processes are at least as many as the cores, so they do not oversubscribe them (docs/video.md); a
    value the user set wins. The pixels do not depend on it."""
    if "LP_NUM_THREADS" in os.environ or workers < (os.cpu_count() or 1):
        return {}
    return {"LP_NUM_THREADS": str(RENDER_THREADS_PER_PROCESS)}


def render_preview_gif(
    out_path: str | os.PathLike,
    logs: dict[str, dict],
    *,
    scenario_name: str,
    params: ModelParams,
    options: VideoOptions,
) -> RenderStats:
    """A small looping GIF of the MuJoCo run with the ideal ghost (for the README)."""
    model, times, qpos, ghost, ghost_xy, path, caption, options = _frame_inputs(
        "mujoco", logs, scenario_name=scenario_name, params=params, options=options
    )
    return save_preview_gif(
        model, times, qpos, out_path, options, ghost_qpos=ghost, ghost_xy=ghost_xy, path_xy=path,
        caption=caption,
    )
