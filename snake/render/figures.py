"""Paper-style figures of a run (the layout of Fig. 7-12): the snake drawn at regular intervals in the x-y
plane with the desired head path, joints 2 and 4 over time, and det(A^T A) over time, plus the roll rates."""

from __future__ import annotations

import os
from pathlib import Path

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from snake.core.kinematics import snake_polyline  # noqa: E402  (re-exported: figures.snake_polyline)
from snake.io.atomic import atomic_path  # noqa: E402

__all__ = ["plot_run", "plot_comparison", "plot_paper_layout", "snake_polyline"]

KINEMATIC_STYLE = {"color": "tab:blue", "lw": 3.5, "alpha": 0.35, "solid_capstyle": "round"}
"""The ideal snake: wide, light and solid, so the MuJoCo line drawn over it stays visible where they agree."""
MUJOCO_STYLE = {"color": "tab:red", "lw": 1.1, "ls": "--"}
"""The MuJoCo snake: thin, dark and dashed."""


def plot_run(
    log: dict[str, np.ndarray],
    *,
    half_length: float,
    title: str,
    path: str | os.PathLike,
    n_snapshots: int = 12,
    joints: tuple[int, int] = (2, 4),
) -> Path:
    """Write the figure of one run to ``path`` (PNG, atomically). joints: paper joint numbers (1-based).

    (a) the snake every duration / (n_snapshots - 1) s, coloured by time (colour bar), with the head path and the
    desired one; (b) joints; (c) det(A^T A) of eq. (6); (d) the roll rates of every unit (u2 of the law)."""
    t = log["t"]
    fig = plt.figure(figsize=(13, 7.5), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=(1.1, 1))
    ax_xy = fig.add_subplot(grid[0, :])
    picks = np.linspace(0, t.size - 1, n_snapshots).round().astype(int)
    norm = matplotlib.colors.Normalize(vmin=float(t[0]), vmax=float(t[-1]) if t[-1] > t[0] else float(t[0]) + 1)
    colours = plt.cm.viridis(norm(t[picks]))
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
    fig.colorbar(plt.cm.ScalarMappable(norm=norm, cmap="viridis"), ax=ax_xy, label="t [s]", pad=0.01, aspect=30)

    ax_phi = fig.add_subplot(grid[1, 0])
    for j in (j for j in joints if j <= log["phi"].shape[1]):  # a snake of n = 3 has no joint 4
        ax_phi.plot(t, log["phi"][:, j - 1], label=rf"$\phi_{j}$")
    ax_phi.set_ylabel(r"$\phi_j$ [rad]")
    ax_phi.set_xlabel("t [s]")
    ax_phi.set_title("(b) relative joint angles")
    ax_phi.legend(fontsize=8)
    ax_phi.grid(alpha=0.3)

    ax_det = fig.add_subplot(grid[1, 1], sharex=ax_phi)
    ax_det.semilogy(t, np.maximum(log["det_ATA"], 1e-18), label="all rows")
    if "det_ATA_motion" in log and np.any(np.isfinite(log["det_ATA_motion"])):
        ax_det.semilogy(t, np.maximum(log["det_ATA_motion"], 1e-18), lw=0.8, label="motion group")
    ax_det.set_ylabel(r"$\det(A^{\mathsf{T}}A)$ [m$^2$]")
    ax_det.set_xlabel("t [s]")
    ax_det.set_title("(c) singularity measure")
    ax_det.legend(fontsize=8)
    ax_det.grid(alpha=0.3)

    ax_roll = fig.add_subplot(grid[1, 2], sharex=ax_phi)
    n = log["phi"].shape[1]
    for i in range(n):
        ax_roll.plot(t, log["u"][:, n + i], lw=0.8, label=f"unit {i + 1}")
    ax_roll.legend(fontsize=6, ncol=min(n, 5), loc="upper center", bbox_to_anchor=(0.5, -0.16), frameon=False)
    ax_roll.set_ylabel(r"roll rate $\dot\gamma_i$ [rad/s]")
    ax_roll.set_title(
        "(d) roll rates (grey: motion group)"
        if "motion_group" in log and np.any(log["motion_group"] >= 0)
        else "(d) roll rates"
    )
    ax_roll.set_xlabel("t [s]")
    ax_roll.grid(alpha=0.3)
    if "motion_group" in log and np.any(log["motion_group"] >= 0):
        ax_grp = ax_roll.twinx()
        groups = int(log["motion_group"].max()) + 1
        ax_grp.step(t, log["motion_group"] + 1, "k-", lw=0.5, alpha=0.5, where="post")
        ax_grp.set_yticks(range(1, groups + 1))
        ax_grp.set_ylabel("motion group")
    fig.suptitle(title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=110, format="png")
    plt.close(fig)
    return Path(path)


def plot_comparison(
    kin: dict[str, np.ndarray],
    mj: dict[str, np.ndarray],
    *,
    half_length: float,
    title: str,
    path: str | os.PathLike,
    n_snapshots: int = 6,
    joints: tuple[int, int] = (2, 4),
) -> Path:
    """Overlay of both backends: head paths and snakes at the same instants, joint traces, slip per unit."""
    T = min(kin["t"].size, mj["t"].size)
    t = kin["t"][:T]
    fig = plt.figure(figsize=(13, 8), layout="constrained")
    grid = fig.add_gridspec(2, 3, height_ratios=(1.1, 1))
    ax = fig.add_subplot(grid[0, :])
    picks = np.linspace(0, T - 1, n_snapshots).round().astype(int)
    for idx, k in enumerate(picks):
        a = snake_polyline(kin["omega"][k], kin["phi"][k], half_length)
        b = snake_polyline(mj["omega"][k], mj["phi"][k], half_length)
        ax.plot(*a.T, "-", **KINEMATIC_STYLE, label="kinematic (ideal)" if idx == 0 else None)
        ax.plot(*b.T, **MUJOCO_STYLE, label="MuJoCo" if idx == 0 else None)
        ax.annotate(f"{t[k]:.0f} s", a[0], fontsize=7, xytext=(0, 6), textcoords="offset points")
    ax.plot(kin["omega_d"][:T, 0], kin["omega_d"][:T, 1], ":", color="0.25", lw=1.0, label="desired head path")
    ax.plot(kin["omega"][:T, 0], kin["omega"][:T, 1], "-", color=KINEMATIC_STYLE["color"], lw=0.8)
    ax.plot(mj["omega"][:T, 0], mj["omega"][:T, 1], ":", color=MUJOCO_STYLE["color"], lw=0.8)
    ax.set_aspect("equal", adjustable="datalim")
    ax.set_xlabel("x [m]")
    ax.set_ylabel("y [m]")
    ax.set_title("(a) both snakes at the same instants (wide: ideal, dashed: MuJoCo) and their head paths")
    ax.legend(fontsize=8)
    ax.grid(alpha=0.3)
    axj = fig.add_subplot(grid[1, 0])
    for j, colour in zip(joints, ("tab:green", "tab:purple"), strict=False):
        if j > kin["phi"].shape[1]:  # a snake of n = 3 has no joint 4
            continue
        axj.plot(t, kin["phi"][:T, j - 1], "-", color=colour, lw=3, alpha=0.35, label=f"joint {j} ideal")
        axj.plot(t, mj["phi"][:T, j - 1], "--", color=colour, lw=1, label=f"joint {j} MuJoCo")
    axj.set_xlabel("t [s]")
    axj.set_ylabel(r"$\phi_j$ [rad]")
    axj.set_title("(b) relative joint angles")
    axj.legend(fontsize=7)
    axj.grid(alpha=0.3)
    axd = fig.add_subplot(grid[1, 1])
    axd.plot(t, 1000 * np.linalg.norm(mj["omega"][:T, :2] - kin["omega"][:T, :2], axis=1))
    axd.set_xlabel("t [s]")
    axd.set_ylabel("head deviation [mm]")
    axd.set_title("(c) head path deviation")
    axd.grid(alpha=0.3)
    axs = fig.add_subplot(grid[1, 2])
    if "slip" in mj:
        for i in range(mj["slip"].shape[1]):
            axs.plot(t, 1000 * mj["slip"][:T, i], lw=0.7, label=f"unit {i + 1}")
        axs.legend(fontsize=6, ncol=2)
    axs.set_xlabel("t [s]")
    axs.set_ylabel(r"slip $v_\perp - R\,\dot\gamma$ [mm/s]")
    axs.set_title("(d) lateral slip per unit")
    axs.grid(alpha=0.3)
    fig.suptitle(title)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=100, format="png")
    plt.close(fig)
    return Path(path)


def plot_paper_layout(
    logs: dict[str, dict[str, np.ndarray]],
    *,
    half_length: float,
    title: str,
    path: str | os.PathLike,
    n_snapshots: int = 10,
    joints: tuple[int, int] = (2, 4),
) -> Path:
    """The paper's figure layout for one scenario (Fig. 7-12): (a) the snake's configuration along its path,
    every duration / (n_snapshots - 1) s, and (b) joints 2 and 4 over time, one column per log of ``logs``
    (label -> log, e.g. the ideal model and MuJoCo). Written atomically as PNG."""
    fig, axes = plt.subplots(2, len(logs), figsize=(4.6 * len(logs), 6.2), squeeze=False, layout="constrained")
    for col, (label, log) in enumerate(logs.items()):
        t = log["t"]
        ax_xy, ax_j = axes[0, col], axes[1, col]
        picks = np.linspace(0, t.size - 1, n_snapshots).round().astype(int)
        colours = plt.cm.viridis(np.linspace(0.0, 1.0, picks.size))
        for k, colour in zip(picks, colours, strict=True):
            line = snake_polyline(log["omega"][k], log["phi"][k], half_length)
            ax_xy.plot(line[:, 0], line[:, 1], "-", color=colour, lw=1.3)
            ax_xy.plot(line[0, 0], line[0, 1], "o", color=colour, ms=3)
        ax_xy.plot(log["omega_d"][:, 0], log["omega_d"][:, 1], "r--", lw=0.8)
        ax_xy.set_aspect("equal", adjustable="datalim")
        ax_xy.set_xlabel("x [m]")
        ax_xy.set_ylabel("y [m]")
        ax_xy.set_title(f"{label} (a): every {t[-1] / (n_snapshots - 1):.0f} s", fontsize=9)
        for j, style in zip(joints, ("-", "--"), strict=False):
            ax_j.plot(t, log["phi"][:, j - 1], style, lw=1, label=f"joint {j}")
        ax_j.axhline(np.pi / 2, color="0.6", lw=0.6, ls=":")
        ax_j.axhline(-np.pi / 2, color="0.6", lw=0.6, ls=":")
        ax_j.set_xlabel("t [s]")
        ax_j.set_ylabel("phi [rad]")
        ax_j.set_title(f"{label} (b): joints {joints[0]} and {joints[1]} (dotted: +-pi/2)", fontsize=9)
        ax_j.legend(fontsize=8, loc="upper right")
    fig.suptitle(title, fontsize=10)
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90)
    plt.close(fig)
    return Path(path)
