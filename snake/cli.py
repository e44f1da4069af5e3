"""Command line: ``python -m snake {list, run, compare, export-model}``. Every run prints the command that reproduces it."""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

__all__ = ["main"]


def _cmd_list(args: argparse.Namespace) -> int:
    from snake.scenarios import SCENARIOS

    for name, scenario in SCENARIOS.items():
        print(f"{name:7s} n={scenario.geometry.n_units}  {scenario.duration:4.0f} s  {scenario.title}")
    return 0


def _cmd_run(args: argparse.Namespace) -> int:
    from snake.runner import BACKENDS, model_params_for, run_scenario, summarize
    from snake.scenarios import get_scenario

    scenario = get_scenario(args.scenario)
    changes = {}
    if args.duration is not None:
        changes["duration"] = args.duration
    if args.control_dt is not None:
        changes["control_dt"] = args.control_dt
    if changes:
        scenario = scenario.replace(**changes)
    backends = list(BACKENDS) if args.backend == "both" else [args.backend]
    out = Path(args.out) if args.out else Path("renders") / scenario.name
    command = "python -m snake " + shlex.join(sys.argv[1:]) if sys.argv[1:] else None
    overrides = {"timestep": args.timestep} if args.timestep is not None else {}
    model = model_params_for(scenario, **overrides)
    results = run_scenario(scenario, backends, out, model=model, force=args.force, progress=not args.quiet,
                           command=command)
    for name in backends:
        print(f"{scenario.name} {name}: " + json.dumps(summarize(results[name], scenario.geometry.n_units)))
    if "comparison" in results:
        print(f"{scenario.name} comparison: " + json.dumps(headline(results["comparison"])))
    print(f"wrote {out}/")
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from snake.convergence import convergence_study
    from snake.runner import compare_existing

    out = Path(args.dir)
    metrics = compare_existing(out)
    print(json.dumps(headline(metrics)))
    if args.convergence:
        report = convergence_study(out, progress=not args.quiet)
        print(json.dumps(report["summary"], indent=1))
    print(f"wrote {out}/comparison.json, {out}/comparison.png" + (", convergence.json" if args.convergence else ""))
    return 0


def headline(metrics: dict) -> dict:
    """The few comparison numbers printed on the terminal."""
    keys = ("head_deviation_rms_m", "head_deviation_max_m", "head_deviation_rms_percent_of_path",
            "heading_error_rms_rad", "slip_rms_all_m_s", "tilt_max_deg")
    return {k: metrics.get(k) for k in keys}


def _cmd_export_model(args: argparse.Namespace) -> int:
    from snake.model.export import export_models

    for path in export_models(Path(args.out), picture=args.picture):
        print(f"wrote {path}")
    return 0


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(prog="python -m snake", description=__doc__)
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the scenarios").set_defaults(func=_cmd_list)
    run = sub.add_parser("run", help="run a scenario and write its log, config and figure")
    run.add_argument("scenario", help="scenario name (see `list`)")
    run.add_argument("--backend", default="kinematic", help="kinematic, mujoco or both")
    run.add_argument("--out", help="output directory (default renders/SCENARIO)")
    run.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's, 60 s)")
    run.add_argument("--control-dt", type=float, help="control step [s] (default: the scenario's)")
    run.add_argument("--timestep", type=float, help="MuJoCo physics timestep [s] (default 0.002)")
    run.add_argument("--force", action="store_true", help="overwrite existing outputs")
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_cmd_run)
    compare = sub.add_parser("compare", help="compare DIR/kinematic.npz with DIR/mujoco.npz")
    compare.add_argument("dir", help="output directory of a `run --backend both`")
    compare.add_argument("--convergence", action="store_true",
                         help="rerun the MuJoCo side at half the timestep and report how much each metric moves")
    compare.add_argument("--quiet", action="store_true", help="no progress bar")
    compare.set_defaults(func=_cmd_compare)
    export = sub.add_parser("export-model", help="regenerate the MJCF files in models/")
    export.add_argument("--out", default="models", help="directory (default models/); docs/model.md beside it")
    export.add_argument("--picture", action="store_true", help="also render models/scene7.png (needs OpenGL)")
    export.set_defaults(func=_cmd_export_model)
    return parser


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    from snake.simulate import RunAborted

    try:
        return args.func(args)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 2
    except RunAborted as exc:
        print(f"error: {exc}", file=sys.stderr)
        return 3
    except KeyboardInterrupt:
        print("interrupted: no partial output was left under a final name", file=sys.stderr)
        return 130
