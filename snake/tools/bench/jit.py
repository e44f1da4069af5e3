"""Section ``jit``: cold and warm start of the compiled path, each in a new process."""

from __future__ import annotations

import json
import os
import shutil
import subprocess
import sys
import tempfile
import time

from snake.tools.bench.budget import Budget
from snake.tools.bench.rows import make_row

__all__ = ["bench_jit_start"]

_JIT_CHILD = """
import json, sys, time
t0 = time.perf_counter()
from snake.run.runner import make_backend
from snake.run.simulate import simulate
from snake.scenarios import get_scenario
t1, c1 = time.perf_counter(), time.process_time()
sc = get_scenario("fig9").replace(duration={duration!r})
simulate(sc, make_backend("kinematic", sc), progress=False)
t2, c2 = time.perf_counter(), time.process_time()
print(json.dumps({{"import_s": t1 - t0, "first_run_s": t2 - t1, "first_run_cpu_s": c2 - c1}}))
"""


def bench_jit_start(budget: Budget) -> tuple[list[dict], float, float, float | None]:
    """Cold (empty JIT cache; budget.jit_cold_cache "copy": a copy of this clone's) and warm (cache written by the
    cold one) start, each in a new process: the import and the first fig9 run of budget.jit_s simulated s. With
    budget.jit_after_compile, also the README install's way: ``python -m snake compile`` into another empty cache,
    then the first run in a new process. Returns rows, cold, warm and after-compile first-run s (None where not
    measured)."""
    code = _JIT_CHILD.format(duration=budget.jit_s)

    def child(env: dict) -> dict:
        t0 = time.perf_counter()
        proc = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, env=env, check=True,
                              timeout=900)
        return {**json.loads(proc.stdout.strip().splitlines()[-1]), "process_s": time.perf_counter() - t0}

    results = {}
    with tempfile.TemporaryDirectory() as cache:
        env = {**os.environ, "NUMBA_CACHE_DIR_BASE": cache}
        if budget.jit_cold_cache == "copy":
            # (the module, not its name imported: the cache digest's scan, snake.core.jit.kernel_modules, would
            # count this module as one that defines kernels)
            from snake.core import jit as kernels

            shutil.copytree(kernels.CACHE_DIR, os.path.join(cache, os.path.basename(kernels.CACHE_DIR)))
        for kind in ("cold", "warm"):
            results[kind] = child(env)
    if budget.jit_after_compile:
        with tempfile.TemporaryDirectory() as cache:
            env = {**os.environ, "NUMBA_CACHE_DIR_BASE": cache}
            t0 = time.perf_counter()
            subprocess.run([sys.executable, "-m", "snake", "compile", "--quiet", "--jobs", "2"], capture_output=True,
                           text=True, env=env, check=True, timeout=1800)
            compile_s = time.perf_counter() - t0
            results["after_compile"] = child(env)
    rows = []
    case = f"new process, fig9 ideal run of {budget.jit_s:g} s"
    cold = "empty JIT cache" if budget.jit_cold_cache == "empty" else "JIT cache copied from this clone's"
    labels = {"cold": cold, "warm": "JIT cache filled by the cold run",
              "after_compile": "after `python -m snake compile` (README install)"}
    for kind, r in results.items():
        label = labels[kind]
        rows.append(make_row("jit", f"{case}, {label}", "first run (compile + run)", "s", [r["first_run_s"]]))
        rows.append(make_row("jit", f"{case}, {label}", "first run, process CPU time", "s",
                             [r["first_run_cpu_s"]]))
        rows.append(make_row("jit", f"{case}, {label}", "import", "s", [r["import_s"]]))
        rows.append(make_row("jit", f"{case}, {label}", "whole process", "s", [r["process_s"]]))
    if "after_compile" in results:
        rows.append(make_row("jit", "python -m snake compile, empty JIT cache", "wall", "s", [compile_s]))
    after = results["after_compile"]["first_run_s"] if "after_compile" in results else None
    return rows, results["cold"]["first_run_s"], results["warm"]["first_run_s"], after
