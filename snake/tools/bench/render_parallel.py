"""Section ``render_parallel``: the main job's two videos at once, as ``python -m snake run fig9 --backend both``
renders them (:func:`snake.render.scenario_video.render_run_videos`: segments on one render process per core,
default VideoOptions at 640x480): frames/s in total over both videos.

Two totals: ``steady``, the sum over the videos of each one's frames per second of its own render (what the
1800-frame videos of the main job run at), and ``with start-up``, all frames over the parent's wall time,
the spawning of the processes (a new interpreter each, ~1-2 s) included, which short benchmark videos
exaggerate."""

from __future__ import annotations

import statistics
import tempfile
import time
from pathlib import Path

from snake.tools.bench.budget import Budget
from snake.tools.bench.rows import make_row

__all__ = ["bench_render_parallel"]


def bench_render_parallel(budget: Budget) -> tuple[list[dict], float | None]:
    """Both fig9 videos (kinematic, mujoco with the ideal ghost) of a budget.render_s s run, rendered at once
    budget.repeats times. Returns (rows, median steady total frames/s), or ([], None) without a GL context or
    when budget.render_parallel_s is 0 (the smoke mode)."""
    from snake.render.scenario_video import render_run_videos
    from snake.render.video import VideoOptions, gl_available
    from snake.run.runner import BACKENDS, model_params_for, run_scenario
    from snake.scenarios import get_scenario

    if budget.render_parallel_s <= 0 or not gl_available():
        return [], None
    scenario = get_scenario("fig9").replace(duration=budget.render_parallel_s)
    params = model_params_for(scenario)
    options = VideoOptions()
    steady, started, per_video, render_ms = [], [], [], []
    with tempfile.TemporaryDirectory(prefix="bench-render-parallel-") as tmp:
        logs = run_scenario(scenario, list(BACKENDS), Path(tmp) / "run", model=params, progress=False)
        for k in range(budget.repeats):
            t0 = time.perf_counter()
            stats = render_run_videos(Path(tmp) / f"videos{k}", list(BACKENDS), logs, scenario_name=scenario.name,
                                      params=params, options=options, progress=False)
            wall = time.perf_counter() - t0
            steady.append(sum(s.fps for s in stats.values()))
            started.append(sum(s.frames for s in stats.values()) / wall)
            per_video.append(statistics.mean(s.fps for s in stats.values()))
            render_ms.append(statistics.mean(s.render_ms_per_frame for s in stats.values()))
    n = next(iter(stats.values())).frames
    case = (f"fig9 kinematic.mp4 + mujoco.mp4 at once, {n} frames each at {options.width}x{options.height} "
            f"(segments on one process per core, default VideoOptions)")
    common = {"width": options.width, "height": options.height, "frames_per_video": n, "videos": len(stats)}
    rows = [make_row("render_parallel", case, "frames/s in total, steady (both videos)", "fps", steady, **common),
            make_row("render_parallel", case, "frames/s in total, with start-up", "fps", started, **common),
            make_row("render_parallel", case, "frames/s per video", "fps", per_video, **common),
            make_row("render_parallel", case, "render per frame, in each process", "ms/frame", render_ms, **common)]
    return rows, statistics.median(steady)
