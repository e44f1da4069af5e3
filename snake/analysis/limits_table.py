"""How the joints meet their range, from finished runs: ``python -m snake limits-table DIR...``.

For each DIR (the output of ``python -m snake run NAME --backend both``) and each backend's log in it: the share
of samples after 1 s at the pipeline's joint range (``phi_at_limit``), the share whose joint rates the pipeline
cut (``u_applied`` differs from ``u`` times the start ramp on a joint), the share the limit-aware resolution
scaled the task in and its smallest ``task_scale``, the share it saturated an input in, the final head error,
the smallest det(A^T A), the ring-to-ring contact force (MuJoCo), and how the joints move after 10 s (reversals
of direction of joints 2 and 4 per second, the largest joint range). This is how docs/limits.md's tables are
made; every number is computed here from the logs, nothing is copied.
"""

from __future__ import annotations

import argparse
import json
from pathlib import Path

import numpy as np

from snake.analysis.run_dirs import add_dirs_argument, checked_dirs
from snake.io.tables import markdown_table

__all__ = ["limit_measures", "limits_table"]

SETTLED_S = 1.0  # s: the start ramp (0.5 s) and the first approach to the range are over
SWING_FROM_S = 10.0  # s: the joints' motion after the initial shape change
REVERSAL_DEADBAND = 1e-3  # rad: a reversal needs a swing of at least this (joint4's direction changes)


def _reversals(x: np.ndarray, deadband: float = REVERSAL_DEADBAND) -> int:
    """Direction reversals of the series x (rad) that swing by more than ``deadband`` rad each."""
    count, direction, anchor = 0, 0, x[0] if x.size else 0.0
    for value in x:
        step = value - anchor
        if abs(step) < deadband:
            continue
        d = 1 if step > 0 else -1
        if direction and d != direction:
            count += 1
        direction, anchor = d, value
    return count


def limit_measures(log: dict[str, np.ndarray]) -> dict[str, float]:
    """The measures of the module docstring from one run's log (snake.io.log_schema fields)."""
    t = log["t"]
    n = log["phi"].shape[1]
    after = t >= SETTLED_S
    swing = t >= SWING_FROM_S
    ramp = log["command_ramp"][:, None]
    cut = np.any(np.abs(log["u_applied"][:, :n] - ramp * log["u"][:, :n]) > 1e-12, axis=1)
    task = log["task_scale"] if "task_scale" in log else np.ones(t.size)
    saturated = log["limit_saturated"] if "limit_saturated" in log else np.zeros(t.size, dtype=int)
    error = np.hypot(*(log["omega"][-1, :2] - log["omega_d"][-1, :2]))
    phi = log["phi"][swing]
    duration = max(float(t[swing][-1] - t[swing][0]), 1e-9) if swing.any() else float("nan")
    reversals = [_reversals(phi[:, j]) for j in (1, 3) if j < n] if swing.any() else []
    ring = log.get("ring_contact_force")
    return {
        "at_limit": float(log["phi_at_limit"][after].any(axis=1).mean()),
        "cut": float(cut[after].mean()),
        "scaled": float((task[after] < 1.0).mean()),
        "task_scale_min": float(task[after].min()),
        "saturated": float((saturated[after] > 0).mean()),
        "final_error_mm": 1000.0 * float(error),
        "det_min": float(np.nanmin(log["det_ATA"])),
        "max_abs_phi": float(np.abs(log["phi"]).max()),
        "ring_force_max_N": float(ring[after].max()) if ring is not None else float("nan"),
        "ring_force_mean_N": float(ring[after].sum(axis=1).mean()) if ring is not None else float("nan"),
        "reversals_per_s": float(sum(reversals) / len(reversals) / duration) if reversals else float("nan"),
        "joint_range_max": float((phi.max(axis=0) - phi.min(axis=0)).max()) if swing.any() else float("nan"),
    }


def limits_table(dirs: list[Path]) -> str:
    """One markdown row per run directory and backend log."""
    header = ("scenario", "geometry", "limits", "backend", "at range [%]", "rates cut [%]", "task scaled [%] (min)",
              "saturated [%]", "final head error [mm]", "min det(A^T A) [m^2]", "max abs(phi) [rad]",
              "ring force max / mean [N]", "reversals j2, j4 [1/s]", "largest joint range [rad]")
    rows = []
    for d in dirs:
        config = json.loads((d / "config.json").read_text())
        pipeline = config.get("pipeline", {})
        limits = pipeline.get("limits", "clip")
        for backend in ("kinematic", "mujoco"):
            path = d / f"{backend}.npz"
            if not path.exists():
                continue
            with np.load(path) as data:
                m = limit_measures({k: data[k] for k in data.files})
            rows.append((
                config.get("scenario_name", str(d)), f"`{config.get('geometry') or 'paper'}`", limits, backend, f"{100 * m['at_limit']:.1f}", f"{100 * m['cut']:.1f}",
                f"{100 * m['scaled']:.1f} ({m['task_scale_min']:.2f})", f"{100 * m['saturated']:.1f}",
                f"{m['final_error_mm']:.3g}", f"{m['det_min']:.2e}", f"{m['max_abs_phi']:.3f}",
                "-" if np.isnan(m["ring_force_max_N"]) else f"{m['ring_force_max_N']:.2f} / {m['ring_force_mean_N']:.3f}",
                f"{m['reversals_per_s']:.2f}", f"{m['joint_range_max']:.3f}",
            ))
    return markdown_table(header, rows)


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake limits-table``."""
    add_dirs_argument(parser)


def run(args: argparse.Namespace) -> int:
    """``python -m snake limits-table``: the table of the module docstring."""
    print(limits_table(checked_dirs(args.dirs)))
    return 0
