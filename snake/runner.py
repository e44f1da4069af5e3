"""Run a scenario on one or more backends and write its outputs into a directory.

Outputs per backend NAME: ``NAME.npz`` (the log, fields in snake.simulate.LOG_FIELDS), ``NAME.png`` (the
paper-style figure); and ``config.json`` (the scenario, backends and software versions). Every file is written
atomically; existing outputs are only replaced with ``force=True``, checked before anything runs.
"""

from __future__ import annotations

import os
import platform
from collections.abc import Sequence
from pathlib import Path

import numpy as np

from snake.atomic import write_json, write_npz
from snake.backends.base import Backend
from snake.backends.kinematic import KinematicBackend
from snake.figures import plot_run
from snake.scenarios import Scenario
from snake.simulate import simulate

__all__ = ["BACKENDS", "make_backend", "prepare_output_dir", "run_scenario", "output_files", "summarize"]

BACKENDS = ("kinematic",)


def make_backend(name: str, scenario: Scenario) -> Backend:
    """The backend called ``name`` set up for ``scenario``."""
    if name == "kinematic":
        return KinematicBackend(half_length=scenario.geometry.half_length,
                                roll_radius=scenario.geometry.roll_radius, control_dt=scenario.control_dt)
    raise ValueError(f"unknown backend {name!r}; known: {', '.join(BACKENDS)}")


def output_files(out_dir: Path, backends: Sequence[str]) -> list[Path]:
    """The final paths a run writes."""
    files = [out_dir / "config.json"]
    for name in backends:
        files += [out_dir / f"{name}.npz", out_dir / f"{name}.png"]
    return files


def prepare_output_dir(out_dir: str | os.PathLike, backends: Sequence[str], *, force: bool) -> Path:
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
    existing = [p.name for p in output_files(out, backends) if p.exists()]
    if existing and not force:
        raise ValueError(f"--out {str(out)!r} already holds {', '.join(existing)}; pass --force to overwrite")
    return out


def run_scenario(scenario: Scenario, backends: Sequence[str], out_dir: str | os.PathLike, *,
                 force: bool = False, progress: bool = True, command: str | None = None) -> dict[str, dict]:
    """Run ``scenario`` on each backend, write the outputs; returns {backend: log}."""
    for name in backends:
        if name not in BACKENDS:
            raise ValueError(f"unknown backend {name!r}; known: {', '.join(BACKENDS)}")
    out = prepare_output_dir(out_dir, backends, force=force)
    write_json(out / "config.json", {
        "scenario": scenario.to_dict(),
        "backends": list(backends),
        "command": command,
        "versions": {"python": platform.python_version(), "numpy": np.__version__},
    })
    logs = {}
    for name in backends:
        log = simulate(scenario, make_backend(name, scenario), progress=progress)
        write_npz(out / f"{name}.npz", log)
        plot_run(log, half_length=scenario.geometry.half_length,
                 title=f"{scenario.name} ({name}): {scenario.title}", path=out / f"{name}.png")
        logs[name] = log
    return logs


def summarize(log: dict[str, np.ndarray], n_units: int) -> dict[str, float]:
    """Headline numbers of a run: final head error, min det(A^T A), joint 2/4 range, roll-rate range, switches."""
    err = log["omega"][-1] - log["omega_d"][-1]
    err[2] = (err[2] + np.pi) % (2 * np.pi) - np.pi
    return {
        "final_head_position_error_m": float(np.hypot(err[0], err[1])),
        "final_heading_error_rad": float(abs(err[2])),
        "min_det_ATA_m2": float(log["det_ATA"].min()),
        "joint2_range_rad": [float(log["phi"][:, 1].min()), float(log["phi"][:, 1].max())],
        "joint4_range_rad": [float(log["phi"][:, 3].min()), float(log["phi"][:, 3].max())],
        "max_abs_phi_rad": float(np.abs(log["phi"]).max()),
        "roll_rate_range_rad_s": [float(log["u"][:, n_units:].min()), float(log["u"][:, n_units:].max())],
        "switches": int(log["switch_times"].size),
        "max_residual_m_s": float(log["residual"].max()),
        "damped_steps": int(np.sum(log["damped"])),
    }


