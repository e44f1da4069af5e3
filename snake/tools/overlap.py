"""Ring overlap of a logged run, measured independently of the run: pose logged qpos on a committed scene file
(default ``models/scene7.xml``) and ask MuJoCo's ``mj_geomDistance`` for the deepest overlap between the
rollers of neighbouring units.

``python -m snake overlap DIR [--model models/scene7.xml] [--every 5]`` reads ``DIR/mujoco.npz`` (its ``qpos``
field) and prints the deepest overlap, the share of samples with an overlapping pair and the joint where it is
deepest. The model is read from the file, not built by snake.model.builder, so the check does not trust the
simulator's own model: the file must have the run's nq (same n, N and layout).
"""

from __future__ import annotations

import argparse
import itertools
import json
import sys
from dataclasses import dataclass
from pathlib import Path

import mujoco
import numpy as np

from snake.model import names

__all__ = ["RingOverlap", "ring_overlap", "neighbour_roller_pairs", "DEFAULT_MODEL"]

DEFAULT_MODEL = Path("models") / "scene7.xml"
_DISTMAX = 1.0  # m: mj_geomDistance's search cut-off, far beyond any ring


@dataclass(frozen=True, kw_only=True)
class RingOverlap:
    """Deepest overlap [m] between rollers of neighbouring units over the sampled poses.

    depth: (S,) m per sampled pose, max over neighbour pairs of max(0, -distance); sample_index: (S,) int, the
    log rows sampled; deepest: m, depth.max(); overlapping_fraction: share of sampled poses with depth > 0;
    deepest_joint: paper joint number of the deepest overlap (the joint between code units i - 1 and i is
    paper joint i + 1), 0 if none.
    """

    depth: np.ndarray
    sample_index: np.ndarray
    deepest: float
    overlapping_fraction: float
    deepest_joint: int

    def summary(self) -> dict:
        return {
            "deepest_overlap_m": self.deepest,
            "overlapping_fraction": self.overlapping_fraction,
            "deepest_joint": self.deepest_joint,
            "samples": int(self.depth.size),
        }


def neighbour_roller_pairs(model: mujoco.MjModel) -> list[tuple[int, list[int], list[int]]]:
    """[(i, roller geom ids of unit i - 1, of unit i)] for every pair of neighbouring units, by name."""
    rings = []
    for i in itertools.count():
        if mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_BODY, names.unit_body(i)) < 0:
            break
        ring = []
        for j in itertools.count():
            g = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_GEOM, names.roller_geom(i, j))
            if g < 0:
                break
            ring.append(g)
        rings.append(ring)
    return [(i, rings[i - 1], rings[i]) for i in range(1, len(rings))]


def ring_overlap(qpos: np.ndarray, model_path: str | Path = DEFAULT_MODEL, *, every: int = 5) -> RingOverlap:
    """Deepest roller-roller overlap of neighbouring units at every ``every``-th row of ``qpos`` (T, nq)."""
    model = mujoco.MjModel.from_xml_path(str(model_path))
    qpos = np.asarray(qpos, dtype=float)
    if qpos.ndim != 2 or qpos.shape[1] != model.nq:
        raise ValueError(f"qpos has shape {qpos.shape}; {model_path} needs (T, {model.nq})")
    if not isinstance(every, int) or every < 1:
        raise ValueError(f"every = {every!r}: need an integer >= 1")
    data = mujoco.MjData(model)
    pairs = neighbour_roller_pairs(model)
    rbound = model.geom_rbound
    rows = np.arange(0, qpos.shape[0], every)
    depth = np.zeros(rows.size)
    joint_of = np.zeros(rows.size, dtype=int)
    for s, row in enumerate(rows):
        data.qpos[:] = qpos[row]
        mujoco.mj_kinematics(model, data)
        for i, ring_a, ring_b in pairs:
            xa, xb = data.geom_xpos[ring_a], data.geom_xpos[ring_b]
            reach = rbound[ring_a][:, None] + rbound[ring_b][None, :]
            for ja, jb in np.argwhere(np.linalg.norm(xa[:, None] - xb[None, :], axis=2) < reach):
                d = mujoco.mj_geomDistance(model, data, ring_a[ja], ring_b[jb], _DISTMAX, None)
                if -d > depth[s]:
                    depth[s], joint_of[s] = -d, i + 1
    k = int(np.argmax(depth)) if depth.size else 0
    return RingOverlap(
        depth=depth,
        sample_index=rows,
        deepest=float(depth.max()) if depth.size else 0.0,
        overlapping_fraction=float(np.mean(depth > 0.0)) if depth.size else 0.0,
        deepest_joint=int(joint_of[k]) if depth.size and depth[k] > 0 else 0,
    )


def add_arguments(parser: argparse.ArgumentParser) -> None:
    """The options of ``python -m snake overlap``."""
    parser.add_argument("dir", type=Path, help="output directory of a `run --backend mujoco` (or both)")
    parser.add_argument(
        "--model", type=Path, default=DEFAULT_MODEL, help="scene file to pose (default %(default)s)"
    )
    parser.add_argument("--every", type=int, default=5, help="use every k-th logged sample (default 5)")


def run(args: argparse.Namespace) -> int:
    """``python -m snake overlap DIR``: deepest overlap of neighbouring rings in DIR/mujoco.npz."""
    log = args.dir / "mujoco.npz"
    if not log.exists():
        raise ValueError(
            f"{log} not found: run `python -m snake run SCENARIO --backend mujoco --out {args.dir}` first"
        )
    with np.load(log) as z:
        qpos = z["qpos"]
    result = ring_overlap(qpos, args.model, every=args.every)
    print(json.dumps({"dir": str(args.dir), "model": str(args.model), **result.summary()}))
    return 0


if __name__ == "__main__":  # alias of `python -m snake overlap`
    from snake.cli import main

    sys.exit(main(["overlap", *sys.argv[1:]]))
