"""The benchmark's harness and command: ``python -m snake bench`` runs every section (one module each, listed
in the package docstring) in one process, times each, checks the targets, prints the table and writes the JSON."""

from __future__ import annotations

import argparse
import os
import platform
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from snake.io.atomic import write_json
from snake.tools.bench.bare import bench_bare
from snake.tools.bench.budget import BUDGETS
from snake.tools.bench.cases import IDEAL_LAW_SCENARIO
from snake.tools.bench.closed_loop import bench_closed_loop
from snake.tools.bench.control_laws import bench_controllers
from snake.tools.bench.end_to_end import bench_cli_end_to_end
from snake.tools.bench.env import bench_env
from snake.tools.bench.ideal import bench_ideal
from snake.tools.bench.ideal_batch import bench_ideal_batch
from snake.tools.bench.jit import bench_jit_start
from snake.tools.bench.main_job import bench_main_job
from snake.tools.bench.memory import bench_memory
from snake.tools.bench.render import bench_render
from snake.tools.bench.render_parallel import bench_render_parallel
from snake.tools.bench.rollout import bench_rollouts
from snake.tools.bench.rows import format_table, say
from snake.tools.bench.sweep_scaling import bench_sweep_scaling

__all__ = ["run_benchmark", "TARGETS", "REQUIRED_KEYS", "add_arguments", "run"]

DEFAULT_OUT = Path("renders/bench.json")
SWEEP_OUT = Path("renders/bench_sweep.json")
MAIN_JOB_OUT = Path("renders/bench_main_job.json")
REQUIRED_KEYS = (
    "closed_loop_over_bare",
    "ideal_realtime_factor_n6",
    "ideal_growth_exponent",
    "render_fps_640x480",
    "rollout_scaling_2_workers",
    "peak_rss_mb_closed_loop_60s",
    "ideal_batch_scaling_2_workers",
    "jit_cold_start_s",
    "jit_warm_start_s",
)
#: key -> (comparison, threshold) of the benchmark
TARGETS = {
    "closed_loop_over_bare": ("<=", 1.25),
    # end to end through `python -m snake run` (a long run minus a short one) over a replay of the same steps
    "closed_loop_over_bare_cli": ("<=", 1.25),
    "ideal_realtime_factor_n6": (">=", 1000.0),  # stretch 5000
    "ideal_growth_exponent": ("<=", 2.0),
    "render_fps_640x480": (">=", 15.0),
    # the main job's two videos at once on the machine's cores (2 here), frames/s summed over both
    "render_fps_640x480_both_videos": (">=", 60.0),
    "rollout_scaling_2_workers": (">=", 1.8),
    "ideal_batch_scaling_2_workers": (">=", 1.8),
    # the first run on a fresh machine, kept short by compiling ahead of time (the README's install commands run
    # `python -m snake compile`); jit_cold_start_s, the same run with nothing compiled, is reported (docs/bench.md)
    "first_run_after_compile_s": ("<=", 10.0),
    "jit_warm_start_s": ("<=", 1.0),
}


def _target_report(summary: dict) -> dict:
    report = {}
    for key, (op, threshold) in TARGETS.items():
        value = summary.get(key)
        values = list(value.values()) if isinstance(value, dict) else [value]
        if any(v is None for v in values):
            report[key] = {"target": f"{op} {threshold}", "met": None}
            continue
        met = all(v <= threshold for v in values) if op == "<=" else all(v >= threshold for v in values)
        report[key] = {"target": f"{op} {threshold}", "value": value, "met": met}
    return report


def run_benchmark(mode: str = "quick", *, verbose: bool = True) -> dict:
    """Run every section of ``mode`` (a key of BUDGETS); returns the JSON-ready result."""
    budget = BUDGETS[mode]
    load_start = os.getloadavg()
    wall0 = time.perf_counter()
    rows: list[dict] = []
    say(f"bench {mode}: load average {load_start[0]:.2f} (1 min) on {os.cpu_count()} cores", verbose)
    sections: dict[str, float] = {}

    def timed(name: str, fn: Callable, *args: Any) -> Any:
        say(f"{name} ...", verbose)
        t0 = time.perf_counter()
        out = fn(*args)
        sections[name] = time.perf_counter() - t0
        return out

    rows += timed("bare", bench_bare, budget)
    cl_rows, logs = timed("closed_loop", bench_closed_loop, budget)
    rows += cl_rows
    closed_loop_over_bare = {r["scenario"]: r["median"] for r in cl_rows
                             if r["metric"].startswith("closed loop /")}
    cli_rows, cli_ratio = timed("cli", bench_cli_end_to_end, budget)
    rows += cli_rows
    rows += timed("env", bench_env, budget)
    ideal_rows, exponent, rtf6 = timed("ideal", bench_ideal, budget)
    rows += ideal_rows
    batch_rows, batch_scaling = timed("ideal_batch", bench_ideal_batch, budget)
    rows += batch_rows
    jit_rows, jit_cold, jit_warm, jit_after_compile = timed("jit", bench_jit_start, budget)
    rows += jit_rows
    rows += timed("controller", bench_controllers, budget)
    render_rows, fps640 = timed("render", bench_render, budget, logs["fig9"])
    rows += render_rows
    parallel_rows, fps_both = timed("render_parallel", bench_render_parallel, budget)
    rows += parallel_rows
    rollout_rows, scaling = timed("rollout", bench_rollouts, budget)
    rows += rollout_rows
    mem_rows, peak_cl = timed("memory", bench_memory, budget, fps640 is not None)
    rows += mem_rows
    video_peak = next((r["median"] for r in mem_rows if r["metric"] == "peak RSS (Python)"), None)
    summary = {
        "closed_loop_over_bare": closed_loop_over_bare,
        "closed_loop_over_bare_cli": cli_ratio,
        "ideal_realtime_factor_n6": rtf6,
        "ideal_growth_exponent": exponent,
        "render_fps_640x480": fps640,
        "render_fps_640x480_both_videos": fps_both,
        "rollout_scaling_2_workers": scaling,
        "peak_rss_mb_closed_loop_60s": peak_cl,
        "peak_rss_mb_video_60s": video_peak,
        "ideal_batch_scaling_2_workers": batch_scaling,
        "jit_cold_start_s": jit_cold,
        "jit_warm_start_s": jit_warm,
        "first_run_after_compile_s": jit_after_compile,
    }
    return {
        **summary,
        "targets": _target_report(summary),
        "rows": rows,
        "mode": mode,
        "budget": budget.__dict__,
        "memory_durations_s": {"closed_loop": budget.memory_s, "video": budget.memory_video_s},
        "ideal_law": f"{IDEAL_LAW_SCENARIO} options: composite, eq. (11)-(14), rows 1, 3, 5, eps 0.05",
        "load_average": {"start": list(load_start), "end": list(os.getloadavg())},
        "machine": {"cpu_count": os.cpu_count(), "platform": platform.platform(),
                    "python": platform.python_version(), "numpy": np.__version__,
                    "mujoco": mujoco.__version__, "MUJOCO_GL": os.environ.get("MUJOCO_GL")},
        "wall_s": time.perf_counter() - wall0,
        "section_wall_s": sections,
        "date": time.strftime("%Y-%m-%d %H:%M:%S"),
    }


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake bench``."""
    group = parser.add_mutually_exclusive_group()
    group.add_argument("--quick", action="store_const", dest="mode", const="quick",
                       help="short runs (~3 min on 2 cores); the default")
    group.add_argument("--full", action="store_const", dest="mode", const="full",
                       help="the full run (~10 min)")
    group.add_argument("--smoke", action="store_const", dest="mode", const="smoke",
                       help="every section once at the smallest sizes (the test suite's run; numbers not meaningful)")
    group.add_argument("--sweep-scaling", action="store_const", dest="mode", const="sweep",
                       help="only the sweep on Ray on 1 and 2 local workers (writes renders/bench_sweep.json)")
    group.add_argument("--main-job", action="store_const", dest="mode", const="main_job",
                       help="only the README's main job, timed whole in a new process (~2 min a repeat; writes "
                            "renders/bench_main_job.json)")
    parser.add_argument("--fresh-clone", action="store_true",
                        help="with --main-job: also the README's main-job line in a fresh clone of HEAD (~4 min)")
    parser.add_argument("--repeats", type=int, default=1, help="with --main-job: repeats of each run (default 1)")
    parser.add_argument("--out", help="JSON output (default renders/bench.json, renders/bench_sweep.json)")


def run(args: argparse.Namespace) -> int:
    """``python -m snake bench``: run the benchmark, print the table and the targets, write the JSON."""
    mode = args.mode or "quick"
    if args.fresh_clone and mode != "main_job":
        raise ValueError("--fresh-clone goes with --main-job")
    if not 1 <= args.repeats <= 20:
        raise ValueError(f"--repeats must be in [1, 20], got {args.repeats}")
    if mode == "main_job":
        out = args.out or str(MAIN_JOB_OUT)
        result = bench_main_job(args.repeats, fresh_clone=args.fresh_clone)
        result["command"] = (f"python -m snake bench --main-job{' --fresh-clone' if args.fresh_clone else ''} "
                             f"--repeats {args.repeats} --out {out}")
        result["date"] = time.strftime("%Y-%m-%d %H:%M:%S")
        print(format_table(result["rows"]))
        for key, t in result["targets"].items():
            print(f"target {key} {t['target']}: {t['value']:.1f} -> {'met' if t['met'] else 'MISSED'}")
        la = result["load_average"]
        print(f"load average (1 min) {la['start'][0]:.2f} at start, {la['end'][0]:.2f} at end; "
              f"{os.cpu_count()} cores")
        write_json(out, result)
        print(f"wrote {out}")
        return 0
    if mode == "sweep":
        out = args.out or str(SWEEP_OUT)
        result = bench_sweep_scaling()
        result["command"] = f"python -m snake bench --sweep-scaling --out {out}"
        print(format_table(result["rows"]))
        la = result["load_average"]
        print(f"target scaling {result['target']}: {result['scaling']:.2f} -> "
              f"{'met' if result['scaling'] >= 1.8 else 'MISSED'}; load average (1 min) {la['start'][0]:.2f} at "
              f"start, {la['end'][0]:.2f} at end; {result['machine']['cpu_count']} cores")
        write_json(out, result)
        print(f"wrote {out}")
        return 0
    args.out = args.out or str(DEFAULT_OUT)
    result = run_benchmark(mode)
    result["command"] = f"python -m snake bench --{mode} --out {args.out}"
    print(format_table(result["rows"]))
    print()
    for key, t in result["targets"].items():
        verdict = {True: "met", False: "MISSED", None: "not measured"}[t["met"]]
        print(f"target {key} {t['target']}: {t.get('value')} -> {verdict}")
    la = result["load_average"]
    print(f"load average (1 min) {la['start'][0]:.2f} at start, {la['end'][0]:.2f} at end; "
          f"{result['machine']['cpu_count']} cores; bench wall {result['wall_s']:.1f} s")
    write_json(args.out, result)
    print(f"wrote {args.out}")
    return 0
