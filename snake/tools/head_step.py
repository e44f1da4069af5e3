"""The head over a step, measured: how far the head and the body of MuJoCo runs got on ``steps:HEIGHT``.

``python -m snake.tools.head_step DIR [DIR ...]`` reads the MuJoCo log of each run folder (``mujoco.npz``, or
``mujoco.incomplete.npz`` of a run stopped by a tip-over) and its config.json, and prints one markdown row per
run (docs/sinus-lifting.md, "The head over a step"). The first step's face is at x = TERRAIN_X0 (0.5 m), its top
ends STEP_LENGTH (0.5 m) further on (snake.model.terrain).

Columns: the head point's largest x [m]; the first time the whole head link is past the face (head point
x > x0 + 2l: the head is on the step) and the first time the head point is past the first step's top
(x > x0 + STEP_LENGTH); the largest x of unit 1's centre (its ring is what meets the face next); the snake
centre's progress along the path (snake.tools.terrain_study.progress); the final head error; the largest unit
tilt (the backend's tilt check: a unit axis out of the ground plane); and, while the head lift is fully up (the
schedule's s = 1; with ``faces``, the samples whose logged lift is the head stage's pattern), the lowest clearance
of the head's support spheres above the ground beneath them (sphere bottom minus the terrain height at the
sphere's centre, from qpos through mj_kinematics).
"""

from __future__ import annotations

import argparse
import json
import math
from pathlib import Path

import mujoco
import numpy as np

from controllers.head_lift import stage_pattern
from snake.model import names
from snake.model.builder import build_model
from snake.model.terrain import STEP_LENGTH, TERRAIN_X0, max_height_in, parse_terrain
from snake.tools.terrain_study import final_tracking_error, progress

__all__ = ["read_run", "support_clearances", "head_step_row", "main"]

#: seconds between the samples whose support clearance is computed (mj_kinematics per sample)
CLEARANCE_DT = 0.05


def read_run(folder: str | Path) -> tuple[dict[str, np.ndarray], dict, bool]:
    """(log, config, completed) of a MuJoCo run folder: mujoco.npz, or the partial log of a stopped run."""
    folder = Path(folder)
    config = json.loads((folder / "config.json").read_text())
    path = folder / "mujoco.npz"
    completed = path.exists()
    if not completed:
        path = folder / "mujoco.incomplete.npz"
    with np.load(path) as data:
        log = {k: data[k] for k in data.files}
    return log, config, completed


def terrain_height(terrain: str, xy: np.ndarray) -> np.ndarray:
    """Height [m] of the ground at the points xy (k, 2) m (snake.model.terrain.max_height_in at each)."""
    t = parse_terrain(terrain)
    return np.array([max_height_in(t, p, p) for p in np.asarray(xy, dtype=float)])


def support_clearances(params, qpos: np.ndarray) -> np.ndarray:
    """Lowest point of each head support sphere above the ground beneath its centre [m]: (T, 3) for qpos
    (T, nq) of the model built from ``params`` (snake.model.params.ModelParams, its terrain included)."""
    model, _ = build_model(params)
    data = mujoco.MjData(model)
    ids = [mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.head_support_geom(k)) for k in range(3)]
    out = np.empty((qpos.shape[0], 3))
    for s, q in enumerate(qpos):
        data.qpos[:] = q
        mujoco.mj_kinematics(model, data)
        centres = data.geom_xpos[ids]
        out[s] = centres[:, 2] - model.geom_size[ids, 0] - terrain_height(params.terrain, centres[:, :2])
    return out


def head_step_row(folder: str | Path) -> dict:
    """The measured numbers of one run folder (module docstring)."""
    from snake.run.runner import load_config, model_params_for

    log, config, completed = read_run(folder)
    scenario, model, _, _ = load_config(folder)
    params = model or model_params_for(scenario)
    t = log["t"]
    head_x = log["omega"][:, 0]
    two_l = 2.0 * scenario.geometry.half_length

    def first(mask: np.ndarray) -> float:
        return float(t[np.argmax(mask)]) if mask.any() else math.nan

    up = np.zeros(t.size, dtype=bool)
    head = scenario.controller.kwargs.get("head_lift")
    if head is not None and head.triggered:  # the head stage fully up: its pattern exactly (s == 1.0 in the log)
        pattern, _ = stage_pattern(head, 0, log["lift"].shape[1], scenario.geometry.half_length)
        up = np.all(log["lift"] == pattern, axis=1)
    elif head is not None:
        s = np.array([head.scale(float(x))[0] for x in t])
        up = s >= 1.0
    stride = max(1, round(CLEARANCE_DT / scenario.control_dt))
    picked = np.flatnonzero(up)[::stride]
    clearance = support_clearances(params, log["qpos"][picked]).min() if picked.size else math.nan
    return {
        "run": Path(folder).name, "terrain": params.terrain, "completed": completed, "t_end_s": float(t[-1]),
        "head_x_max_m": float(head_x.max()),
        "head_on_step_s": first(head_x > TERRAIN_X0 + two_l),
        "head_past_top_s": first(head_x > TERRAIN_X0 + STEP_LENGTH),
        "unit1_x_max_m": float(log["unit_xy"][:, 0, 0].max()),
        "progress_m": progress(log), "final_error_m": final_tracking_error(log),
        "tilt_max_deg": float(np.degrees(np.abs(log["tilt"]).max())),
        "support_clearance_min_mm": 1e3 * float(clearance),
    }


COLUMNS = ("run", "terrain", "completed", "t_end_s", "head_x_max_m", "head_on_step_s", "head_past_top_s",
           "unit1_x_max_m", "progress_m", "final_error_m", "tilt_max_deg", "support_clearance_min_mm")


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(prog="python -m snake.tools.head_step", description=__doc__.splitlines()[0])
    parser.add_argument("runs", nargs="+", help="run folders of `python -m snake run ... --backend mujoco`")
    args = parser.parse_args(argv)
    print("| " + " | ".join(COLUMNS) + " |")
    print("|" + " --- |" * len(COLUMNS))
    for folder in args.runs:
        row = head_step_row(folder)
        cells = [f"{v:.3f}" if isinstance(v, float) and not isinstance(v, bool) else str(v) for v in
                 (row[c] for c in COLUMNS)]
        print("| " + " | ".join(cells) + " |")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
