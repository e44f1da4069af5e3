"""How much each mode of the benchmark measures (``--quick``, ``--smoke``, ``--full``)."""

from __future__ import annotations

from dataclasses import dataclass

__all__ = ["Budget", "BUDGETS"]


@dataclass(frozen=True, kw_only=True)
class Budget:
    """How much of each measurement a mode does. Durations in simulated seconds unless noted."""

    repeats: int
    bare_units: tuple[int, ...] = (6, 9, 15, 30)
    bare_rollers: tuple[int, ...] = (8, 12, 16)
    bare_steps: int  # timed mj_step per repeat (after step_rate's 0.5 s ramp)
    closed_loop_s: float
    ideal_units: tuple[int, ...] = (6, 9, 12, 15, 20, 30, 40, 50)
    ideal_s: float
    controller_units: tuple[int, ...] = (6, 9, 15, 30, 50)
    controller_calls: int
    render_s: float  # seconds of video per repeat (30 fps)
    # simulated s of the fig9 run whose two videos render at once (30 fps); 0 skips the section (smoke: its run, plots
    # and two new interpreters cost ~70 s on a loaded machine; render_run_videos itself runs in test_scenario_video).
    # quick: 15 s, one whole SEGMENT_FRAMES segment (450 frames) per video, as each segment of the main job renders;
    # 4 s (120 frames) read ~40 frames/s in total where the main job's 1800-frame videos ran at ~83 (2026-12-21):
    # a process's first frames (llvmpipe compiling its shaders, the textures' upload) weigh too much in 120
    render_parallel_s: float = 15.0
    rollout_tasks: int  # closed-loop runs in the process-pool batch
    rollout_task_s: float
    bare_rollout_batch: int
    bare_rollout_steps: int
    memory_s: float  # closed-loop run measured for peak RSS (60 s)
    memory_video_s: float  # video measured for peak RSS (60 s)
    batch_runs: int  # ideal rollouts per batch
    batch_s: float  # simulated s of each batched rollout
    jit_s: float  # simulated s of the fig9 run timed for cold and warm start
    jit_after_compile: bool = False  # also time the first run after `python -m snake compile` (~45 s more)
    # the cold start's JIT cache: "empty" (a cold start: the fig9 path compiles, ~60 s on a loaded 2-core machine)
    # or "copy" (smoke: a copy of this clone's cache, so the section's two processes and its rows run without the
    # compile; its jit_cold_start_s is then no cold start)
    jit_cold_cache: str = "empty"
    # simulated s of the short and long `run fig9` timed end to end through the CLI. The difference must be long:
    # each run's fixed part (a new interpreter, the JIT cache's load, the ~0.7 s figure) varies by +-0.2-0.3 s
    # between runs, as much as 20 s of extra physics cost (~0.7 s); 12 s - 2 s and 25 s - 5 s read 1.17x and 2.17x
    # within an hour
    cli_s: tuple[float, float]
    cli_repeats: int  # 0: the section is skipped (smoke); quick: 3 pairs of new processes and 3 replays, ~50 s


BUDGETS = {
    "quick": Budget(repeats=3, bare_rollers=(8, 16), bare_steps=100, closed_loop_s=1.0, ideal_s=2.0,
                    controller_calls=100, render_s=0.5, rollout_tasks=4, rollout_task_s=0.5,
                    bare_rollout_batch=4,
                    bare_rollout_steps=200, memory_s=2.0, memory_video_s=0.5, batch_runs=8, batch_s=5.0,
                    jit_s=1.0, cli_s=(2.0, 32.0), cli_repeats=3),
    # every section once at the smallest sizes that still exercise it: what the test suite runs (tests/test_bench.py)
    "smoke": Budget(repeats=1, bare_units=(6, 9), bare_rollers=(8,), bare_steps=20, closed_loop_s=0.3,
                    ideal_units=(6, 20, 50), ideal_s=0.2, controller_units=(6, 50), controller_calls=10,
                    render_s=0.2, render_parallel_s=0.0, rollout_tasks=2, rollout_task_s=0.2, bare_rollout_batch=2, bare_rollout_steps=50,
                    memory_s=0.5, memory_video_s=0.2, batch_runs=2, batch_s=0.5, jit_s=0.1, jit_cold_cache="copy",
                    cli_s=(1.0, 11.0), cli_repeats=0),
    "full": Budget(repeats=5, bare_steps=2000, closed_loop_s=10.0, ideal_s=10.0, controller_calls=1000,
                   render_s=4.0, render_parallel_s=20.0, rollout_tasks=8, rollout_task_s=4.0, bare_rollout_batch=16,
                   bare_rollout_steps=1000, memory_s=60.0, memory_video_s=60.0, batch_runs=8, batch_s=20.0,
                   jit_s=60.0, jit_after_compile=True, cli_s=(5.0, 65.0), cli_repeats=5),
}
