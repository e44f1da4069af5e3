"""``python -m snake env-view SCENARIO``: the dm_control viewer on a snake.env environment, driven by the
baseline policy (the scenario's control law), a uniform random policy or zero actions.

``--headless`` runs episodes without a window and prints their returns (the numbers of docs/env.md);
``--tables`` prints the observation and action tables of docs/env.md.

snake.env (and so dm_control, which sets up its GL backend on import) is imported only when the command runs:
the CLI imports this module to build its parser for every command."""

from __future__ import annotations

import argparse
import json
import time
from collections.abc import Callable

import numpy as np

__all__ = ["add_arguments", "run", "check_episodes", "make_policy", "run_episode", "POLICIES"]

POLICIES = ("controller", "random", "zero")


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake env-view``."""
    parser.add_argument("scenario", nargs="?", default="fig9", help="scenario name (see `list`), default fig9")
    parser.add_argument("--task", default="track", help="track or sideways (default track)")
    parser.add_argument("--policy", default="controller", choices=POLICIES,
                        help="controller: the scenario's control law (default); random: uniform in the action "
                             "bounds; zero")
    parser.add_argument("--action", default="rates", choices=("rates", "actuators"),
                        help="rates: the paper's u (default); actuators: raw motor ctrl")
    parser.add_argument("--time-limit", type=float, help="episode length [s] (default: the scenario's duration)")
    parser.add_argument("--seed", type=int, default=0, help="random_state of the task and seed of the random policy")
    parser.add_argument("--headless", action="store_true",
                        help="no window: run --episodes episodes and print their returns as JSON")
    parser.add_argument("--episodes", type=int, default=1, help="episodes for --headless (default 1)")
    parser.add_argument("--terrain", help="ground (docs/terrain.md): flat (default), slope:DEG, "
                        "rough:AMPLITUDE[:WAVELENGTH[:SEED]], steps:HEIGHT, pegs:SPACING")
    parser.add_argument("--robot", help="omni (the paper's snake, default) or wheeled (passive wheels, yaw joints)")
    parser.add_argument("--tables", action="store_true", help="print the observation and action tables and exit")


def make_policy(env, name: str, seed: int) -> Callable:
    """The policy called ``name`` (a key of POLICIES) for ``env``."""
    from snake.env import controller_policy

    spec = env.action_spec()
    if name == "controller":
        return controller_policy(env)
    if name == "random":
        rng = np.random.default_rng(seed)
        return lambda time_step: rng.uniform(spec.minimum, spec.maximum, size=spec.shape)
    if name == "zero":
        return lambda time_step: np.zeros(spec.shape)
    raise ValueError(f"unknown policy {name!r}; known: {', '.join(POLICIES)}")


def run_episode(env, policy: Callable) -> dict:
    """One episode: return, mean reward, steps, wall s, steps/s, and for track the final head errors."""
    step = env.reset()
    total, steps = 0.0, 0
    t0 = time.perf_counter()
    while not step.last():
        step = env.step(policy(step))
        total += step.reward
        steps += 1
    wall = time.perf_counter() - t0
    out = {"return": total, "mean_reward": total / max(steps, 1), "steps": steps, "wall_s": wall,
           "steps_per_s": steps / wall}
    if hasattr(env.task, "head_errors"):
        position, heading = env.task.head_errors(env.physics)
        out["final_head_error_m"] = position
        out["final_heading_error_rad"] = heading
    return out


def check_episodes(args: argparse.Namespace) -> None:
    """ValueError (one line) unless --time-limit is a finite number > 0 s and the episodes' MuJoCo steps
    (--episodes of them with --headless, else one) keep to the units and steps of snake.run.budget: checked
    before the environment is built and before any window opens."""
    import math

    from snake.env import resolve_scenario
    from snake.run.budget import check_view
    from snake.run.runner import model_params_for

    if args.time_limit is not None and not (math.isfinite(args.time_limit) and args.time_limit > 0):
        raise ValueError(f"--time-limit must be a finite number > 0 s, got {args.time_limit!r}")
    scenario = resolve_scenario(args.scenario)
    if args.time_limit is not None:
        scenario = scenario.replace(duration=args.time_limit)
    overrides = {k: v for k, v in (("terrain", args.terrain), ("robot", args.robot)) if v is not None}
    check_view(scenario, model_params_for(scenario, **overrides), ghost=False,
               episodes=args.episodes if args.headless else 1, what="env-view",
               duration_name="duration" if args.time_limit is None else "--time-limit")


def run(args: argparse.Namespace) -> int:
    """``python -m snake env-view``."""
    from snake.run.extras import require

    require("dm_control", "python -m snake env-view")  # the env extra: one line saying what to install, exit 2
    from snake import env as snake_env

    if args.tables:
        from snake.env.tables import tables_markdown

        print(tables_markdown())
        return 0
    if args.episodes < 1:
        raise ValueError(f"--episodes must be >= 1, got {args.episodes}")
    check_episodes(args)
    env = snake_env.load(args.scenario, args.task, time_limit=args.time_limit, random_state=args.seed,
                         task_kwargs={"action": args.action}, terrain=args.terrain, robot=args.robot)
    policy = make_policy(env, args.policy, args.seed)
    if args.headless:
        for k in range(args.episodes):
            result = {"scenario": args.scenario, "task": args.task, "policy": args.policy, "action": args.action,
                      "terrain": env.physics.terrain, "robot": env.physics.robot, "episode": k,
                      **run_episode(env, policy)}
            print(json.dumps(result))
        return 0
    from dm_control import viewer

    viewer.launch(env, policy=policy)
    return 0
