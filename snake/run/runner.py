"""Run a scenario on one or more backends and write its outputs into a directory.

Outputs per backend NAME: ``NAME.npz`` (the log, fields in snake.io.log_schema), ``NAME.png`` (the
paper-style figure; a lifting law's MuJoCo run adds ``NAME_lift.png``, the ground normal force per unit);
and ``config.json`` (the scenario, backends and software versions). Every file is written
atomically; existing outputs are only replaced with ``force=True``, checked before anything runs.
"""

from __future__ import annotations

import contextlib
import dataclasses
import json
import math
import os
import platform
from collections.abc import Sequence
from pathlib import Path
from typing import Any

import mujoco
import numpy as np

from snake.analysis.compare import compare_dir
from snake.backends.base import Backend
from snake.backends.kinematic import KinematicBackend
from snake.backends.mujoco_backend import MujocoBackend, MujocoSettings, check_rates
from snake.core.angles import wrap_angle
from snake.io.atomic import write_json, write_npz
from snake.model.params import GEOMETRIES, ModelParams
from snake.model.query import unit_weight
from snake.render.figures import plot_run
from snake.render.lift_figure import plot_lift
from snake.render.scenario_video import RunVideos
from snake.render.video import GLUnavailableError, VideoOptions, gl_unavailable_reason
from snake.run.budget import Limits, RunEstimate, check_run, check_sizes, estimate_run
from snake.run.pipeline import CommandPipeline, PipelineSettings
from snake.run.simulate import RunAborted, simulate
from snake.scenarios import SCENARIOS, Scenario, get_scenario
from snake.scenarios.files import parse_scenario_text

__all__ = [
    "BACKENDS",
    "make_backend",
    "model_params_for",
    "scenario_for_geometry",
    "prepare_output_dir",
    "check_inputs",
    "run_scenario",
    "output_files",
    "summarize",
    "load_config",
    "pipeline_settings_of",
    "compare_existing",
]

BACKENDS = ("kinematic", "mujoco")


def model_params_for(scenario: Scenario, *, geometry: str | None = None, **overrides: Any) -> ModelParams:
    """The MuJoCo model of ``scenario``'s geometry (n, l, R), other fields default unless overridden; with
    ``geometry`` (a preset of snake.model.params.GEOMETRIES) that preset's fields, whose R must then be the
    scenario's (see :func:`scenario_for_geometry`)."""
    g = scenario.geometry
    if geometry is None:
        return ModelParams(n_units=g.n_units, half_length=g.half_length, roll_radius=g.roll_radius, **overrides)
    if geometry not in GEOMETRIES:
        raise ValueError(f"geometry {geometry!r} is unknown; known: {', '.join(GEOMETRIES)}")
    params = ModelParams(n_units=g.n_units, half_length=g.half_length, **{**GEOMETRIES[geometry], **overrides})
    if params.roll_radius != g.roll_radius:
        raise ValueError(
            f"geometry {geometry!r} has roll_radius {params.roll_radius:g} m but the scenario's controller "
            f"uses {g.roll_radius:g} m: pass scenario_for_geometry(scenario, {geometry!r})"
        )
    return params


def scenario_for_geometry(scenario: Scenario, geometry: str) -> Scenario:
    """``scenario`` with the roll radius R of geometry preset ``geometry``, so that the control law's eq. (5)-(7)
    use the R of the robot it drives (l is the same in every preset)."""
    if geometry not in GEOMETRIES:
        raise ValueError(f"--geometry {geometry!r} is unknown; known: {', '.join(GEOMETRIES)}")
    preset = GEOMETRIES[geometry]
    g = dataclasses.replace(scenario.geometry, roll_radius=preset["roll_radius"])
    return scenario if g == scenario.geometry else scenario.replace(geometry=g)


def make_backend(
    name: str, scenario: Scenario, model: ModelParams | None = None, settings: MujocoSettings | None = None
) -> Backend:
    """The backend called ``name`` set up for ``scenario`` (model/settings: MuJoCo only)."""
    if name == "kinematic":
        return KinematicBackend(
            half_length=scenario.geometry.half_length,
            roll_radius=scenario.geometry.roll_radius,
            control_dt=scenario.control_dt,
        )
    if name == "mujoco":
        return MujocoBackend(
            params=model or model_params_for(scenario), control_dt=scenario.control_dt, settings=settings
        )
    raise ValueError(f"unknown backend {name!r}; known: {', '.join(BACKENDS)} or both")


def output_files(out_dir: Path, backends: Sequence[str], video: bool = False) -> list[Path]:
    """The final paths a run writes."""
    files = [out_dir / "config.json"]
    for name in backends:
        files += [out_dir / f"{name}.npz", out_dir / f"{name}.png"] + (
            [out_dir / f"{name}.mp4"] if video else []
        )
    if set(BACKENDS) <= set(backends):
        files += [out_dir / "comparison.json", out_dir / "comparison.png"]
    return files


def prepare_output_dir(
    out_dir: str | os.PathLike, backends: Sequence[str], *, force: bool, video: bool = False
) -> Path:
    """Create ``out_dir`` and check it is writable and that no output would be overwritten without force."""
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise ValueError(f"--out {str(out)!r} exists and is not a directory")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise ValueError(f"--out {str(out)!r} cannot be created: {exc.strerror}") from None
    if not os.access(out, os.W_OK | os.X_OK):
        raise ValueError(f"--out {str(out)!r} is not writable")
    existing = [p.name for p in output_files(out, backends, video) if p.exists()]
    if existing and not force:
        raise ValueError(f"--out {str(out)!r} already holds {', '.join(existing)}; pass --force to overwrite")
    return out


def check_inputs(
    scenario: Scenario,
    backends: Sequence[str],
    model: ModelParams,
    video: VideoOptions | None = None,
    out_dir: str | os.PathLike | None = None,
    limits: Limits | None = None,
    *,
    bounds: bool = True,
) -> RunEstimate:
    """Every check :func:`run_scenario` makes of its inputs before it touches ``out_dir`` (except GL for video):
    the backend names, flat ground on the ideal backend, the MuJoCo rates and geometry, the supported units and
    (``bounds``) the resource bounds of snake.run.budget (``limits``, default from the environment). ValueError
    (one line) for the first that fails; the run's :class:`~snake.run.budget.RunEstimate` otherwise (with
    ``bounds=False`` whatever it is: a sweep holds many runs' estimates to the bounds together)."""
    for name in backends:
        if name not in BACKENDS:
            raise ValueError(f"unknown backend {name!r}; known: {', '.join(BACKENDS)} or both")
    if "kinematic" in backends and model.terrain != "flat":
        raise ValueError(
            f"the kinematic backend models flat ground only; terrain {model.terrain!r} needs --backend mujoco"
        )
    if model.robot == "wheeled" and getattr(scenario.make_controller(), "lifts", False):
        raise ValueError(f"scenario {scenario.name!r}: its law lifts units with the pitch joints; the wheeled robot "
                         "has none (--robot omni)")
    if "mujoco" in backends:
        check_rates(scenario.control_dt, model.timestep)
        g = scenario.geometry
        ours = (model.n_units, model.half_length, model.roll_radius)
        theirs = (g.n_units, g.half_length, g.roll_radius)
        if ours != theirs:
            raise ValueError(
                f"model (n_units, half_length, roll_radius) = {ours} must equal the scenario's {theirs}"
            )
    if not bounds:
        check_sizes(scenario.geometry.n_units, backends)
        return estimate_run(scenario, backends, model, video)
    # sizes, steps, memory, frames, disk (snake.run.budget)
    return check_run(scenario, backends, model, video, out_dir, limits)


def run_scenario(
    scenario: Scenario,
    backends: Sequence[str],
    out_dir: str | os.PathLike,
    *,
    model: ModelParams | None = None,
    settings: MujocoSettings | None = None,
    shaping: PipelineSettings | None = None,
    video: VideoOptions | None = None,
    force: bool = False,
    progress: bool = True,
    command: str | None = None,
    scenario_file: dict[str, str] | None = None,
) -> dict[str, dict]:
    """Run ``scenario`` on each backend and write the outputs; with both backends also the comparison, with
    ``video`` an MP4 per backend; ``scenario_file`` ({"path", "content"} of a scenario file) is recorded in
    config.json, from which :func:`load_config` rebuilds the scenario.
    Returns {backend: log} (and "comparison": metrics when both ran). Every backend gets its command through
    the same pipeline (``shaping``, default PipelineSettings(), for the robot ``model``). Everything that can be
    checked (names, sizes and resource bounds of snake.run.budget, output directory, GL for video) is checked
    before anything runs."""
    model = model or model_params_for(scenario)
    settings = settings or MujocoSettings()
    shaping = shaping or PipelineSettings()
    check_inputs(scenario, backends, model, video, out_dir)
    if video is not None and (reason := gl_unavailable_reason()) is not None:
        raise GLUnavailableError(f"video was asked for but {reason}")
    out = prepare_output_dir(out_dir, backends, force=force, video=video is not None)
    catalog = SCENARIOS.get(scenario.name)
    write_json(
        out / "config.json",
        {
            "scenario_name": scenario.name,
            "scenario_overrides": {
                f: getattr(scenario, f)
                for f in ("duration", "control_dt")
                if catalog is None or getattr(scenario, f) != getattr(catalog, f)
            },
            "scenario": scenario.to_dict(),
            "scenario_file": scenario_file,
            "geometry": model.geometry,
            "backends": list(backends),
            "model": model.as_dict(),
            "pipeline": dataclasses.asdict(shaping),
            "mujoco_settings": dataclasses.asdict(settings) if "mujoco" in backends else None,
            "video": dataclasses.asdict(video) if video is not None else None,
            "command": command,
            "versions": {
                "python": platform.python_version(),
                "numpy": np.__version__,
                "mujoco": mujoco.__version__,
            },
        },
    )
    results: dict[str, dict] = {}
    with contextlib.ExitStack() as stack:
        # the videos render in other processes while the next backend simulates (snake.render.scenario_video)
        videos = None if video is None else stack.enter_context(RunVideos(
            out, backends, scenario_name=scenario.name, params=model, options=video, progress=progress))
        for name in backends:
            try:
                log = simulate(
                    scenario,
                    make_backend(name, scenario, model, settings),
                    pipeline=CommandPipeline(shaping, model, scenario.control_dt),
                    progress=progress,
                    label=f"{scenario.name} {name}",
                )
            except RunAborted as exc:
                partial = write_npz(out / f"{name}.incomplete.npz", exc.log)
                t_last = f"t = {exc.log['t'][-1]:.3f} s" if exc.log["t"].size else "the start (no samples)"
                raise RunAborted(f"{exc}; the log up to {t_last} is in {partial}", exc.log, exc.cause) from None
            results[name] = log
            if videos is not None:
                videos.submit_ready(results)
            write_npz(out / f"{name}.npz", log)
            plot_run(
                log,
                half_length=scenario.geometry.half_length,
                title=f"{scenario.name} ({name}): {scenario.title}",
                path=out / f"{name}.png",
            )
            if "lifted" in log and "unit_normal_force" in log:  # a lifting law on MuJoCo: where the load goes
                plot_lift(log, path=out / f"{name}_lift.png", unit_weight=unit_weight(model),
                          title=f"{scenario.name} ({name}): {scenario.title}")
        if set(BACKENDS) <= set(backends):
            results["comparison"] = compare_dir(
                out,
                half_length=scenario.geometry.half_length,
                unit_weight=unit_weight(model),
                title=f"{scenario.name}: kinematic vs MuJoCo",
            )
        if videos is not None:
            results["video"] = videos.finish()
    return results


def load_config(out_dir: str | os.PathLike) -> tuple[Scenario, ModelParams | None, MujocoSettings, dict]:
    """Scenario, model and MuJoCo settings of the run in ``out_dir`` (from its config.json); the command
    pipeline's settings are :func:`pipeline_settings_of` the returned config."""
    path = Path(out_dir) / "config.json"
    if not path.exists():
        raise ValueError(f"{path} not found: is {out_dir} the output directory of `python -m snake run`?")
    config = json.loads(path.read_text())
    if config.get("scenario_file"):
        recorded = config["scenario_file"]
        base = parse_scenario_text(recorded["content"], source=recorded["path"], name=config["scenario_name"])
        scenario = base.scenario
    else:
        scenario = get_scenario(config["scenario_name"])
    scenario = scenario.replace(**config.get("scenario_overrides", {}))
    if config.get("geometry") in GEOMETRIES:
        scenario = scenario_for_geometry(scenario, config["geometry"])
    model = None
    if config.get("model"):
        fields = {k: tuple(v) if isinstance(v, list) else v for k, v in config["model"].items()}
        model = ModelParams(**fields)
    settings = MujocoSettings(**(config.get("mujoco_settings") or {}))
    return scenario, model, settings, config


def pipeline_settings_of(config: dict) -> PipelineSettings:
    """The command-pipeline settings recorded in a run's config.json (its ``pipeline`` entry); a run recorded
    before the ``limits`` setting existed clipped its joints (``limits="clip"``)."""
    return PipelineSettings(**{"limits": "clip", **config["pipeline"]})


def compare_existing(out_dir: str | os.PathLike, limits: str | None = None) -> dict:
    """Recompute DIR/comparison.json and .png from the logs of a finished `run --backend both`; ``limits``
    (avoid or clip, None: any) must be how those logs were run (ValueError otherwise: compare reads the logs,
    it does not rerun them)."""
    scenario, model, _, config = load_config(out_dir)
    recorded = pipeline_settings_of(config).limits
    if limits is not None and limits != recorded:
        raise ValueError(f"{out_dir} was run with --limits {recorded}, not {limits}: rerun it with `python -m snake "
                         f"run {scenario.name} --backend both --limits {limits} --out {out_dir} --force`")
    model = model or model_params_for(scenario)
    return compare_dir(
        out_dir,
        half_length=scenario.geometry.half_length,
        unit_weight=unit_weight(model),
        title=f"{scenario.name}: kinematic vs MuJoCo",
    )


def summarize(log: dict[str, np.ndarray], n_units: int) -> dict[str, float]:
    """Headline numbers of a run: final head error, min det(A^T A), joint 2/4 range, roll-rate range, switches."""
    err = log["omega"][-1] - log["omega_d"][-1]
    err[2] = wrap_angle(err[2])
    return {
        "final_head_position_error_m": float(np.hypot(err[0], err[1])),
        "final_heading_error_rad": float(abs(err[2])),
        "min_det_ATA_m2": float(log["det_ATA"].min()),
        "joint2_range_rad": _joint_range(log, 2),
        "joint4_range_rad": _joint_range(log, 4),
        "max_abs_phi_rad": float(np.abs(log["phi"]).max()),
        "roll_rate_range_rad_s": [float(log["u"][:, n_units:].min()), float(log["u"][:, n_units:].max())],
        "switches": int(log["switch_times"].size),
        "max_residual_m_s": float(log["residual"].max()),
        "damped_steps": int(np.sum(log["damped"])),
    }


def _joint_range(log: dict[str, np.ndarray], joint: int) -> list[float]:
    """[min, max] rad of paper joint ``joint`` (1-based) over the run; [nan, nan] where the snake has fewer."""
    if joint > log["phi"].shape[1]:
        return [math.nan, math.nan]
    return [float(log["phi"][:, joint - 1].min()), float(log["phi"][:, joint - 1].max())]
