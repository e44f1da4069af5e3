"""Headless video of a logged trajectory: MuJoCo's offscreen renderer -> H.264 MP4.

Rendering never steps physics. Each frame poses an ``MjData`` at a logged ``qpos`` and calls ``mj_forward``;
the optional ghost (the ideal snake) is either its centre line drawn on the ground (``ghost_xy``, a polyline per
sample: the real snake stays fully visible above it, even where both coincide) or a second ``MjData`` whose
geoms are appended to the same scene in one translucent colour (``ghost_qpos``), and the optional desired path
is a polyline of GL lines just above the ground plane z = 0.

GL: every frame is drawn by ``mujoco.Renderer``, whose backend mujoco fixes from ``MUJOCO_GL`` when it is
first imported. ``import snake`` sets ``MUJOCO_GL=egl`` when it is unset (Mesa's software renderer llvmpipe on
a machine without a GPU, the GPU's EGL where there is one); a MUJOCO_GL the user set wins. A program that
imports mujoco before snake without MUJOCO_GL gets mujoco's default (GLFW, which needs a display) and, headless,
a one-line error saying to set MUJOCO_GL.

Whether a context can be made is probed once per process in a child process (:func:`gl_available`): a broken
GL library can print destructor tracebacks, leave a half-made context behind or crash, and none of that
reaches this process or its stderr; the user sees one line (:class:`GLUnavailableError`).

Frame timing (one rule, used by MP4 and GIF alike): for the window [t_start, t_end) the video has
``F = ceil((t_end - t_start) * fps)`` frames (less a 1e-9 frame tolerance, so 10 s at 30 fps is 300 frames
despite float rounding); frame k shows simulated time ``t_k = t_start + k / fps`` and the logged sample at or
before t_k (the last i with ``times[i] <= t_k + 1 ns``). Samples are never interpolated, so free-joint
quaternions are always ones that were logged.

Docs and measured speeds: ``docs/video.md``.
"""

from __future__ import annotations

import contextlib
import copy
import functools
import io
import math
import os
import re
import subprocess
import sys
import time
from collections.abc import Callable, Iterator, Sequence
from dataclasses import dataclass
from pathlib import Path

import imageio_ffmpeg
import mujoco
import numpy as np
from PIL import Image, ImageDraw, ImageFont

import snake
from snake.io import interrupt
from snake.io.atomic import atomic_path
from snake.io.cpu import children_cpu_s
from snake.io.progress import Progress
from snake.render.floor_window import FOOTPRINT_MARGIN, FloorWindow, flat_ground_geom, ground_footprint
from snake.render.polyline import simplify_polyline

__all__ = [
    "GLUnavailableError",
    "gl_available",
    "gl_unavailable_reason",
    "offscreen_renderer",
    "VideoOptions",
    "RenderStats",
    "frame_times",
    "sample_indices",
    "iter_frames",
    "render_trajectory",
    "encoder_params",
    "concat_videos",
    "sky_visible",
    "save_preview_gif",
    "caption_lines",
    "Caption",
]

GL_FIX_HINT = (
    "install Mesa EGL (apt-get install libegl1 libegl-mesa0 libgl1-mesa-dri) and set MUJOCO_GL=egl, "
    "or pass --no-video"
)
GL_PROBE_TIMEOUT_S = 120.0
"""The child process that probes GL imports mujoco and renders 16x16 px: ~1 s; a hung driver is given up."""
TIME_TOL_S = 1e-9
"""A frame at t_k shows a sample logged at t_k even if float rounding put it up to 1 ns later."""
FRAME_COUNT_TOL = 1e-9
"""ceil() of duration*fps ignores an excess below this many frames (float rounding of e.g. 0.1 * 30)."""
MAX_PATH_SEGMENTS = 200
"""The desired path is drawn with at most this many line segments (points uniformly subsampled): on llvmpipe
each scene geom costs time, and at video resolution 200 segments look smooth."""
PATH_TOL_M = 1e-4
"""Points of the desired path within this distance (m) of the line through its neighbours are dropped before
drawing (snake.render.polyline): 0.1 mm is far below a pixel (about 5 mm at 640x480 from the side camera), and a
straight path becomes one GL line instead of 200."""
PATH_Z_M = 0.002
"""Height of the path line above z = 0 (m), enough to avoid z-fighting with the floor."""
X264_PRESETS = (
    "ultrafast",
    "superfast",
    "veryfast",
    "faster",
    "fast",
    "medium",
    "slow",
    "slower",
    "veryslow",
)
MAX_SIDE_PX = 4096
_X264_PARAMS = re.compile(r"(|[a-z0-9_-]+=[A-Za-z0-9_.,+-]+(:[a-z0-9_-]+=[A-Za-z0-9_.,+-]+)*)")
GHOST_STYLES = ("line", "solid", "none")
_ZERO3 = np.zeros(3)
_EYE9 = np.eye(3).ravel()
_GL_PROBE = (
    "import mujoco\n"
    "model = mujoco.MjModel.from_xml_string('<mujoco/>')\n"
    "with mujoco.Renderer(model, height=16, width=16, max_geom=16) as renderer:\n"
    "    renderer.update_scene(mujoco.MjData(model))\n"
    "    assert renderer.render().shape == (16, 16, 3)\n"
    "print('gl ok')\n"
)


class GLUnavailableError(RuntimeError):
    """No OpenGL context could be created; the message says how to fix it in one line."""


def _one_line(what: str) -> str:
    return " ".join(f"{what}: {GL_FIX_HINT}".split())


def _backend_name() -> str:
    return os.environ.get("MUJOCO_GL", "")


@functools.cache
def gl_unavailable_reason() -> str | None:
    """None when an offscreen GL context can be made here, else the one-line reason (with the fix).

    Probes once per process, in a child process with this process's environment (module docstring), so a
    broken backend cannot print into or crash this process.
    """
    try:
        done = subprocess.run(
            [sys.executable, "-c", _GL_PROBE],
            capture_output=True,
            text=True,
            timeout=GL_PROBE_TIMEOUT_S,
            env=dict(os.environ),
        )
    except subprocess.TimeoutExpired:
        return _one_line(f"no OpenGL context (MUJOCO_GL={_backend_name()!r}: probe hung {GL_PROBE_TIMEOUT_S:.0f} s)")
    if done.returncode == 0 and done.stdout.strip().endswith("gl ok"):
        return None
    lines = [line.strip() for line in done.stderr.splitlines() if line.strip()]
    cause = lines[-1] if lines else f"probe exited with status {done.returncode}"
    return _one_line(f"no OpenGL context (MUJOCO_GL={_backend_name()!r}: {cause})")


def gl_available() -> bool:
    """True when an offscreen GL context can be made (probed once per process, see gl_unavailable_reason)."""
    return gl_unavailable_reason() is None


def offscreen_renderer(model: mujoco.MjModel, width: int, height: int, max_geom: int) -> mujoco.Renderer:
    """A ``mujoco.Renderer`` for ``model`` (its vis.global_.offwidth/offheight >= width/height), or
    GLUnavailableError with a one-line message when no GL context can be made. Use it as a context manager."""
    reason = gl_unavailable_reason()
    if reason is not None:
        raise GLUnavailableError(reason)
    try:
        return mujoco.Renderer(model, height=height, width=width, max_geom=max_geom)
    except Exception as err:  # the probe passed, so this process's mujoco picked another backend at import
        if interrupt.received():  # or a SIGTERM landed inside the GL calls and broke them
            raise KeyboardInterrupt("signal while making the GL context") from err
        hint = (
            "mujoco was imported before snake with MUJOCO_GL unset; set MUJOCO_GL=egl before importing mujoco"
            if snake.MUJOCO_IMPORTED_WITHOUT_GL
            else f"{type(err).__name__}: {err}"
        )
        raise GLUnavailableError(_one_line(f"no OpenGL context (MUJOCO_GL={_backend_name()!r}: {hint})")) from err


def _check_rgba(name: str, rgba: tuple[float, ...]) -> None:
    if len(rgba) != 4 or not all(math.isfinite(c) and 0.0 <= c <= 1.0 for c in rgba):
        raise ValueError(f"VideoOptions.{name}={rgba!r}: need 4 components (r, g, b, a), each in [0, 1]")


@dataclass(frozen=True, kw_only=True)
class VideoOptions:
    """How to render a trajectory to video (defaults in the signature; the allowed ranges are checked).

    width, height: px, even integers in [16, 4096]. H.264 yuv420p needs even sizes; the size is kept exactly
        (no padding to multiples of 16).
    fps: frames/s in (0, 240].
    camera: a camera name in the model ("side" follows the snake from its right, the default; "track" from the
        front-right; "top" looks down), or None for a free
        camera looking at the model's centre (``mjv_defaultFreeCamera``).
    t_start, t_end: s, the rendered window; None means the start / end of the log. Inside the logged times.
    crf: libx264 constant rate factor, integer in [0, 51]; lower is better and bigger.
    preset: libx264 preset, one of X264_PRESETS. Default veryfast: on the fig9 video at crf 23 it took half
        medium's encoder CPU per frame (15 against 32 ms on a loaded 2-core machine) for a file 6 % smaller
        (docs/video.md); the encoder shares the cores with the renderers.
    x264_params: extra libx264 options, ``key=value`` pairs joined by ``:`` (ffmpeg's ``-x264-params``), or ''
        for the preset's own. Default ``me=dia:subme=1`` (the simplest motion search and sub-pixel refinement):
        on the fig9 video 25-30 % less encoder CPU than the preset's for a 5 % larger file (docs/video.md).
    shadows, reflection: off by default; each costs llvmpipe much of its frame rate (docs/video.md).
    floor_window: draw only the cells of an infinite flat floor's grid that the camera can see
        (snake.render.floor_window: the same pixels, ~15-25 % less CPU per frame on llvmpipe, docs/video.md);
        on by default, and used only without shadows and reflections. False draws MuJoCo's whole grid.
    msaa_samples: offscreen multisampling, 0, 1, 2, 4 or 8. Default 0: on llvmpipe 2 or more samples cost 2x
        the CPU per frame, and after H.264 the jagged edges hardly show; use 4 for stills and GIFs.
    numslices: tessellation of round geoms (spheres, ellipsoids, capsules, cylinders) for the video, in
        [4, 64], with numstacks = numslices // 2; None keeps the model's vis.quality (MuJoCo default 28 / 16).
        Default 16: llvmpipe's cost grows with triangles; 16 / 8 looks like 28 / 16 at 640x480 and halves
        the render time of the 10-unit snake (docs/video.md).
    ghost_rgba: colour of the ghost, 4 values in [0, 1]; alpha < 1 makes a solid ghost translucent (a ghost
        drawn as a centre line on the ground uses the colour with alpha 1).
    ghost_width_px: px in [1, 20], the width of a centre-line ghost (GL lines just above the ground).
    ghost_style: how a scenario video draws the ideal snake over the MuJoCo one: "line" (its centre line on the
        ground: both stay visible where they coincide; the default), "solid" (the whole robot, translucent) or
        "none".
    path_rgba: colour of the desired path, 4 values in [0, 1].
    path_width_px: px in [1, 20]; the path is a GL line (constant width on screen) at z = PATH_Z_M.
    caption_px: px in [6, 200], the caption's font size.
    show_contacts: draw the contacts between parts of the robot (ring on ring, ring on link or head) with
        MuJoCo's contact-point and contact-force visual flags; off by default. Contacts with the floor are
        left out (every roller on the ground would be drawn in every frame): the render copy's world geoms do
        not collide. The log holds qpos only, so the contacts are those of the logged pose and the forces
        are re-solved at that pose with zero velocity, without the floor (mostly the penetration spring).
    contact_force_m_per_n: m/N in (0, 1], length of a drawn contact force per newton.

    Defaults give >= 15 fps at 640x480 on llvmpipe (measured in docs/video.md).
    """

    width: int = 640
    height: int = 480
    fps: float = 30.0
    camera: str | None = "side"
    t_start: float | None = None
    t_end: float | None = None
    crf: int = 23
    preset: str = "veryfast"
    x264_params: str = "me=dia:subme=1"
    shadows: bool = False
    reflection: bool = False
    floor_window: bool = True
    msaa_samples: int = 0
    numslices: int | None = 16
    ghost_rgba: tuple[float, float, float, float] = (0.25, 1.0, 0.3, 0.35)
    ghost_width_px: float = 6.0
    ghost_style: str = "line"
    path_rgba: tuple[float, float, float, float] = (1.0, 0.35, 0.1, 1.0)
    path_width_px: float = 3.0
    caption_px: int = 16
    show_contacts: bool = False
    contact_force_m_per_n: float = 0.01

    def __post_init__(self) -> None:
        for name in ("width", "height"):
            v = getattr(self, name)
            if not isinstance(v, int) or isinstance(v, bool) or not 16 <= v <= MAX_SIDE_PX or v % 2:
                raise ValueError(
                    f"VideoOptions.{name}={v!r} px: need an even integer in [16, {MAX_SIDE_PX}] "
                    "(H.264 yuv420p needs even sizes)"
                )
        if not (isinstance(self.fps, (int, float)) and math.isfinite(self.fps) and 0 < self.fps <= 240):
            raise ValueError(f"VideoOptions.fps={self.fps!r} frames/s: need a number in (0, 240]")
        if self.camera is not None and (not isinstance(self.camera, str) or not self.camera):
            raise ValueError(
                f"VideoOptions.camera={self.camera!r}: need a camera name (e.g. 'track', 'top') or None"
            )
        for name in ("t_start", "t_end"):
            v = getattr(self, name)
            if v is not None and not (isinstance(v, (int, float)) and math.isfinite(v)):
                raise ValueError(f"VideoOptions.{name}={v!r} s: need a finite number or None")
        if self.t_start is not None and self.t_end is not None and not self.t_start < self.t_end:
            raise ValueError(f"VideoOptions.t_end={self.t_end!r} s: need t_end > t_start={self.t_start!r} s")
        if not isinstance(self.crf, int) or isinstance(self.crf, bool) or not 0 <= self.crf <= 51:
            raise ValueError(f"VideoOptions.crf={self.crf!r}: need an integer in [0, 51]")
        if self.preset not in X264_PRESETS:
            raise ValueError(f"VideoOptions.preset={self.preset!r}: need one of {', '.join(X264_PRESETS)}")
        if not isinstance(self.x264_params, str) or not _X264_PARAMS.fullmatch(self.x264_params):
            raise ValueError(f"VideoOptions.x264_params={self.x264_params!r}: need '' or key=value pairs joined by "
                             "':' (letters, digits, '_', '-', '.', ',' and '+' only), e.g. 'me=dia:subme=1'")
        for name in ("shadows", "reflection", "floor_window"):
            if not isinstance(getattr(self, name), bool):
                raise ValueError(f"VideoOptions.{name}={getattr(self, name)!r}: need True or False")
        if self.msaa_samples not in (0, 1, 2, 4, 8):
            raise ValueError(f"VideoOptions.msaa_samples={self.msaa_samples!r}: need one of 0, 1, 2, 4, 8")
        if self.numslices is not None and (
            not isinstance(self.numslices, int)
            or isinstance(self.numslices, bool)
            or not 4 <= self.numslices <= 64
        ):
            raise ValueError(f"VideoOptions.numslices={self.numslices!r}: need an integer in [4, 64] or None")
        _check_rgba("ghost_rgba", self.ghost_rgba)
        if self.ghost_style not in GHOST_STYLES:
            raise ValueError(f"VideoOptions.ghost_style={self.ghost_style!r}: need one of {', '.join(GHOST_STYLES)}")
        _check_rgba("path_rgba", self.path_rgba)
        for name in ("path_width_px", "ghost_width_px"):
            v = getattr(self, name)
            if not (isinstance(v, (int, float)) and 1 <= v <= 20):
                raise ValueError(f"VideoOptions.{name}={v!r} px: need a number in [1, 20]")
        if not isinstance(self.caption_px, int) or not 6 <= self.caption_px <= 200:
            raise ValueError(f"VideoOptions.caption_px={self.caption_px!r} px: need an integer in [6, 200]")
        if not isinstance(self.show_contacts, bool):
            raise ValueError(f"VideoOptions.show_contacts={self.show_contacts!r}: need True or False")
        f = self.contact_force_m_per_n
        if not (isinstance(f, (int, float)) and math.isfinite(f) and 0 < f <= 1):
            raise ValueError(f"VideoOptions.contact_force_m_per_n={f!r} m/N: need a number in (0, 1]")


@dataclass(frozen=True, kw_only=True)
class RenderStats:
    """What one render cost. Times are wall-clock seconds in this process.

    render_s: posing, scene building, GL render + read-back and caption, summed over frames.
    encode_s: time this process was blocked handing frames to the encoder plus waiting for it to finish
        (ffmpeg runs in a child process, so on a multi-core machine it mostly overlaps rendering).
    encoder_cpu_s: CPU time (user + sys) of the encoder child process; 0 for GIF (encoded in-process,
        counted in encode_s).
    """

    path: Path
    frames: int
    width: int
    height: int
    render_s: float
    encode_s: float
    encoder_cpu_s: float
    wall_s: float
    file_bytes: int

    @property
    def fps(self) -> float:
        """Frames written per wall-clock second, everything included."""
        return self.frames / self.wall_s if self.wall_s > 0 else float("inf")

    @property
    def render_ms_per_frame(self) -> float:
        return 1e3 * self.render_s / max(self.frames, 1)

    @property
    def encode_ms_per_frame(self) -> float:
        return 1e3 * self.encode_s / max(self.frames, 1)

    @property
    def encoder_cpu_ms_per_frame(self) -> float:
        return 1e3 * self.encoder_cpu_s / max(self.frames, 1)


def frame_times(t_start: float, t_end: float, fps: float) -> np.ndarray:
    """Frame times of the window [t_start, t_end): ``t_k = t_start + k / fps`` for k < F.

    F = max(1, ceil((t_end - t_start) * fps - FRAME_COUNT_TOL)); t_start, t_end: s; fps: frames/s.
    Returns (F,) s.
    """
    if not t_end > t_start:
        raise ValueError(f"t_end={t_end!r} s: need t_end > t_start={t_start!r} s")
    n = max(1, math.ceil((t_end - t_start) * fps - FRAME_COUNT_TOL))
    return t_start + np.arange(n) / fps


def sample_indices(times: np.ndarray, t_frames: np.ndarray) -> np.ndarray:
    """Index of the logged sample at or before each frame time (within TIME_TOL_S).

    times: (T,) s, strictly increasing; t_frames: (F,) s. Returns (F,) int in [0, T-1] (frames before the
    first sample show the first sample).
    """
    idx = np.searchsorted(times, np.asarray(t_frames) + TIME_TOL_S, side="right") - 1
    return np.clip(idx, 0, len(times) - 1)


def _resolve_camera(model: mujoco.MjModel, name: str | None) -> mujoco.MjvCamera:
    cam = mujoco.MjvCamera()
    if name is None:
        mujoco.mjv_defaultFreeCamera(model, cam)
        return cam
    cam_id = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_CAMERA, name)
    if cam_id < 0:
        names = [mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_CAMERA, i) for i in range(model.ncam)]
        raise ValueError(
            f"VideoOptions.camera={name!r}: no such camera in the model; it has {names!r} "
            "(or use camera=None for a free camera)"
        )
    cam.type = mujoco.mjtCamera.mjCAMERA_FIXED
    cam.fixedcamid = cam_id
    return cam


def _check_trajectory(
    model: mujoco.MjModel,
    times: np.ndarray,
    qpos: np.ndarray,
    ghost_qpos: np.ndarray | None,
    path_xy: np.ndarray | None,
    ghost_xy: np.ndarray | None = None,
) -> None:
    if times.ndim != 1 or times.size == 0 or not np.all(np.isfinite(times)):
        raise ValueError(f"times: need a non-empty finite (T,) array in s, got shape {times.shape}")
    if times.size > 1 and not np.all(np.diff(times) > 0):
        raise ValueError("times: need strictly increasing sample times (s)")
    if qpos.shape != (times.size, model.nq):
        raise ValueError(f"qpos: need shape (T, nq) = {(times.size, model.nq)}, got {qpos.shape}")
    if not np.all(np.isfinite(qpos)):
        raise ValueError("qpos: contains NaN or inf")
    if ghost_qpos is not None:
        if ghost_qpos.shape != qpos.shape:
            raise ValueError(f"ghost_qpos: need the shape of qpos {qpos.shape}, got {ghost_qpos.shape}")
        if not np.all(np.isfinite(ghost_qpos)):
            raise ValueError("ghost_qpos: contains NaN or inf")
    if ghost_xy is not None:
        if ghost_xy.ndim != 3 or ghost_xy.shape[0] != times.size or ghost_xy.shape[2] != 2 or ghost_xy.shape[1] < 2:
            raise ValueError(f"ghost_xy: need shape (T, P, 2) m with T = {times.size}, P >= 2, got {ghost_xy.shape}")
        if not np.all(np.isfinite(ghost_xy)):
            raise ValueError("ghost_xy: contains NaN or inf")
    if path_xy is not None:
        if path_xy.ndim != 2 or path_xy.shape[1] != 2 or path_xy.shape[0] < 2:
            raise ValueError(f"path_xy: need shape (P, 2) m with P >= 2, got {path_xy.shape}")
        if not np.all(np.isfinite(path_xy)):
            raise ValueError("path_xy: contains NaN or inf")


def _window(times: np.ndarray, options: VideoOptions) -> tuple[float, float]:
    t0 = float(times[0]) if options.t_start is None else float(options.t_start)
    t1 = float(times[-1]) if options.t_end is None else float(options.t_end)
    lo, hi = float(times[0]) - TIME_TOL_S, float(times[-1]) + TIME_TOL_S
    if not lo <= t0 < hi:
        raise ValueError(
            f"VideoOptions.t_start={t0!r} s: need a time in the log [{times[0]!r}, {times[-1]!r}) s"
        )
    if not t0 < t1 <= hi:
        raise ValueError(
            f"VideoOptions.t_end={t1!r} s: need a time in ({t0!r}, {times[-1]!r}] s (the log's end)"
        )
    return t0, t1


def _check_frames(frames: range | None, n_frames: int) -> range:
    """``frames`` (None: all) as a non-empty range of step 1 inside [0, n_frames); ValueError otherwise."""
    if frames is None:
        return range(n_frames)
    if not isinstance(frames, range) or frames.step != 1 or not 0 <= frames.start < frames.stop <= n_frames:
        raise ValueError(f"frames={frames!r}: need a non-empty range(start, stop) inside [0, {n_frames}) "
                         "(the window's frame numbers)")
    return frames


def _path_segments(path_xy: np.ndarray) -> np.ndarray:
    """(S, 2, 3) m segment end points at height PATH_Z_M, S <= MAX_PATH_SEGMENTS; path_xy: (P, 2) m, its points
    within PATH_TOL_M of the line through their neighbours dropped."""
    keep = np.concatenate([[True], np.linalg.norm(np.diff(path_xy, axis=0), axis=1) > 1e-9])
    pts = path_xy[keep]
    if len(pts) > 2:
        pts = pts[simplify_polyline(pts, PATH_TOL_M)]
    if len(pts) - 1 > MAX_PATH_SEGMENTS:
        pts = pts[np.unique(np.linspace(0, len(pts) - 1, MAX_PATH_SEGMENTS + 1).round().astype(int))]
    pts3 = np.column_stack([pts, np.full(len(pts), PATH_Z_M)])
    return np.stack([pts3[:-1], pts3[1:]], axis=1)


def _ghost_model(model: mujoco.MjModel, rgba: tuple[float, float, float, float]) -> mujoco.MjModel:
    """A copy of ``model``: every geom in colour ``rgba``, no material; invisible geoms stay invisible."""
    ghost = copy.deepcopy(model)
    alpha = model.geom_rgba[:, 3].copy()
    has_mat = model.geom_matid >= 0
    alpha[has_mat] = model.mat_rgba[model.geom_matid[has_mat], 3]
    ghost.geom_rgba[:] = rgba
    ghost.geom_rgba[alpha == 0, 3] = 0.0
    ghost.geom_matid[:] = -1
    return ghost


def _wrap(text: str, font: ImageFont.ImageFont, width_px: float) -> list[str]:
    fields = [f for f in text.split("  ") if f]
    lines: list[str] = []
    for field in fields:
        if lines and font.getlength(lines[-1] + "  " + field) <= width_px:
            lines[-1] += "  " + field
        else:
            lines.append(field)
    return lines


def caption_lines(text: str, frame_width_px: int, size_px: int) -> list[str]:
    """The lines a caption of ``size_px`` px is drawn in on a frame ``frame_width_px`` wide: ``text`` broken at
    its double spaces (the caption's field separators) so that each line fits inside the margins."""
    font = ImageFont.load_default(size=size_px)
    return _wrap(text, font, frame_width_px - 2 * max(4, size_px // 2))


class _MaskCachedFont(ImageFont.FreeTypeFont):
    """Pillow's default font (Aileron) whose glyph masks and text lengths are kept: ``getmask2`` (FreeType's
    rasteriser and stroker, ~85 % of a caption's cost) runs once per distinct (text, sub-pixel start, stroke)
    and Pillow's own ``ImageDraw.text`` blends the kept mask, so the pixels are those of an uncached font;
    ``getlength`` (FreeType's layout, a quarter of what was left) once per distinct string, and a new string's
    from kept character advances and pair kerning (:meth:`_basic_length`), exactly what Pillow's basic layout
    gives."""

    MAX_MASKS = 512  # a caption's fixed fields stay; the changing ones (the time) are dropped in bulk

    def __init__(self, size_px: int) -> None:
        default = ImageFont.load_default(size=size_px)
        super().__init__(io.BytesIO(default.font_bytes), size_px, layout_engine=default.layout_engine)
        self._masks: dict[tuple, tuple] = {}
        self._lengths: dict[tuple, float] = {}
        self._advance: dict[str, float] = {}  # character -> its length (basic layout)
        self._kerning: dict[tuple[str, str], float] = {}  # (character, next) -> the pair's length less theirs

    def getmask2(self, text, mode="", *args, **kwargs):  # noqa: D102 (Pillow's signature)
        key = (text, mode, args, tuple(sorted(kwargs.items())))
        mask = self._masks.get(key)
        if mask is None:
            if len(self._masks) >= self.MAX_MASKS:
                self._masks.clear()
            mask = self._masks[key] = super().getmask2(text, mode, *args, **kwargs)
        return mask

    def getlength(self, text, *args, **kwargs):  # noqa: D102 (Pillow's signature)
        key = (text, args, tuple(sorted(kwargs.items())))
        length = self._lengths.get(key)
        if length is None:  # the caption's wrapping and field positions ask for the same strings every frame
            if len(self._lengths) >= self.MAX_MASKS:
                self._lengths.clear()
            basic = not args and not kwargs and isinstance(text, str) and self.layout_engine == ImageFont.Layout.BASIC
            length = self._lengths[key] = (self._basic_length(text) if basic and text
                                           else super().getlength(text, *args, **kwargs))
        return length

    def _basic_length(self, text: str) -> float:
        """Pillow's getlength of ``text`` under the basic layout, from kept per-character advances and per-pair
        kerning: that layout places glyph after glyph, each advance (kerning with the previous glyph included)
        a whole number of 1/64 px, so the length of a string is the sum of its characters' lengths and of its
        pairs' kerning, exactly (dyadic numbers add without rounding; tests/test_video.py checks it on random
        strings). Pillow's own call costs ~0.5 ms per string here, and the changing time field makes every
        frame's lines new strings."""
        advance, kerning = self._advance, self._kerning
        total = 0.0
        for c in text:
            a = advance.get(c)
            if a is None:
                a = advance[c] = ImageFont.FreeTypeFont.getlength(self, c)
            total += a
        for pair in zip(text, text[1:]):
            k = kerning.get(pair)
            if k is None:
                x, y = pair
                k = kerning[pair] = (ImageFont.FreeTypeFont.getlength(self, x + y)
                                     - self._basic_length(x) - self._basic_length(y))
            total += k
        return total


class Caption:
    """Draws text at the top-left of a frame: white with a dark outline, legible on sky and floor.

    Pixel for pixel what ``ImageDraw.multiline_text`` draws for the wrapped text (``tests/test_video.py``
    holds it to that), at a fraction of the cost: only the rows the text covers are handed to Pillow, and each
    field (the caption's double-space separated parts) is drawn by itself at the sub-pixel x where it stands in
    its line, so the fields that do not change from frame to frame (scenario, backend, legend) reuse their
    glyph masks (:class:`_MaskCachedFont`) and only the time is rasterised anew."""

    def __init__(self, size_px: int) -> None:
        self.font = _MaskCachedFont(size_px)
        self.margin = max(4, size_px // 2)
        self.stroke = max(1, size_px // 8)
        probe = ImageDraw.Draw(Image.new("L", (1, 1)))
        one = probe.textbbox((0, 0), "A", font=self.font, stroke_width=self.stroke)[3]
        #: px from one line's top to the next's, as multiline_text spaces them
        self.line_step = probe.multiline_textbbox((0, 0), "A\nA", font=self.font, stroke_width=self.stroke)[3] - one
        #: px below a line's top that its stroked glyphs can reach (descenders, outline)
        self.line_depth = probe.textbbox((0, 0), "gjpqy|()", font=self.font, stroke_width=self.stroke)[3] + 2

    def draw(self, frame: np.ndarray, text: str) -> np.ndarray:
        """frame (H, W, 3) uint8 with ``text`` drawn on it (a new array; ``frame`` is not modified)."""
        lines = _wrap(text, self.font, frame.shape[1] - 2 * self.margin)
        rows = min(frame.shape[0], self.margin + (len(lines) - 1) * self.line_step + self.line_depth)
        out = frame.copy()
        band = Image.fromarray(out[:rows])
        pen = ImageDraw.Draw(band)
        for j, line in enumerate(lines):
            x, y = float(self.margin), self.margin + j * self.line_step
            for field in line.split("  "):
                pen.text((x, y), field, font=self.font, fill=(255, 255, 255), stroke_width=self.stroke,
                         stroke_fill=(0, 0, 0))
                x += self.font.getlength(field + "  ")
        out[:rows] = np.asarray(band)
        return out


def iter_frames(
    model: mujoco.MjModel,
    times: np.ndarray,
    qpos: np.ndarray,
    options: VideoOptions,
    *,
    ghost_qpos: np.ndarray | None = None,
    ghost_xy: np.ndarray | None = None,
    path_xy: np.ndarray | None = None,
    caption: Callable[[int, float], str] | None = None,
    frames: range | None = None,
) -> Iterator[tuple[int, float, np.ndarray]]:
    """Yield ``(k, t_k, frame)`` for each frame of the window (module docstring: the timing rule), or for the
    window's frames ``frames`` only (a range of frame numbers k, step 1, inside [0, F); k stays the window's).

    model: the model the trajectory was logged with (not modified: rendering works on a copy).
    times: (T,) s; qpos: (T, nq); ghost_qpos: (T, nq) or None, drawn translucent in options.ghost_rgba;
    ghost_xy: (T, P, 2) m or None, a polyline per sample (e.g. the ideal snake's centre line) drawn on the
    ground in options.ghost_rgba at alpha 1, options.ghost_width_px wide; path_xy: (P, 2) m or None, drawn on
    the ground z = 0; caption(k, t_k) -> text drawn at the top-left.
    frame: (height, width, 3) uint8 RGB, a fresh array each time.
    Raises ValueError for bad input (before any GL work) and GLUnavailableError without a GL context.
    Close the generator (or exhaust it) to free the GL context.
    """
    times = np.asarray(times, dtype=float)
    qpos = np.asarray(qpos, dtype=float)
    ghost_qpos = None if ghost_qpos is None else np.asarray(ghost_qpos, dtype=float)
    path_xy = None if path_xy is None else np.asarray(path_xy, dtype=float)
    ghost_xy = None if ghost_xy is None else np.asarray(ghost_xy, dtype=float)
    _check_trajectory(model, times, qpos, ghost_qpos, path_xy, ghost_xy)
    t0, t1 = _window(times, options)
    t_frames = frame_times(t0, t1, options.fps)
    frames = _check_frames(frames, t_frames.size)
    t_frames = t_frames[frames.start:frames.stop]
    idx = sample_indices(times, t_frames)
    camera = _resolve_camera(model, options.camera)

    # Rendering works on a copy: the offscreen buffer must hold the frame size and MSAA is set per context.
    render_model = copy.deepcopy(model)
    # the offscreen buffer exactly the frame's size: a larger one (the snake's models ask for 1280x720) is cleared
    # whole every frame, 3x the pixels, for nothing (the frame is the viewport's width x height either way)
    render_model.vis.global_.offwidth = options.width
    render_model.vis.global_.offheight = options.height
    render_model.vis.quality.offsamples = options.msaa_samples
    if options.numslices is not None:
        render_model.vis.quality.numslices = options.numslices
        render_model.vis.quality.numstacks = options.numslices // 2
    scene_option = mujoco.MjvOption()
    if options.show_contacts:
        _show_self_contacts(render_model, scene_option, options.contact_force_m_per_n)
    data = mujoco.MjData(render_model)
    ghost_model = None if ghost_qpos is None else _ghost_model(render_model, options.ghost_rgba)
    ghost_data = None if ghost_model is None else mujoco.MjData(ghost_model)
    segments = np.zeros((0, 2, 3)) if path_xy is None else _path_segments(path_xy)
    path_rgba = np.asarray(options.path_rgba, dtype=np.float32)
    text = None if caption is None else Caption(options.caption_px)
    perturb = mujoco.MjvPerturb()
    ghost_line_rgba = np.array([*options.ghost_rgba[:3], 1.0], dtype=np.float32)
    n_ghost_lines = 0 if ghost_xy is None else ghost_xy.shape[1] - 1
    max_geom = 2 * model.ngeom + len(segments) + n_ghost_lines + 200  # main + ghost + path + decor margin

    floor = flat_ground_geom(render_model)
    flat_ground = floor is not None
    with offscreen_renderer(render_model, options.width, options.height, max_geom) as renderer:
        scene = renderer.scene
        scene.flags[mujoco.mjtRndFlag.mjRND_SHADOW] = options.shadows
        scene.flags[mujoco.mjtRndFlag.mjRND_REFLECTION] = options.reflection
        # the floor's grid only under the camera (same pixels; a shadow or reflection pass could show more)
        floor_cells = (FloorWindow.make(renderer, render_model, floor)
                  if floor is not None and options.floor_window and not (options.shadows or options.reflection)
                  else None)
        # mjv_updateScene and mjv_addGeoms write the scene's geoms from index 0 up to ngeom and leave those above
        # alone, so when the path would start at the same index as in the last frame its geoms are still there.
        path_at = -1
        for k, t, i in zip(frames, t_frames, idx, strict=True):
            data.qpos[:] = qpos[i]
            data.time = times[i]
            mujoco.mj_forward(render_model, data)
            renderer.update_scene(data, camera=camera, scene_option=scene_option)
            if ghost_data is not None:
                ghost_data.qpos[:] = ghost_qpos[i]
                mujoco.mj_kinematics(ghost_model, ghost_data)
                mujoco.mjv_addGeoms(
                    ghost_model, ghost_data, scene_option, perturb, mujoco.mjtCatBit.mjCAT_DYNAMIC, scene
                )
            if scene.ngeom == path_at:  # the static path is still in the scene where the last frame put it
                scene.ngeom += min(len(segments), scene.maxgeom - scene.ngeom)
            else:
                path_at = scene.ngeom
                _add_lines(scene, segments, path_rgba, options.path_width_px)
            if ghost_xy is not None:
                line = np.column_stack([ghost_xy[i], np.full(ghost_xy.shape[1], 2 * PATH_Z_M)])
                _add_lines(scene, np.stack([line[:-1], line[1:]], axis=1), ghost_line_rgba, options.ghost_width_px)
            sky = sky_visible(scene.camera[0], options.width / options.height, flat_ground)
            scene.flags[mujoco.mjtRndFlag.mjRND_SKYBOX] = sky
            scene.flags[mujoco.mjtRndFlag.mjRND_HAZE] = sky
            if floor_cells is not None and not sky:
                floor_cells.apply(scene, options.width / options.height)
            frame = renderer.render()
            if text is not None:
                frame = text.draw(frame, caption(k, float(t)))
            yield k, float(t), frame


SKY_MARGIN = FOOTPRINT_MARGIN
"""The frustum of :func:`sky_visible` is widened by this fraction on every side (rounding of MuJoCo's own
frustum and aspect-ratio rule)."""


def sky_visible(camera: mujoco.MjvGLCamera, aspect: float, flat_ground: bool) -> bool:
    """Whether any pixel of a frame from ``camera`` (a scene's GL camera after mjv_updateScene; aspect = width /
    height) can show the sky: False only over an infinite flat ground z = 0 (``flat_ground``) with every ray of
    the view frustum meeting the ground nearer than the far clipping plane
    (snake.render.floor_window.ground_footprint exists). Then the skybox and the haze at the horizon cannot
    show, and drawing them only costs llvmpipe time (~5 % of a frame of the side camera, docs/video.md): the
    frame is the same pixel for pixel without them (tests/test_video.py). A ray's height change is linear
    across the image, so the frustum's four corner rays decide it for every pixel."""
    return not flat_ground or ground_footprint(camera, aspect, SKY_MARGIN) is None


def _add_lines(scene: mujoco.MjvScene, segments: np.ndarray, rgba: np.ndarray, width_px: float) -> None:
    """Append GL line segments (S, 2, 3) m to the scene as decor (no shadow), as many as it has room for."""
    for a, b in segments[: max(0, scene.maxgeom - scene.ngeom)]:
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(geom, mujoco.mjtGeom.mjGEOM_LINE, _ZERO3, _ZERO3, _EYE9, rgba)
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_LINE, width_px, a, b)
        geom.category = mujoco.mjtCatBit.mjCAT_DECOR
        geom.castshadow = 0
        scene.ngeom += 1


_CONTACT_POINT_RGBA = (1.0, 0.1, 0.1, 1.0)  # red discs at the contact points
_CONTACT_FORCE_RGBA = (1.0, 0.85, 0.0, 1.0)  # yellow force arrows


def _show_self_contacts(render_model: mujoco.MjModel, scene_option: mujoco.MjvOption, m_per_n: float) -> None:
    """Turn on MuJoCo's contact point and force flags and leave only robot-robot contacts to draw: the
    render copy's world-body geoms (floor, terrain) stop colliding. Forces are drawn along the contact
    normal, ``m_per_n`` m per N."""
    scene_option.flags[mujoco.mjtVisFlag.mjVIS_CONTACTPOINT] = True
    scene_option.flags[mujoco.mjtVisFlag.mjVIS_CONTACTFORCE] = True
    world = render_model.geom_bodyid == 0
    render_model.geom_contype[world] = 0
    render_model.geom_conaffinity[world] = 0
    # MuJoCo draws a force F as an arrow of length vis.map.force * F / stat.meanmass
    render_model.vis.map.force = m_per_n * float(render_model.stat.meanmass)
    render_model.vis.rgba.contactpoint = _CONTACT_POINT_RGBA
    render_model.vis.rgba.contactforce = _CONTACT_FORCE_RGBA
    render_model.vis.scale.forcewidth = 0.15  # x stat.meansize (0.05 m for the snake): 8 mm wide arrows


SEGMENT_X264_PARAMS = "bframes=0"
"""Added to the x264 options of a segment (``render_trajectory(..., frames=...)``): without B-frames a segment's
decode order is its display order, so segments join with timestamps that run on frame by frame; with B-frames
the joined MP4's track came out frames longer than its frames (its average rate 18.75 instead of 20 frames/s on
five segments of 7 frames). It costs the file ~35 % and saves the encoder ~10 % (docs/video.md)."""


def encoder_params(options: VideoOptions, *, segment: bool = False) -> list[str]:
    """ffmpeg output options of libx264 for ``options`` (rate factor, preset, x264 options, playable before
    fully downloaded); ``segment``: for a segment of a video, SEGMENT_X264_PARAMS added (they win)."""
    x264 = ":".join(p for p in (options.x264_params, SEGMENT_X264_PARAMS if segment else "") if p)
    extra = ["-x264-params", x264] if x264 else []
    return ["-crf", str(options.crf), "-preset", options.preset, *extra, "-movflags", "+faststart"]


def concat_videos(parts: Sequence[str | os.PathLike], out_path: str | os.PathLike) -> int:
    """Join MP4 segments of one video (``render_trajectory(..., frames=...)`` with the same options, in frame
    order; coded without B-frames, SEGMENT_X264_PARAMS) into one MP4 at ``out_path`` without re-encoding:
    ffmpeg's concat demuxer with stream copy, so the frames decode exactly as they do from the segments. Written atomically (a temporary file renamed onto
    out_path when complete). Returns the file's size in bytes; RuntimeError with ffmpeg's message if it fails."""
    parts = [Path(p).resolve() for p in parts]
    if not parts:
        raise ValueError("concat_videos: need at least one segment")
    out_path = Path(out_path)
    with atomic_path(out_path) as tmp:
        listing = Path(f"{tmp}.txt")
        try:
            listing.write_text("".join("file '" + str(p).replace("'", "'\\''") + "'\n" for p in parts))
            done = subprocess.run(
                [imageio_ffmpeg.get_ffmpeg_exe(), "-nostdin", "-v", "error", "-y", "-f", "concat", "-safe", "0",
                 "-i", str(listing), "-c", "copy", "-movflags", "+faststart", str(tmp)],
                capture_output=True, text=True)
        finally:
            listing.unlink(missing_ok=True)
        if done.returncode != 0:
            message = (done.stderr.strip().splitlines() or ["no message"])[-1]
            raise RuntimeError(f"joining {len(parts)} video segments into {out_path.name} failed: {message}")
    return out_path.stat().st_size


def render_trajectory(
    model: mujoco.MjModel,
    times: np.ndarray,
    qpos: np.ndarray,
    out_path: str | os.PathLike,
    options: VideoOptions,
    *,
    ghost_qpos: np.ndarray | None = None,
    ghost_xy: np.ndarray | None = None,
    path_xy: np.ndarray | None = None,
    caption: Callable[[int, float], str] | None = None,
    progress: bool = True,
    on_progress: Callable[[int], None] | None = None,
    frames: range | None = None,
) -> RenderStats:
    """Render a logged trajectory to an H.264 MP4 (yuv420p, exactly options.width x options.height).

    times: (T,) s, strictly increasing; qpos: (T, nq); ghost_xy: (T, P, 2) m or None (a centre line per sample
    drawn on the ground, see iter_frames); ghost_qpos: (T, nq) or None (the ideal state at the
    same sample times, drawn translucent); path_xy: (P, 2) m or None (desired head path, drawn on z = 0);
    caption(k, t_k) -> str for frame k at simulated time t_k s (e.g. scenario, backend and time).
    Frames: ``ceil((t_end - t_start) * fps)`` of them, frame k at ``t_start + k / fps`` showing the logged
    sample at or before that time (no interpolation). The window defaults to the whole log.

    Frames go to ffmpeg as they are made (memory stays flat). The file is written under a temporary name
    beside out_path and renamed onto out_path only when complete; on any exception, KeyboardInterrupt
    included, the temporary file is removed and out_path is left as it was (absent if it was absent).
    A progress bar goes to stderr unless progress=False; on_progress(frames written), where given, after each
    frame.
    Raises ValueError for bad input or an unknown camera (before anything is written) and GLUnavailableError
    when no GL context can be made.
    """
    out_path = Path(out_path)
    wall0 = time.perf_counter()
    render_s = encode_s = 0.0
    frames_iter = iter_frames(
        model, times, qpos, options, ghost_qpos=ghost_qpos, ghost_xy=ghost_xy, path_xy=path_xy, caption=caption,
        frames=frames,
    )
    with contextlib.closing(frames_iter), atomic_path(out_path) as tmp:
        # Pull the first frame before starting ffmpeg: input errors and GL errors surface without a child.
        t = time.perf_counter()
        first = next(frames_iter)
        render_s += time.perf_counter() - t
        window = _check_frames(frames, len(frame_times(*_window(np.asarray(times, dtype=float), options),
                                                       options.fps)))
        n_frames = len(window)
        cpu0 = children_cpu_s()
        writer = imageio_ffmpeg.write_frames(
            str(tmp),
            (options.width, options.height),
            fps=options.fps,
            codec="libx264",
            pix_fmt_in="rgb24",
            pix_fmt_out="yuv420p",
            quality=None,
            macro_block_size=2,
            output_params=encoder_params(options, segment=frames is not None),
        )
        writer.send(None)
        ok = False
        try:
            with Progress(n_frames, f"render {out_path.name}", enabled=progress, unit="frames") as bar:
                item = first
                while item is not None:
                    k, _, frame = item
                    t = time.perf_counter()
                    writer.send(np.ascontiguousarray(frame))
                    encode_s += time.perf_counter() - t
                    bar.update(k + 1 - window.start)
                    if on_progress is not None:
                        on_progress(k + 1 - window.start)
                    t = time.perf_counter()
                    item = next(frames_iter, None)
                    render_s += time.perf_counter() - t
            ok = True
        finally:
            t = time.perf_counter()
            if ok:
                writer.close()  # waits for ffmpeg to finish the file
            else:
                with contextlib.suppress(BaseException):
                    writer.throw(KeyboardInterrupt)  # kills ffmpeg at once instead of letting it finish
            encode_s += time.perf_counter() - t
        encoder_cpu_s = children_cpu_s() - cpu0
    return RenderStats(
        path=out_path,
        frames=n_frames,
        width=options.width,
        height=options.height,
        render_s=render_s,
        encode_s=encode_s,
        encoder_cpu_s=encoder_cpu_s,
        wall_s=time.perf_counter() - wall0,
        file_bytes=out_path.stat().st_size,
    )


def save_preview_gif(
    model: mujoco.MjModel,
    times: np.ndarray,
    qpos: np.ndarray,
    out_path: str | os.PathLike,
    options: VideoOptions | None = None,
    *,
    ghost_qpos: np.ndarray | None = None,
    ghost_xy: np.ndarray | None = None,
    path_xy: np.ndarray | None = None,
    caption: Callable[[int, float], str] | None = None,
    max_frames: int = 120,
) -> RenderStats:
    """A small looping GIF (for the README) from the same frame pipeline as :func:`render_trajectory`.

    options default to 320x240 at 10 fps, 4x MSAA (GIF delays are whole centiseconds: use fps dividing 100).
    The frames are held in memory (a GIF is quantised and written at once), hence ValueError when the window
    has more than max_frames frames: shorten it with t_start/t_end or lower fps. Written atomically.
    """
    options = options or VideoOptions(width=320, height=240, fps=10.0, msaa_samples=4)
    n_frames = len(frame_times(*_window(np.asarray(times, dtype=float), options), options.fps))
    if n_frames > max_frames:
        raise ValueError(
            f"save_preview_gif: the window has {n_frames} frames > max_frames={max_frames}; "
            "shorten it (VideoOptions.t_start/t_end) or lower VideoOptions.fps"
        )
    out_path = Path(out_path)
    wall0 = time.perf_counter()
    frames: list[np.ndarray] = []
    frames_iter = iter_frames(
        model, times, qpos, options, ghost_qpos=ghost_qpos, ghost_xy=ghost_xy, path_xy=path_xy, caption=caption
    )
    with contextlib.closing(frames_iter):
        for _, _, frame in frames_iter:
            frames.append(frame)
    render_s = time.perf_counter() - wall0
    t = time.perf_counter()
    # One palette for all frames, from a strip of up to 4 of them, and no dithering: colours do not flicker
    # and, without dither noise, the file is about half the size of one with per-frame palettes.
    strip = np.concatenate(frames[:: max(1, len(frames) // 4)][:4], axis=1)
    palette = Image.fromarray(strip).quantize(colors=256, method=Image.Quantize.MEDIANCUT)
    images = [Image.fromarray(f).quantize(palette=palette, dither=Image.Dither.NONE) for f in frames]
    with atomic_path(out_path) as tmp:
        images[0].save(
            tmp,
            format="GIF",
            save_all=True,
            append_images=images[1:],
            duration=round(1000 / options.fps),
            loop=0,
        )
    encode_s = time.perf_counter() - t
    return RenderStats(
        path=out_path,
        frames=len(images),
        width=options.width,
        height=options.height,
        render_s=render_s,
        encode_s=encode_s,
        encoder_cpu_s=0.0,
        wall_s=time.perf_counter() - wall0,
        file_bytes=out_path.stat().st_size,
    )
