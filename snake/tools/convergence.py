"""Timestep convergence of the comparison: rerun the MuJoCo side at half the physics timestep and report how
much each metric moved (``python -m snake compare DIR --convergence``).

The rerun, held to the resource bounds of snake.run.budget first (twice the run's physics steps), goes to
``DIR/half_timestep/mujoco.npz``; ``DIR/convergence.json`` holds both metric sets and, per
scalar metric, the absolute and relative change.
"""

from __future__ import annotations

import dataclasses
import os
from pathlib import Path

import numpy as np

from snake.analysis.compare import comparison_metrics, load_log
from snake.io.atomic import write_json, write_npz
from snake.model.query import unit_weight
from snake.run.pipeline import CommandPipeline
from snake.run.runner import check_inputs, load_config, make_backend, model_params_for, pipeline_settings_of
from snake.run.simulate import simulate

__all__ = ["convergence_study", "flatten_scalars", "metric_changes"]

#: Metrics reported in the summary (dotted paths into comparison_metrics()).
SUMMARY_KEYS = (
    "head_deviation_rms_m",
    "head_deviation_max_m",
    "heading_error_rms_rad",
    "slip_rms_all_m_s",
    "tracking_mujoco.position_rms_m",
    "relative_angle_deviation.joint2.rms_rad",
    "relative_angle_deviation.joint4.rms_rad",
    "tilt_max_deg",
)


def flatten_scalars(metrics: dict, prefix: str = "") -> dict[str, float]:
    """Nested metrics -> {dotted.key: float} for every scalar (lists become key[i])."""
    flat: dict[str, float] = {}
    for key, value in metrics.items():
        name = f"{prefix}{key}"
        if isinstance(value, dict):
            flat.update(flatten_scalars(value, name + "."))
        elif isinstance(value, list):
            for i, item in enumerate(value):
                if isinstance(item, (int, float)) and item is not None:
                    flat[f"{name}[{i}]"] = float(item)
        elif isinstance(value, (int, float)) and not isinstance(value, bool):
            flat[name] = float(value)
    return flat


def metric_changes(coarse: dict, fine: dict) -> dict[str, dict[str, float]]:
    """Per scalar metric: coarse, fine, absolute change, relative change in % of |fine| (None if fine = 0)."""
    a, b = flatten_scalars(coarse), flatten_scalars(fine)
    out = {}
    for key in sorted(a.keys() & b.keys()):
        change = b[key] - a[key]
        out[key] = {
            "coarse": a[key],
            "fine": b[key],
            "change": change,
            "relative_percent": float(100.0 * abs(change) / abs(b[key])) if b[key] != 0 else None,
        }
    return out


def convergence_study(out_dir: str | os.PathLike, *, progress: bool = True) -> dict:
    """Rerun MuJoCo at half the timestep of DIR's run; write DIR/convergence.json; return the report."""
    out = Path(out_dir)
    scenario, model, settings, config = load_config(out)
    model = model or model_params_for(scenario)
    fine_model = dataclasses.replace(
        model, timestep=model.timestep / 2, contact_timeconst=max(model.contact_timeconst, model.timestep)
    )
    # the rerun takes twice the run's physics steps: held to the resource bounds before it starts
    check_inputs(scenario, ["mujoco"], fine_model, None, out / "half_timestep")
    kin, coarse_log = load_log(out / "kinematic.npz"), load_log(out / "mujoco.npz")
    fine_log = simulate(
        scenario,
        make_backend("mujoco", scenario, fine_model, settings),
        pipeline=CommandPipeline(pipeline_settings_of(config), model, scenario.control_dt),
        progress=progress,
        label=f"{scenario.name} mujoco dt={fine_model.timestep:g}",
    )
    write_npz(out / "half_timestep" / "mujoco.npz", fine_log)
    weight = unit_weight(model)
    coarse = comparison_metrics(kin, coarse_log, unit_weight=weight)
    fine = comparison_metrics(kin, fine_log, unit_weight=weight)
    changes = metric_changes(coarse, fine)
    summary = {key: changes[key] for key in SUMMARY_KEYS if key in changes}
    head = np.linalg.norm(fine_log["omega"][:, :2] - coarse_log["omega"][:, :2], axis=1)
    report = {
        "timestep_coarse_s": model.timestep,
        "timestep_fine_s": fine_model.timestep,
        "contact_timeconst_s": fine_model.contact_timeconst,
        "head_path_change_max_m": float(head.max()),
        "summary": summary,
        "changes": changes,
        "coarse": coarse,
        "fine": fine,
    }
    report["summary"]["head_path_change_max_m"] = float(head.max())
    write_json(out / "convergence.json", report)
    return report
