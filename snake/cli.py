"""Command line: ``python -m snake COMMAND``, one parser for every tool of the project (``--help`` lists them).

Every run records the command that reproduces it in its config.json. The tools' own modules define their
options (``add_arguments``) and their action (``run``); this module imports them, and nothing below it imports
this module (only ``snake/__main__.py`` does: ``tests/test_import_cycles.py``)."""

from __future__ import annotations

import argparse
import importlib
import json
import os
import shlex
import sys
import typing
import warnings
from pathlib import Path

__all__ = ["main"]


def _cmd_list(args: argparse.Namespace) -> int:
    from snake.scenarios import SCENARIOS
    from snake.scenarios.files import example_files, load_scenario_file

    print("paper scenarios (python -m snake run NAME):")
    for name, scenario in SCENARIOS.items():
        print(f"  {name:14s} n={scenario.geometry.n_units}  {scenario.duration:4.0f} s  {scenario.title}")
    print("example files (python -m snake run FILE.toml; shipped in snake/scenarios/examples/):")
    for path in example_files():
        scenario = load_scenario_file(path).scenario
        print(f"  {path.name:14s} n={scenario.geometry.n_units}  {scenario.duration:4.0f} s  {scenario.title}")
    from controllers import LAWS

    print("control laws ([controller] law = NAME, or \"my_law.py:MyLaw\" for your own: docs/laws.md):")
    for name, spec in LAWS.items():
        kind = "compiled" if spec.compiled else "Python"
        print(f"  {name:14s} {kind:8s}  {spec.paper}")
    return 0


def _scenario_and_model(scenario, source, geometry: str | None, overrides: dict):
    """(scenario, ModelParams) for a run: the geometry preset is --geometry, else the scenario file's
    [model] geometry, else paper; a file's own [model] fields win over the preset's."""
    from snake.run.runner import model_params_for, scenario_for_geometry

    if source is not None:  # the preset changes only the geometry (R); scenario may carry --duration etc.
        resolved, model = source.resolve(geometry, **overrides)
        return (scenario if resolved.geometry == scenario.geometry else scenario.replace(geometry=resolved.geometry),
                model)
    geometry = geometry or "paper"
    scenario = scenario_for_geometry(scenario, geometry)
    return scenario, model_params_for(scenario, geometry=geometry, **overrides)


def _robot_override(args: argparse.Namespace) -> dict:
    """{"robot": --robot} when given (ModelParams validates it: one error line naming the allowed robots)."""
    return {"robot": args.robot} if args.robot is not None else {}


def _load_scenario(argument: str):
    """(scenario, scenario file or None) for a catalog name or a FILE.toml (snake.scenarios.files)."""
    from snake.scenarios import get_scenario
    from snake.scenarios.files import is_scenario_file, load_scenario_file

    if is_scenario_file(argument):
        source = load_scenario_file(argument)
        return source.scenario, source
    return get_scenario(argument), None


def _shaping(args: argparse.Namespace, source):
    """The command pipeline of a run or view: --pipeline's preset (else the scenario file's [pipeline] preset,
    else default), the file's [pipeline] fields, then the pipeline flags given on the command line."""
    from snake.scenarios.files import pipeline_settings_from

    flags = {field: getattr(args, field, None) for field in ("start_ramp", "motor_rate_budget",
                                                            "joint_limit_margin", "limits")}
    table = dict(source.pipeline) if source is not None else {}
    return pipeline_settings_from(table, args.pipeline, **flags)


def _cmd_run(args: argparse.Namespace) -> int:
    from snake.run.runner import BACKENDS, run_scenario
    from snake.scenarios.catalog import default_camera
    from snake.scenarios.script import report_run

    scenario, source = _load_scenario(args.scenario)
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
    overrides |= _robot_override(args)
    if args.terrain is not None:
        overrides["terrain"] = args.terrain
    scenario, model = _scenario_and_model(scenario, source, args.geometry, overrides)
    video = None
    if not args.no_video:
        from snake.render.video import VideoOptions

        video = VideoOptions(
            width=args.width,
            height=args.height,
            fps=args.fps,
            camera=args.camera or default_camera(scenario),
            ghost_style=args.ghost,
            t_start=args.t_start,
            t_end=args.t_end,
            show_contacts=args.show_contacts,
        )
    shaping = _shaping(args, source)
    results = run_scenario(
        scenario,
        backends,
        out,
        model=model,
        shaping=shaping,
        video=video,
        force=args.force,
        progress=not args.quiet,
        command=command,
        scenario_file=source.to_dict() if source else None,
    )
    report_run(scenario, backends, results, out)
    return 0


def _cmd_view(args: argparse.Namespace) -> int:
    from snake.backends.mujoco_backend import check_rates
    from snake.render.video import GLUnavailableError
    from snake.render.viewer import ViewerOptions, view_live
    from snake.run.budget import check_view
    from snake.run.live import LiveRun

    scenario, source = _load_scenario(args.scenario)
    if args.duration is not None:
        scenario = scenario.replace(duration=args.duration)
    overrides = {"timestep": args.timestep} if args.timestep is not None else {}
    overrides |= _robot_override(args)
    if args.terrain is not None:
        overrides["terrain"] = args.terrain
    scenario, model = _scenario_and_model(scenario, source, args.geometry, overrides)
    check_rates(scenario.control_dt, model.timestep)
    shaping = _shaping(args, source)
    options = ViewerOptions(
        speed=args.speed, ghost=not args.no_ghost, path=not args.no_path, stop_after=args.seconds
    )
    # units and steps (snake.run.budget), before the display is looked for and before any window opens
    check_view(scenario, model, ghost=options.ghost, seconds=options.stop_after)
    if not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
        raise GLUnavailableError(
            "the live viewer needs a display (DISPLAY is unset); without one run it under a virtual X server: "
            f"xvfb-run -a python -m snake view {args.scenario} --seconds 1"
        )
    report = view_live(LiveRun(scenario, model, ghost=options.ghost, shaping=shaping), options)
    print(
        f"{scenario.name} view: {report.steps} control steps, {report.sim_time:.2f} s simulated in "
        f"{report.wall_time:.2f} s wall, {report.frames} frames ({report.paused_frames} paused), "
        f"{report.restarts} restarts"
    )
    return 0


def _cmd_compare(args: argparse.Namespace) -> int:
    from snake.analysis.compare import headline
    from snake.run.runner import compare_existing
    from snake.tools.convergence import convergence_study

    out = Path(args.dir)
    metrics = compare_existing(out, limits=args.limits)
    print(json.dumps(headline(metrics)))
    if args.convergence:
        report = convergence_study(out, progress=not args.quiet)
        print(json.dumps(report["summary"], indent=1))
    print(
        f"wrote {out}/comparison.json, {out}/comparison.png"
        + (", convergence.json" if args.convergence else "")
    )
    return 0


def _cmd_preview(args: argparse.Namespace) -> int:
    from snake.analysis.compare import load_log
    from snake.render.scenario_video import render_preview_gif
    from snake.render.video import VideoOptions
    from snake.scenarios.catalog import default_camera
    from snake.run.runner import load_config, model_params_for

    out = Path(args.dir)
    scenario, model, _, config = load_config(out)
    runnable = (config.get("scenario_file") or {}).get("path", scenario.name)
    logs = {
        name: load_log(out / f"{name}.npz")
        for name in ("kinematic", "mujoco")
        if (out / f"{name}.npz").exists()
    }
    if "mujoco" not in logs:
        raise ValueError(
            f"{out} has no mujoco.npz: run `python -m snake run {runnable} --backend both` first"
        )
    options = VideoOptions(
        width=args.width,
        height=args.height,
        fps=args.fps,
        t_start=args.t_start,
        t_end=args.t_end,
        camera=args.camera or default_camera(scenario),
        msaa_samples=4,
        caption_px=13,
    )
    stats = render_preview_gif(
        out / "preview.gif",
        logs,
        scenario_name=scenario.name,
        params=model or model_params_for(scenario),
        options=options,
    )
    print(f"wrote {stats.path}: {stats.frames} frames, {stats.file_bytes / 1e3:.0f} kB")
    return 0


# Subcommands whose module defines add_arguments(parser) and run(args) -> exit status.
TOOL_COMMANDS = {
    "compile": ("snake.tools.compile", "compile the numba kernels into the JIT cache, ahead of the first run"),
    "export-model": ("snake.tools.export", "regenerate the MJCF files in models/ and the tables of docs/model.md"),
    "bench": ("snake.tools.bench.harness", "benchmark: physics, closed loop, ideal backend, rendering, memory"),
    "causes": ("snake.tools.causes", "what causes the MuJoCo-vs-ideal deviation: one change at a time"),
    "evidence": ("snake.tools.evidence", "the numbers behind the decisions in docs/paper-notes.md"),
    "paper-check": ("snake.tools.paper_check_doc", "every claim the paper makes of its figures, measured (exit 0: all hold)"),
    "results": ("snake.analysis.results", "the README's MuJoCo-vs-ideal table from finished runs"),
    "limits-table": ("snake.analysis.limits_table", "how the joints met their range in finished runs (docs/limits.md)"),
    "lift-table": ("snake.tools.lift_table", "sinus-lifting against the planar law in finished MuJoCo runs"),
    "endurance": ("snake.tools.endurance", "one long MuJoCo run: drift, memory, NaNs"),
    "measure": ("snake.tools.measure", "the model measurements quoted in docs/model.md"),
    "overlap": ("snake.tools.overlap", "deepest overlap of neighbouring rings in a run, posed on models/scene7.xml"),
    "env-view": ("snake.tools.env_view", "the dm_control viewer on snake.env with the baseline policy (or --headless)"),
    "sweep": ("snake.tools.sweep", "a parameter sweep from a TOML spec, one Ray task per point, results.csv"),
    "sweep-report": ("snake.tools.sweep_report", "redraw a sweep's plots and print its table"),
    "terrain-study": ("snake.tools.terrain_study", "both robots on every terrain kind: progress, slip, energy, stalls"),
}


def _cmd_convergence(args: argparse.Namespace) -> int:
    from snake.tools.convergence import convergence_study

    report = convergence_study(Path(args.dir), progress=not args.quiet)
    print(json.dumps(report["summary"], indent=1))
    print(f"wrote {args.dir}/convergence.json")
    return 0


class _Parser(argparse.ArgumentParser):
    """argparse with one-line errors: ``error: python -m snake run: argument --duration: ...`` (no usage block),
    exit 2; ``--help`` still prints the usage."""

    def error(self, message: str) -> typing.NoReturn:
        self.exit(2, f"error: {self.prog}: {' '.join(message.split())} (see {self.prog} --help)\n")


def build_parser() -> argparse.ArgumentParser:
    parser = _Parser(
        prog="python -m snake",
        description="omnisnake: the snake robot of Ye, Ma, Li and Wang (2004) on an ideal and a MuJoCo backend.",
        epilog="`python -m snake COMMAND --help` gives the options of each command.",
    )
    sub = parser.add_subparsers(dest="command", required=True)
    sub.add_parser("list", help="list the scenarios").set_defaults(func=_cmd_list)
    run = sub.add_parser("run", help="run a scenario and write its log, config and figure")
    run.add_argument("scenario", help="scenario name or scenario file FILE.toml (see `list`, docs/scenarios.md)")
    run.add_argument("--backend", default="kinematic", help="kinematic, mujoco or both")
    run.add_argument("--out", help="output directory (default renders/SCENARIO)")
    run.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's, 60 s)")
    run.add_argument("--control-dt", type=float, help="control step [s] (default: the scenario's)")
    run.add_argument("--timestep", type=float, help="MuJoCo physics timestep [s] (default 0.002)")
    run.add_argument(
        "--robot", help="omni (the paper's snake) or wheeled (passive wheels, yaw joints only); default: a scenario "
        "file's [model] robot, else omni",
    )
    run.add_argument(
        "--geometry",
        help="geometry preset: paper (R = 0.1 m, rings touch at 40 deg) or clear (R = 0.045 m, clear to 90 deg); "
        "default: a scenario file's [model] geometry, else paper",
    )
    run.add_argument(
        "--terrain",
        help="ground (docs/terrain.md): flat (default), slope:DEG, rough:AMPLITUDE[:WAVELENGTH[:SEED]], "
        "steps:HEIGHT or pegs:SPACING; anything but flat needs --backend mujoco; default: a scenario file's "
        "[model] terrain, else flat",
    )
    run.add_argument(
        "--pipeline",
        choices=("default", "bare"),
        help="command shaping between the law and both backends: default (start ramp, joint range, motor "
        "limit) or bare (the paper's model: none); default: a scenario file's [pipeline] preset, else default",
    )
    run.add_argument(
        "--limits",
        choices=("avoid", "clip"),
        help="how the law meets the joint range: avoid (default: the law resolves its redundancy inside the "
        "range, the head's task kept; docs/limits.md) or clip (the law unchanged, its joint rates cut)",
    )
    run.add_argument("--start-ramp", type=float, help="start-ramp length [s] of the pipeline (default 0.5)")
    run.add_argument(
        "--motor-rate-budget", type=float, help="share of the motor limit the command may use (default 0.8)"
    )
    run.add_argument(
        "--joint-limit-margin", type=float, help="joints stop this far [rad] inside +-pi/2 (default 0.35)"
    )
    run.add_argument("--force", action="store_true", help="overwrite existing outputs")
    run.add_argument("--no-video", action="store_true", help="skip the MP4 videos")
    run.add_argument("--width", type=int, default=640, help="video width [px] (even)")
    run.add_argument("--height", type=int, default=480, help="video height [px] (even)")
    run.add_argument("--fps", type=float, default=30.0, help="video frame rate [1/s]")
    run.add_argument(
        "--camera", default=None,
        help="video camera: side (from the robot's right; the default), low (from the right near the ground; the "
             "default of a law that lifts units), track or top"
    )
    run.add_argument(
        "--ghost",
        choices=("line", "solid", "none"),
        default="line",
        help="the ideal snake in the MuJoCo video: its centre line on the ground (default), solid, or none",
    )
    run.add_argument("--t-start", type=float, help="start of the rendered window [s]")
    run.add_argument("--t-end", type=float, help="end of the rendered window [s]")
    run.add_argument(
        "--show-contacts",
        action="store_true",
        help="draw contacts between parts of the robot (rings, links, head) and their forces in the videos",
    )
    run.add_argument("--quiet", action="store_true", help="no progress bar")
    run.set_defaults(func=_cmd_run)
    view = sub.add_parser(
        "view", help="live MuJoCo viewer: the controller drives the snake in real time (space pauses, "
        "backspace restarts)"
    )
    view.add_argument("scenario", help="scenario name or scenario file FILE.toml (see `list`)")
    view.add_argument("--speed", type=float, default=1.0, help="simulated seconds per wall second (default 1)")
    view.add_argument("--seconds", type=float, help="close after this much simulated time [s] (default: stay open)")
    view.add_argument("--duration", type=float, help="simulated time [s] (default: the scenario's)")
    view.add_argument("--timestep", type=float, help="MuJoCo physics timestep [s] (default 0.002)")
    view.add_argument("--robot", help="omni or wheeled (default: the file's [model] robot, else omni)")
    view.add_argument("--geometry", help="geometry preset paper or clear (default: the file's, else paper)")
    view.add_argument("--terrain", help="ground: flat (default), slope:DEG, rough:A[:WAVELENGTH[:SEED]], "
                      "steps:HEIGHT, pegs:SPACING (docs/terrain.md)")
    view.add_argument("--pipeline", choices=("default", "bare"),
                      help="command shaping: default or bare (default: the file's [pipeline] preset, else default)")
    view.add_argument("--limits", choices=("avoid", "clip"),
                      help="how the law meets the joint range: avoid (default) or clip (docs/limits.md)")
    view.add_argument("--no-ghost", action="store_true", help="do not draw the ideal snake")
    view.add_argument("--no-path", action="store_true", help="do not draw the desired head path")
    view.set_defaults(func=_cmd_view)
    compare = sub.add_parser("compare", help="compare DIR/kinematic.npz with DIR/mujoco.npz")
    compare.add_argument("dir", help="output directory of a `run --backend both`")
    compare.add_argument(
        "--convergence",
        action="store_true",
        help="rerun the MuJoCo side at half the timestep and report how much each metric moves",
    )
    compare.add_argument("--limits", choices=("avoid", "clip"),
                         help="check that DIR's logs were run with this joint-limit handling (docs/limits.md)")
    compare.add_argument("--quiet", action="store_true", help="no progress bar")
    compare.set_defaults(func=_cmd_compare)
    preview = sub.add_parser(
        "preview", help="small looping GIF DIR/preview.gif of a finished run (MuJoCo + ghost)"
    )
    preview.add_argument("dir")
    preview.add_argument("--t-start", type=float, default=0.0)
    preview.add_argument("--t-end", type=float, default=12.0)
    preview.add_argument(
        "--fps", type=float, default=10.0, help="frames/s (GIF delays are whole centiseconds: use 10, 20, 25, 50)"
    )
    preview.add_argument("--width", type=int, default=400)
    preview.add_argument("--height", type=int, default=300)
    preview.add_argument(
        "--camera", default=None,
        help="side (from the robot's right; the default), low (near the ground; a lifting law's default), track "
             "(oblique) or top"
    )
    preview.set_defaults(func=_cmd_preview)
    convergence = sub.add_parser(
        "convergence", help="rerun DIR's MuJoCo side at half the timestep; how much each metric moves"
    )
    convergence.add_argument("dir", help="output directory of a `run --backend both`")
    convergence.add_argument("--quiet", action="store_true", help="no progress bar")
    convergence.set_defaults(func=_cmd_convergence)
    for name, (module_name, help_text) in TOOL_COMMANDS.items():
        module = importlib.import_module(module_name)
        tool = sub.add_parser(name, help=help_text, description=help_text)
        module.add_arguments(tool)
        tool.set_defaults(func=module.run)
    return parser


def main(argv: list[str] | None = None) -> int:
    try:  # first: the tools' modules import mujoco while the parser is built
        import mujoco  # noqa: F401  (mujoco fixes its GL backend at import)
    except Exception as exc:  # a MUJOCO_GL mujoco refuses, or whose library is missing, breaks the import itself
        print(
            f"error: mujoco failed to import with MUJOCO_GL={os.environ.get('MUJOCO_GL')!r} "
            f"({type(exc).__name__}: {exc}); set MUJOCO_GL=egl with Mesa EGL installed "
            "(apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) or unset it",
            file=sys.stderr,
        )
        return 4
    parser = build_parser()
    args = parser.parse_args(argv)
    from snake.io.interrupt import install_sigterm_handler
    from snake.render.video import GLUnavailableError
    from snake.run.extras import MissingExtra, extra_of, missing_extra
    from snake.run.simulate import RunAborted

    # SIGTERM unwinds like Ctrl-C, so every atomic writer removes its temporary file on the way out
    install_sigterm_handler()
    # warnings are held back: a failing command prints its one error line only, a finished one each warning
    # on one line after its output
    with warnings.catch_warnings(record=True) as caught:
        try:
            status = args.func(args)
        except KeyboardInterrupt:
            print(
                "interrupted: outputs finished before the signal are complete; nothing partial was left under "
                "a final name",
                file=sys.stderr,
            )
            return 130
        except ValueError as exc:
            return _error(exc, 2)
        except RunAborted as exc:
            return _error(exc, 3)
        except GLUnavailableError as exc:
            return _error(exc, 4)
        except MissingExtra as exc:
            return _error(exc, 2)
        except ModuleNotFoundError as exc:
            if exc.name is None or extra_of(exc.name) is None:
                return _unexpected(exc)
            return _error(missing_extra(exc.name, f"python -m snake {args.command}"), 2)
        except MemoryError:
            return _error("out of memory: the run needs more memory than this machine has free (the limits of "
                          "docs/robustness.md, 'Resource bounds', refuse runs before they start)", 2)
        except Exception as exc:  # noqa: BLE001  (the last resort: one line instead of a traceback)
            return _unexpected(exc)
    for w in caught:
        print(f"warning: {' '.join(str(w.message).split())} ({w.category.__name__})", file=sys.stderr)
    return status


def _error(exc: BaseException | str, status: int) -> int:
    """Print ``error: MESSAGE`` on one line of stderr; return ``status``."""
    print(f"error: {' '.join(str(exc).split())}", file=sys.stderr)
    return status


def _unexpected(exc: BaseException) -> int:
    """An error no check foresaw: one line with its type (OMNISNAKE_TRACEBACK=1 re-raises it); status 1."""
    if os.environ.get("OMNISNAKE_TRACEBACK"):
        raise exc
    return _error(f"unexpected {type(exc).__name__}: {exc} (set OMNISNAKE_TRACEBACK=1 for the traceback)", 1)
