"""Paper-style figures of a run (the layout of Fig. 7-12): the snake drawn at regular intervals in the x-y
plane with the desired head path, joints 2 and 4 over time, and det(A^T A) over time, plus the roll rates."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from snake.core.kinematics import joint_positions  # noqa: E402
from snake.io.atomic import atomic_path  # noqa: E402

__all__ = ["plot_run", "snake_polyline"]


def snake_polyline(omega: np.ndarray, phi: np.ndarray, l: float) -> np.ndarray:
    """Head point followed by joints 1..n+1: (n + 2, 2) m, the snake's centre line."""
    return np.vstack([np.asarray(omega)[:2], joint_positions(omega, phi, l)])


def plot_run(
    log: dict[str, np.ndarray],
    *,
    half_length: float,
    title: str,
    path: str | os.PathLike,
    n_snapshots: int = 12,
    joints: tuple[int, int] = (2, 4),
) -> Path:
    """Write the figure of one run to ``path`` (PNG, atomically). joints: paper joint numbers (1-based)."""
    t = log["t"]
    fig = plt.figure(figsize=(13, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=(1.1, 1))
    ax_xy = fig.add_subplot(grid[0, :])
    picks = np.linspace(0, t.size - 1, n_snapshots).round().astype(int)
    colours = plt.cm.viridis(np.linspace(0, 1, picks.size))
    for k, colour in zip(picks, colours, strict=True):
        line = snake_polyline(log["omega"][k], log["phi"][k], half_length)
        ax_xy.plot(line[:, 0], line[:, 1], "-", color=colour, lw=1.5)
        ax_xy.plot(line[0, 0], line[0, 1], "o", color=colour, ms=4)
    ax_xy.plot(log["omega_d"][:, 0], log["omega_d"][:, 1], "r--", lw=1, label="desired head path")
    ax_xy.plot(log["omega"][:, 0], log["omega"][:, 1], "k-", lw=0.8, alpha=0.6, label="head path")
    ax_xy.set_aspect("equal", adjustable="datalim")
    ax_xy.set_xlabel("x [m]")
    ax_xy.set_ylabel("y [m]")
    ax_xy.set_title(
        f"(a) shape every {t[picks[1]] - t[picks[0]]:.1f} s (dot: head point)"
        if picks.size > 1
        else "(a) shape"
    )
    ax_xy.legend(loc="best", fontsize=8)
    ax_xy.grid(alpha=0.3)

    ax_phi = fig.add_subplot(grid[1, 0])
    for j in joints:
        ax_phi.plot(t, log["phi"][:, j - 1], label=f"joint {j}")
    ax_phi.set_ylabel("phi [rad]")
    ax_phi.set_xlabel("t [s]")
    ax_phi.set_title("(b) relative joint angles")
    ax_phi.legend(fontsize=8)
    ax_phi.grid(alpha=0.3)

    ax_det = fig.add_subplot(grid[1, 1], sharex=ax_phi)
    ax_det.semilogy(t, np.maximum(log["det_ATA"], 1e-18), label="all rows")
    if "det_ATA_motion" in log and np.any(np.isfinite(log["det_ATA_motion"])):
        ax_det.semilogy(t, np.maximum(log["det_ATA_motion"], 1e-18), lw=0.8, label="motion group")
    ax_det.set_ylabel("det(A^T A) [m^2]")
    ax_det.set_xlabel("t [s]")
    ax_det.set_title("(c) singularity measure")
    ax_det.legend(fontsize=8)
    ax_det.grid(alpha=0.3)

    ax_roll = fig.add_subplot(grid[1, 2], sharex=ax_phi)
    n = log["phi"].shape[1]
    ax_roll.plot(t, log["u"][:, n:], lw=0.8)
    ax_roll.set_ylabel("roll rate [rad/s]")
    ax_roll.set_title(
        "(d) roll rates (black: motion group)"
        if "motion_group" in log and np.any(log["motion_group"] >= 0)
        else "(d) roll rates"
    )
    ax_roll.set_xlabel("t [s]")
    ax_roll.grid(alpha=0.3)
    if "motion_group" in log and np.any(log["motion_group"] >= 0):
        ax_grp = ax_roll.twinx()
        ax_grp.step(t, log["motion_group"] + 1, "k-", lw=0.6, where="post")
        ax_grp.set_ylabel("motion group")
    fig.suptitle(title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(path)
