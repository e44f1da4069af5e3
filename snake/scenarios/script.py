"""Entry point shared by the per-figure scripts: ``python -m snake.scenarios.fig9`` runs the scenario on both
backends with videos into ``renders/fig9/``, the same as ``python -m snake run fig9 --backend both --out
renders/fig9 --force`` (which records itself as the run's command in its config.json). Other options are the
command line's: the script takes none.

It calls the runner itself rather than the command line, which nothing below ``snake/__main__.py`` imports; the
command line's ``run`` prints its report with :func:`report_run`, so both print the same lines.
"""

from __future__ import annotations

import json
import sys
from collections.abc import Sequence
from pathlib import Path

__all__ = ["figure_command", "report_run", "run_figure"]


def figure_command(name: str) -> list[str]:
    """The arguments of ``python -m snake`` that the script of scenario ``name`` stands for."""
    return ["run", name, "--backend", "both", "--out", f"renders/{name}", "--force"]


def report_run(scenario, backends: Sequence[str], results: dict, out: Path) -> None:
    """Print the summary of a finished run: one line per backend, the comparison's headline, the videos."""
    from snake.analysis.compare import headline
    from snake.run.runner import summarize

    for name in backends:
        print(f"{scenario.name} {name}: " + json.dumps(summarize(results[name], scenario.geometry.n_units)))
    if "comparison" in results:
        print(f"{scenario.name} comparison: " + json.dumps(headline(results["comparison"])))
    videos = list(results.get("video", {}).values())
    for stats in videos:
        print(
            f"{scenario.name} video {stats.path}: {stats.frames} frames {stats.width}x{stats.height}, "
            f"{stats.file_bytes / 1e3:.0f} kB (render {stats.render_ms_per_frame:.1f} ms, encode "
            f"{stats.encode_ms_per_frame:.1f} ms per frame in its process)"
        )
    if videos:  # the videos render at once, while the run goes on: one rate for all of them
        wall = max(stats.wall_s for stats in videos)
        frames = sum(stats.frames for stats in videos)
        print(f"{scenario.name} videos: {frames} frames in {wall:.1f} s after the first was handed in "
              f"({frames / wall:.1f} frames/s in total)")
    print(f"wrote {out}/")


def _run(name: str, command: str) -> int:
    from snake.render.video import VideoOptions
    from snake.run.pipeline import PipelineSettings
    from snake.run.runner import BACKENDS, model_params_for, run_scenario, scenario_for_geometry
    from snake.scenarios import get_scenario

    scenario = scenario_for_geometry(get_scenario(name), "paper")  # what `run` does without --geometry
    out = Path("renders") / name
    results = run_scenario(
        scenario,
        list(BACKENDS),
        out,
        model=model_params_for(scenario, geometry="paper"),
        shaping=PipelineSettings(),
        video=VideoOptions(),  # the defaults of `run`'s video options
        force=True,
        progress=True,
        command=command,
    )
    report_run(scenario, BACKENDS, results, out)
    return 0


def run_figure(name: str, argv: Sequence[str] | None = None) -> None:
    """Run the figure script of scenario ``name`` and exit with the command line's exit status (2: a bad value,
    3: the run aborted, 4: no OpenGL for the videos, 130: interrupted). ``argv``: the script's arguments
    (default ``sys.argv[1:]``), which must be empty."""
    from snake.io.interrupt import install_sigterm_handler
    from snake.render.video import GLUnavailableError
    from snake.run.simulate import RunAborted

    argv = sys.argv[1:] if argv is None else list(argv)
    command = "python -m snake " + " ".join(figure_command(name))
    if argv:
        print(f"error: python -m snake.scenarios.{name} takes no options (got {' '.join(argv)}); "
              f"give them to `{command}` instead", file=sys.stderr)
        sys.exit(2)
    print(command, file=sys.stderr)
    install_sigterm_handler()  # SIGTERM unwinds like Ctrl-C: no temporary file is left behind
    try:
        status = _run(name, command)
    except ValueError as exc:
        print(f"error: {exc}", file=sys.stderr)
        status = 2
    except RunAborted as exc:
        print(f"error: {exc}", file=sys.stderr)
        status = 3
    except GLUnavailableError as exc:
        print(f"error: {exc}", file=sys.stderr)
        status = 4
    except KeyboardInterrupt:
        print("interrupted: outputs finished before the signal are complete", file=sys.stderr)
        status = 130
    sys.exit(status)
