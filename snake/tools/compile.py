"""Ahead-of-time compilation: ``python -m snake compile [--jobs 2]``.

Fills the JIT cache (``snake.core.jit``: ``.jit-cache/<digest>/`` beside the package) with the machine code of
every compiled path a run takes, so that the first run after installing does not compile: the ideal closed loop
of each of the paper's laws (fig7-fig12 on the kinematic backend), the MuJoCo loop of both robots (the readout,
diagnostics, checks and servo kernels, and each law's Python-called kernels) and the Python loop of the
serpenoid gait. Each path is run for two control steps; the README's install commands run this once. A cache that
is already filled makes it a ~3 s no-op (import and cache loads).

``--jobs N`` splits the paths over N processes (the shared kernels are then compiled in each of them: on 2 cores
it saves ~1/3 of the wall time, not 1/2).
"""

from __future__ import annotations

import argparse
import sys
import time
from concurrent.futures import ProcessPoolExecutor

__all__ = ["PATHS", "compile_path", "compile_all", "add_arguments", "run"]

#: (backend, scenario, robot) of every path compiled, in an order that shares the most between neighbours.
PATHS: tuple[tuple[str, str, str], ...] = (
    ("kinematic", "fig9", "omni"),
    ("kinematic", "fig10", "omni"),
    ("kinematic", "fig8", "omni"),
    ("mujoco", "fig9", "omni"),
    ("kinematic", "fig7", "omni"),
    ("kinematic", "fig11", "omni"),
    ("kinematic", "fig12", "omni"),
    ("mujoco", "fig12", "omni"),
    ("mujoco", "fig7", "wheeled"),
    ("kinematic", "wheeled_serpenoid.toml", "wheeled"),
)


def compile_path(path: tuple[str, str, str]) -> float:
    """Run one path for two control steps (compiling what it needs); returns its wall time [s]."""
    from snake.run.runner import make_backend, model_params_for
    from snake.run.simulate import simulate
    from snake.scenarios import get_scenario
    from snake.scenarios.files import load_scenario

    backend_name, scenario_name, robot = path
    t0 = time.perf_counter()
    scenario = load_scenario(scenario_name) if scenario_name.endswith(".toml") else get_scenario(scenario_name)
    scenario = scenario.replace(duration=2 * scenario.control_dt)
    model = model_params_for(scenario, robot=robot) if backend_name == "mujoco" else None
    simulate(scenario, make_backend(backend_name, scenario, model), progress=False)
    return time.perf_counter() - t0


def compile_all(jobs: int = 1, *, verbose: bool = True) -> float:
    """Compile every path of :data:`PATHS` on ``jobs`` processes; returns the wall time [s]."""
    if jobs < 1:
        raise ValueError(f"--jobs must be >= 1, got {jobs}")
    t0 = time.perf_counter()
    if jobs == 1:
        for path in PATHS:
            seconds = compile_path(path)
            if verbose:
                print(f"compiled {' '.join(path)}: {seconds:.1f} s", flush=True)
    else:
        with ProcessPoolExecutor(max_workers=jobs) as pool:
            for path, seconds in zip(PATHS, pool.map(compile_path, PATHS), strict=True):
                if verbose:
                    print(f"compiled {' '.join(path)}: {seconds:.1f} s", flush=True)
    return time.perf_counter() - t0


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake compile``."""
    parser.add_argument("--jobs", type=int, default=1, help="processes (default 1)")
    parser.add_argument("--quiet", action="store_true", help="no line per compiled path")


def run(args: argparse.Namespace) -> int:
    """``python -m snake compile``: fill the JIT cache ahead of the first run."""
    from snake.core.jit import CACHE_DIR

    wall = compile_all(args.jobs, verbose=not args.quiet)
    print(f"JIT cache {CACHE_DIR} filled in {wall:.1f} s")
    return 0


if __name__ == "__main__":  # alias of `python -m snake compile`
    from snake.cli import main

    sys.exit(main(["compile", *sys.argv[1:]]))
