"""Live viewer: ``python -m snake view SCENARIO|FILE.toml`` opens MuJoCo's interactive viewer
(``mujoco.viewer.launch_passive``) on the MuJoCo snake while the controller drives it in real time.

Drawn on top (``handle.user_scn``, no model change): the ideal snake of the same instant as a translucent
ghost (its link axes as capsules, from eq. (4)'s joint positions) and the desired head path omega_d(t) as a
line on the ground. Keys: space pauses and resumes, backspace restarts from t = 0; everything else is the
viewer's own (mouse to orbit, double-click to select, ...).

The stepping is the caller's (a :class:`LiveSession`, implemented by snake.run.live.LiveRun one layer up);
this module only paces, draws and handles keys (rendering never steps physics itself). :func:`view_live`
takes the ``launch`` function and the clock as arguments, so its loop is tested both under a virtual X server
with the real viewer and with the handle replaced.
"""

from __future__ import annotations

import math
import threading
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, Protocol

import mujoco
import numpy as np

from snake.backends.base import PlanarState
from snake.core.kinematics import joint_positions

__all__ = [
    "ViewerOptions",
    "ViewerKeys",
    "ViewerReport",
    "view_live",
    "draw_overlay",
    "KEY_SPACE",
    "KEY_BACKSPACE",
    "PAUSED_POLL",
    "LiveSession",
]

KEY_SPACE = 32  # GLFW key codes, as mujoco.viewer passes them to key_callback
KEY_BACKSPACE = 259
GHOST_RGBA = (0.2, 0.8, 1.0, 0.35)
PATH_RGBA = (1.0, 0.55, 0.0, 1.0)
PAUSED_POLL = 0.02  # s between frames while paused


@dataclass(frozen=True, kw_only=True)
class ViewerOptions:
    """speed: simulated seconds per wall-clock second (1 = real time); ghost: draw the ideal snake; path:
    draw omega_d over the whole scenario (path_points samples); stop_after: close the viewer after this much
    simulated time [s] (None: stay open until the window is closed, holding at the scenario's end)."""

    speed: float = 1.0
    ghost: bool = True
    path: bool = True
    path_points: int = 400
    stop_after: float | None = None

    def __post_init__(self) -> None:
        if not (isinstance(self.speed, (int, float)) and math.isfinite(self.speed) and self.speed > 0):
            raise ValueError(f"speed must be a finite number > 0 (simulated s per wall s), got {self.speed!r}")
        if isinstance(self.path_points, bool) or not isinstance(self.path_points, int) or self.path_points < 2:
            raise ValueError(f"path_points must be an integer >= 2, got {self.path_points!r}")
        if self.stop_after is not None and not (math.isfinite(self.stop_after) and self.stop_after > 0):
            raise ValueError(f"stop_after must be a finite number > 0 s or None, got {self.stop_after!r}")


class LiveSession(Protocol):
    """What the viewer needs of a live run: the MuJoCo model and data it shows, the scenario's geometry and
    duration, the ghost's state, the desired path, and control over time (snake.run.live.LiveRun)."""

    model: mujoco.MjModel
    data: mujoco.MjData
    geometry: Any  # controllers.base.Geometry
    duration: float  # s
    steps: int
    restarts: int

    @property
    def t(self) -> float: ...

    @property
    def finished(self) -> bool: ...

    def restart(self) -> None: ...

    def step(self) -> None: ...

    def ideal_state(self) -> PlanarState | None: ...

    def desired_pose(self, t: np.ndarray | float) -> np.ndarray: ...


class ViewerKeys:
    """The key callback: space toggles ``paused``, backspace sets ``restart`` (the loop clears it).
    Called from the viewer's thread, read by the loop: plain attribute writes of bools."""

    def __init__(self) -> None:
        self.paused = False
        self.restart = False

    def __call__(self, keycode: int) -> None:
        if keycode == KEY_SPACE:
            self.paused = not self.paused
        elif keycode == KEY_BACKSPACE:
            self.restart = True


@dataclass(frozen=True)
class ViewerReport:
    """What a viewer session did: control steps since the last (re)start, simulated time at the end [s],
    restarts, frames synced to the viewer, of which paused (no step: paused or at the scenario's end),
    wall-clock time [s]."""

    steps: int
    sim_time: float
    restarts: int
    frames: int
    paused_frames: int
    wall_time: float


def _add_connector(scn: mujoco.MjvScene, kind: int, width: float, a: np.ndarray, b: np.ndarray,
                   rgba: tuple[float, ...]) -> None:
    if scn.ngeom >= scn.maxgeom:
        return
    geom = scn.geoms[scn.ngeom]
    mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_SPHERE, np.zeros(3), np.zeros(3), np.eye(3).reshape(-1),
                        np.asarray(rgba, dtype=np.float32))
    mujoco.mjv_connector(geom, kind, width, np.asarray(a, dtype=float), np.asarray(b, dtype=float))
    scn.ngeom += 1


def draw_overlay(scn: mujoco.MjvScene, live: LiveSession, path_xy: np.ndarray | None, ghost: bool) -> None:
    """Replace scn's geoms by the desired path (line strip at 2 mm over the ground) and the ghost (capsules
    along the ideal snake's link axes at the roll radius R above the ground)."""
    scn.ngeom = 0
    if path_xy is not None:
        pts = np.column_stack([path_xy, np.full(len(path_xy), 0.002)])
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            _add_connector(scn, mujoco.mjtGeom.mjGEOM_LINE, 3.0, a, b, PATH_RGBA)
    state = live.ideal_state() if ghost else None
    if state is not None:
        g = live.geometry
        joints = joint_positions(state.omega, state.phi, g.half_length)  # (n + 1, 2): joint 1 .. tail tip
        chain = np.vstack([state.omega[:2], joints])
        pts = np.column_stack([chain, np.full(len(chain), g.roll_radius)])
        for a, b in zip(pts[:-1], pts[1:], strict=True):
            _add_connector(scn, mujoco.mjtGeom.mjGEOM_CAPSULE, 0.3 * g.roll_radius, a, b, GHOST_RGBA)


def view_live(
    live: LiveSession,
    options: ViewerOptions | None = None,
    *,
    launch: Callable[..., Any] | None = None,
    clock: Callable[[], float] = time.monotonic,
    sleep: Callable[[float], None] = time.sleep,
    keys: ViewerKeys | None = None,
) -> ViewerReport:
    """Open the viewer on ``live``'s MuJoCo model and data and run the loop until the window is closed (or
    options.stop_after simulated seconds): per frame, restart or step one control step unless paused or at
    the scenario's end, draw the overlay, sync, then sleep so simulated time runs at options.speed x wall time.

    launch: ``mujoco.viewer.launch_passive`` (default) or a replacement with its signature whose handle has
    ``is_running()``, ``lock()``, ``sync()``, ``user_scn`` and ``close()``."""
    if launch is None:
        import mujoco.viewer

        launch = mujoco.viewer.launch_passive
    options = options or ViewerOptions()
    keys = keys or ViewerKeys()
    path_xy = None
    if options.path:
        times = np.linspace(0.0, live.duration, options.path_points)
        path_xy = live.desired_pose(times)[:, :2]
    before = set(threading.enumerate())
    restarts = live.restarts
    frames = paused_frames = 0
    wall_start = clock()
    handle = launch(live.model, live.data, key_callback=keys, show_left_ui=False,
                    show_right_ui=False)
    try:
        anchor_wall, anchor_sim = clock(), live.t
        while handle.is_running():
            if keys.restart:
                keys.restart = False
                with handle.lock():
                    live.restart()
                anchor_wall, anchor_sim = clock(), live.t
            running = not keys.paused and not live.finished
            if running:
                with handle.lock():
                    live.step()
            with handle.lock():
                draw_overlay(handle.user_scn, live, path_xy, options.ghost)
            handle.sync()
            frames += 1
            if options.stop_after is not None and live.t >= options.stop_after - 1e-9:
                break
            if running:
                sleep(max(anchor_wall + (live.t - anchor_sim) / options.speed - clock(), 0.0))
            else:  # simulated time stands still while paused (or at the end): pacing restarts from now
                paused_frames += 1
                sleep(PAUSED_POLL)
                anchor_wall, anchor_sim = clock(), live.t
    finally:
        handle.close()
        # the viewer's thread must be gone before the interpreter tears mujoco down (else it may crash on exit)
        for thread in set(threading.enumerate()) - before:
            thread.join(timeout=5.0)
    return ViewerReport(steps=live.steps, sim_time=live.t, restarts=live.restarts - restarts, frames=frames,
                        paused_frames=paused_frames,
                        wall_time=clock() - wall_start)
