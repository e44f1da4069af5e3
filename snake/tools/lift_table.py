"""Sinus-lifting against the planar law, from finished MuJoCo runs: ``python -m snake lift-table DIR...``.

For each DIR (the output of ``python -m snake run NAME --backend mujoco`` or ``both``), from its ``mujoco.npz``:
tracking (final head error, RMS after the approach), speed (mean head speed), slip (RMS over the units on the
ground, and over all units), energy (the motors' mechanical work, the integral of ``actuator_power``), the
roles' switches and their regularity (the coefficient of variation of the intervals between them), the ground's
normal force on lifted and on grounded units (mean per unit, and as a share of the units' weight), the share of
lifted unit-samples with a ring on the ground, the largest tilt and the pitch used. This is how
docs/sinus-lifting.md's verdict table is made; every number is computed here from the logs, nothing is copied.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from snake.analysis.run_dirs import add_dirs_argument, checked_dirs
from snake.io.tables import markdown_table

__all__ = ["lift_measures", "lift_table"]

SETTLED_S = 5.0  # s: the approach from the paper's initial heading (60 deg off) is over
TOUCH_N = 0.5  # N: a lifted unit with more normal force than this has a ring on the ground


def lift_measures(log: dict[str, np.ndarray], unit_weight: float) -> dict[str, float]:
    """The measures of the module docstring from one MuJoCo log (snake.io.log_schema fields; a planar law's log
    has no ``lifted``: every unit counts as grounded). unit_weight: N, one unit's weight."""
    t = log["t"]
    dt = float(t[1] - t[0])
    after = t >= SETTLED_S
    error = np.hypot(*(log["omega"][:, :2] - log["omega_d"][:, :2]).T)
    force = log["unit_normal_force"]
    lifted = log["lifted"] if "lifted" in log else np.zeros(force.shape, dtype=bool)
    grounded = ~lifted
    slip = log["slip"]
    switches = np.asarray(log.get("switch_times", np.zeros(0)), dtype=float)
    intervals = np.diff(switches)
    speed = np.hypot(*log["omegadot"][:, :2].T)
    on_lifted = force[lifted]
    return {
        "final_error_mm": 1e3 * float(error[-1]),
        "rms_error_mm": 1e3 * float(np.sqrt(np.mean(error[after] ** 2))),
        "max_error_mm": 1e3 * float(error[after].max()),
        "speed_mm_s": 1e3 * float(speed[after].mean()),
        "slip_grounded_mm_s": 1e3 * float(np.sqrt(np.mean(slip[grounded] ** 2))),
        "slip_all_mm_s": 1e3 * float(np.sqrt(np.mean(slip ** 2))),
        "work_J": float(log["actuator_power"].sum() * dt),
        "switches": int(switches.size),
        "interval_cv": float(intervals.std() / intervals.mean()) if intervals.size >= 2 else float("nan"),
        "lifted_share": float(lifted.mean()),
        "force_grounded_N": float(force[grounded].mean()),
        "force_lifted_N": float(on_lifted.mean()) if on_lifted.size else float("nan"),
        "grounded_over_weight": float(force[grounded].mean() / unit_weight),
        "lifted_touching": float((on_lifted > TOUCH_N).mean()) if on_lifted.size else float("nan"),
        "tilt_max_deg": float(np.degrees(np.abs(log["tilt"]).max())),
        "pitch_max_rad": float(np.abs(log["pitch"]).max()),
    }


def _unit_weight(run_dir: Path) -> float:
    from snake.model.query import unit_weight
    from snake.run.runner import load_config

    _, model, _, _ = load_config(run_dir)
    return unit_weight(model)


def lift_table(dirs: list[Path]) -> str:
    """One markdown row per run directory (its MuJoCo log)."""
    header = ("scenario", "final / RMS / max head error [mm]", "head speed [mm/s]", "slip grounded / all [mm/s]",
              "motor work [J]", "switches (interval CV)", "lifted unit-samples [%]",
              "normal force grounded / lifted [N] (grounded / unit weight)", "lifted with a ring down [%]",
              "tilt max [deg]", "pitch max [rad]")
    rows = []
    for d in dirs:
        config = json.loads((d / "config.json").read_text())
        path = d / "mujoco.npz"
        if not path.exists():
            raise ValueError(f"{path} not found: lift-table reads MuJoCo logs (run with --backend mujoco or both)")
        with np.load(path) as data:
            log = {k: data[k] for k in data.files}
        m = lift_measures(log, _unit_weight(d))
        nan = np.isnan
        rows.append((
            config.get("scenario_name", str(d)),
            f"{m['final_error_mm']:.1f} / {m['rms_error_mm']:.1f} / {m['max_error_mm']:.1f}",
            f"{m['speed_mm_s']:.1f}", f"{m['slip_grounded_mm_s']:.1f} / {m['slip_all_mm_s']:.1f}",
            f"{m['work_J']:.0f}", f"{m['switches']} ({m['interval_cv']:.2f})", f"{100 * m['lifted_share']:.0f}",
            f"{m['force_grounded_N']:.2f} / " + ("-" if nan(m["force_lifted_N"]) else f"{m['force_lifted_N']:.2f}")
            + f" ({m['grounded_over_weight']:.2f})",
            "-" if nan(m["lifted_touching"]) else f"{100 * m['lifted_touching']:.0f}",
            f"{m['tilt_max_deg']:.1f}", f"{m['pitch_max_rad']:.3f}",
        ))
    return markdown_table(header, rows)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake lift-table``."""
    add_dirs_argument(parser)


def run(args: argparse.Namespace) -> int:
    """``python -m snake lift-table``: the table of the module docstring."""
    print(lift_table(checked_dirs(args.dirs)))
    return 0
