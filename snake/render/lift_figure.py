"""The figure of a run with lifted units: the ground's normal force on each unit over time, the lifted spans shaded,
and the realised lifts (snake.io.log_schema's ``unit_normal_force``, ``lifted``, ``pitch`` and ``lift``)."""

from __future__ import annotations

import os

import matplotlib

matplotlib.use("Agg")

import matplotlib.pyplot as plt  # noqa: E402
import numpy as np  # noqa: E402

from snake.io.atomic import atomic_path  # noqa: E402

__all__ = ["plot_lift", "MEAN_S"]

MEAN_S = 0.1  # s: the running mean of the plotted normal forces


def plot_lift(log: dict[str, np.ndarray], *, path: str | os.PathLike, title: str = "",
              unit_weight: float | None = None) -> None:
    """Write the lift figure of a MuJoCo log to ``path`` (PNG, atomically).

    Top: one strip per unit (paper numbering, head to tail), the ground's normal force on it [N] over t [s]
    (its MEAN_S running mean), grey where the law holds it lifted; ``unit_weight`` [N], if given, is drawn as a dashed line in each strip.
    Bottom: the realised relative lift at each joint (``pitch``) [rad] against the law's (``lift``), dashed.
    ValueError where the log lacks those fields."""
    missing = [k for k in ("t", "unit_normal_force", "lifted", "pitch", "lift") if k not in log]
    if missing:
        raise ValueError(f"plot_lift needs a MuJoCo log of a lifting law; missing fields: {', '.join(missing)}")
    t, force, lifted = log["t"], log["unit_normal_force"], log["lifted"]
    n = force.shape[1]
    # the contacts of a rolling ring make and break at every step: a running mean over MEAN_S shows the load
    width = max(1, int(round(MEAN_S / float(t[1] - t[0])))) if t.size > 1 else 1
    kernel = np.ones(width) / width
    mean = np.array([np.convolve(force[:, i], kernel, mode="same") for i in range(n)]).T
    top = max(float(np.percentile(mean, 99.5)), unit_weight or 0.0, 1e-9) * 1.1
    fig = plt.figure(figsize=(9.0, 1.0 * n + 3.6))
    grid = fig.add_gridspec(n + 1, 1, height_ratios=[1.0] * n + [2.6], hspace=0.2)
    for i in range(n):
        ax = fig.add_subplot(grid[i, 0])
        ax.fill_between(t, 0.0, top, where=lifted[:, i], color="0.85", step="post", linewidth=0)
        ax.plot(t, mean[:, i], color="tab:blue", linewidth=0.8)
        if unit_weight is not None:
            ax.axhline(unit_weight, color="k", linestyle="--", linewidth=0.6)
        ax.set_ylim(0.0, top)
        ax.set_xlim(t[0], t[-1])
        ax.set_ylabel(f"{i + 1}", rotation=0, labelpad=12, va="center")
        ax.tick_params(labelbottom=False, labelsize=7)
        if i == 0:
            ax.set_title((title + "\n" if title else "") + f"ground normal force per unit [N], {MEAN_S:g} s mean "
                         "(grey: lifted by the law" + (", dashed: unit weight)" if unit_weight is not None else ")"),
                         fontsize=9)
    ax = fig.add_subplot(grid[n, 0])
    ax.set_position(ax.get_position().translated(0.0, -0.02))  # room for its title below the last strip
    colours = plt.cm.viridis(np.linspace(0.0, 0.9, n))
    for j in range(n):
        ax.plot(t, log["pitch"][:, j], color=colours[j], linewidth=0.8, label=f"joint {j + 1}")
        ax.plot(t, log["lift"][:, j], color=colours[j], linewidth=0.6, linestyle="--")
    ax.set_xlim(t[0], t[-1])
    ax.set_xlabel("t [s]")
    ax.set_ylabel("relative lift [rad]")
    ax.set_title("realised lift at each joint (solid) and the law's (dashed)", fontsize=9)
    ax.legend(ncol=min(n, 9), fontsize=6, loc="upper right")
    with atomic_path(path) as tmp:
        fig.savefig(tmp, dpi=90, format="png")
    plt.close(fig)
