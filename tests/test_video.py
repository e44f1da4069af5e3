"""Tests of the rendering layer (snake/render/video.py) on a small self-made scene, independent of the snake model.

Render tests are marked ``render`` and need an OpenGL context (Mesa EGL on CPU-only machines). They are
skipped when none can be made, unless OMNISNAKE_REQUIRE_GL=1 (CI sets it), which turns the skip into a
failure.

``PYTHONPATH=. python tests/test_video.py`` prints the speed table of docs/video.md.
"""

from __future__ import annotations

import math
import os
import subprocess
import sys
from dataclasses import replace
from pathlib import Path

import imageio.v3 as iio
import mujoco
import numpy as np
import pytest
from PIL import Image, ImageDraw, ImageFont

from snake.io.atomic import PARTIAL_MARK
from snake.render import video

REQUIRE_GL = os.environ.get("OMNISNAKE_REQUIRE_GL") == "1"

# The scene: a textured floor, a light, a free body (red box, yellow sphere, green mast), two named cameras.
# offwidth/offheight are deliberately smaller than the frames asked for: the renderer must not depend on them
# and must not modify the caller's model.
SCENE_XML = """
<mujoco model="video_test">
  <compiler angle="radian"/>
  <visual><global offwidth="320" offheight="240"/></visual>
  <asset>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.35 0.4 0.45" rgb2="0.25 0.3 0.35"
             width="256" height="256"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light name="sun" pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="5 5 0.05" material="grid"/>
    <camera name="top" pos="0 0 3" xyaxes="1 0 0 0 1 0"/>
    <body name="box" pos="0 0 0.1">
      <freejoint name="root"/>
      <camera name="track" mode="trackcom" pos="0 -1.2 0.8" xyaxes="1 0 0 0 0.55 0.83"/>
      <geom name="hull" type="box" size="0.15 0.1 0.05" rgba="0.9 0.2 0.2 1"/>
      <geom name="nose" type="sphere" size="0.06" pos="0.18 0 0" rgba="0.9 0.8 0.1 1"/>
      <geom name="mast" type="capsule" size="0.02" fromto="0 0 0 0 0 0.2" rgba="0.2 0.8 0.3 1"/>
    </body>
  </worldbody>
</mujoco>
"""
LOG_DT_S = 0.002  # logging interval of the synthetic trajectories (the simulator's dt)
BODY_Z_M = 0.1
FAR_AWAY_M = 50.0  # the "empty scene": the body moved this far in x, out of every camera's view

# Thresholds, in 8-bit grey levels after an H.264 round trip (crf 23):
MIN_FRAME_STD = 10.0
"""A frame is 'not blank' if its pixel standard deviation exceeds this (a uniform frame has 0; the floor's
checker alone gives ~16, with the body ~19)."""
MIN_OBJECT_DIFF = 25.0
"""Mean |difference| over a patch that an object covers, against the same patch without it. Red box on
grey-blue floor differs by ~100; the 30 %-alpha ghost by ~40."""
MAX_CODEC_NOISE = 4.0
"""Mean |difference| over a patch that should be identical in both videos (lossy coding of the rest differs
a little)."""
PATCH_HALF_PX = 6


@pytest.fixture(scope="module")
def model() -> mujoco.MjModel:
    return mujoco.MjModel.from_xml_string(SCENE_XML)


def trajectory(
    model: mujoco.MjModel, duration_s: float, x_m: float = 0.0, y_m: float = 0.0, vx_m_s: float = 0.0
) -> tuple[np.ndarray, np.ndarray]:
    """times: (T,) s on the LOG_DT_S grid from 0 to duration_s; qpos: (T, nq), the body at (x + vx t, y)."""
    times = np.arange(round(duration_s / LOG_DT_S) + 1) * LOG_DT_S
    qpos = np.zeros((len(times), model.nq))
    qpos[:, 0] = x_m + vx_m_s * times
    qpos[:, 1] = y_m
    qpos[:, 2] = BODY_Z_M
    qpos[:, 3] = 1.0  # identity quaternion
    return times, qpos


def read_mp4(path: Path) -> np.ndarray:
    """(F, H, W, 3) uint8, all frames."""
    return iio.imread(path, index=None)


def project(
    model: mujoco.MjModel, camera: str, point_world: np.ndarray, width: int, height: int, qpos: np.ndarray
) -> tuple[int, int]:
    """Pixel (column, row) of a world point (m) in a fixed perspective camera (pinhole model, own code)."""
    data = mujoco.MjData(model)
    data.qpos[:] = qpos
    mujoco.mj_forward(model, data)
    cam = data.camera(camera)
    p_cam = cam.xmat.reshape(3, 3).T @ (point_world - cam.xpos)  # camera frame: x right, y up, looks along -z
    f_px = 0.5 * height / math.tan(0.5 * math.radians(model.camera(camera).fovy[0]))
    return round(0.5 * width + f_px * p_cam[0] / -p_cam[2]), round(0.5 * height - f_px * p_cam[1] / -p_cam[2])


def patch_diff(a: np.ndarray, b: np.ndarray, col: int, row: int) -> float:
    """Mean |a - b| (grey levels) over the square patch centred at (col, row)."""
    sl = (
        slice(row - PATCH_HALF_PX, row + PATCH_HALF_PX + 1),
        slice(col - PATCH_HALF_PX, col + PATCH_HALF_PX + 1),
    )
    return float(np.mean(np.abs(a[sl].astype(float) - b[sl].astype(float))))


def leftovers(directory: Path) -> list[str]:
    return sorted(p.name for p in directory.iterdir() if PARTIAL_MARK in p.name)


# ---------------------------------------------------------------- frame timing and options (no GL needed)


def test_frame_times_count_is_ceil_of_window_times_fps() -> None:
    assert len(video.frame_times(0.0, 10.0, 30.0)) == 300  # 10 * 30 exactly, despite 0.1 * 30 != 3 in floats
    assert len(video.frame_times(0.25, 0.9, 20.0)) == math.ceil(0.65 * 20)  # 13: a partial last frame counts
    assert len(video.frame_times(0.0, 0.01, 30.0)) == 1
    t = video.frame_times(1.0, 2.0, 25.0)
    np.testing.assert_array_equal(t, 1.0 + np.arange(25) / 25.0)
    assert t[-1] < 2.0


def test_sample_indices_pick_the_sample_at_or_before_each_frame() -> None:
    times = np.arange(5001) * LOG_DT_S  # 0 .. 10 s; 1/30 s is not on the grid, 0.1 s is (up to rounding)
    t_frames = video.frame_times(0.0, 10.0, 30.0)
    idx = video.sample_indices(times, t_frames)
    assert np.all(times[idx] <= t_frames + video.TIME_TOL_S)
    assert np.all(times[np.minimum(idx + 1, len(times) - 1)] > t_frames - video.TIME_TOL_S)
    assert idx[3] == 50  # t = 0.1 s is sample 50 even though 3 / 30 and 50 * 0.002 round differently
    np.testing.assert_array_equal(
        video.sample_indices(np.array([0.0, 1.0]), np.array([-1.0, 0.5, 1.0, 7.0])), [0, 0, 1, 1]
    )


@pytest.mark.parametrize(
    ("field", "value"),
    [
        ("width", 641),
        ("width", 8),
        ("height", 0),
        ("height", 479),
        ("fps", 0.0),
        ("fps", float("nan")),
        ("crf", 52),
        ("preset", "warp"),
        ("msaa_samples", 3),
        ("numslices", 2),
        ("camera", ""),
        ("ghost_rgba", (1, 1, 1)),
        ("path_rgba", (1, 1, 1, 2)),
        ("path_width_px", 0.0),
        ("caption_px", 2),
        ("t_start", float("inf")),
        ("x264_params", "me=dia; rm -rf x"),
        ("x264_params", "me"),
    ],
)
def test_options_reject_bad_values_naming_field_and_value(field: str, value: object) -> None:
    with pytest.raises(ValueError, match=rf"VideoOptions\.{field}=") as err:
        video.VideoOptions(**{field: value})
    assert repr(value) in str(err.value)


def test_options_reject_empty_window() -> None:
    with pytest.raises(ValueError, match=r"VideoOptions\.t_end=1\.0 s: need t_end > t_start=1\.0"):
        video.VideoOptions(t_start=1.0, t_end=1.0)


def test_unknown_camera_lists_the_models_cameras_and_writes_nothing(model, tmp_path) -> None:
    times, qpos = trajectory(model, 1.0)
    out = tmp_path / "v.mp4"
    with pytest.raises(ValueError, match=r"camera='side'.*\['top', 'track'\]"):
        video.render_trajectory(model, times, qpos, out, video.VideoOptions(camera="side"), progress=False)
    assert not out.exists() and leftovers(tmp_path) == []


@pytest.mark.parametrize(
    ("kwargs", "match"),
    [
        ({"qpos_cols": 6}, r"qpos: need shape \(T, nq\)"),
        ({"ghost_rows": 3}, r"ghost_qpos: need the shape of qpos"),
        ({"window": (0.5, 2.0)}, r"VideoOptions\.t_end=2\.0 s: need a time in"),
        ({"window": (-1.0, 0.5)}, r"VideoOptions\.t_start=-1\.0 s"),
    ],
)
def test_bad_trajectory_is_rejected_before_writing(model, tmp_path, kwargs, match) -> None:
    times, qpos = trajectory(model, 1.0)
    ghost = qpos[: kwargs.get("ghost_rows", len(qpos))]
    qpos = qpos[:, : kwargs.get("qpos_cols", model.nq)]
    t0, t1 = kwargs.get("window", (None, None))
    out = tmp_path / "v.mp4"
    with pytest.raises(ValueError, match=match):
        video.render_trajectory(
            model,
            times,
            qpos,
            out,
            video.VideoOptions(camera="top", t_start=t0, t_end=t1),
            ghost_qpos=ghost,
            progress=False,
        )
    assert not out.exists() and leftovers(tmp_path) == []


def test_no_gl_context_gives_one_line_fix_and_writes_nothing(model, tmp_path, monkeypatch) -> None:
    def no_context(*args, **kwargs):
        raise RuntimeError("eglInitialize failed\n(details)")

    monkeypatch.setattr(mujoco, "MjrContext", no_context)
    times, qpos = trajectory(model, 1.0)
    out = tmp_path / "v.mp4"
    with pytest.raises(video.GLUnavailableError) as err:
        video.render_trajectory(model, times, qpos, out, video.VideoOptions(camera="top"), progress=False)
    message = str(err.value)
    assert "\n" not in message
    assert "MUJOCO_GL=egl" in message and "--no-video" in message and "apt-get install" in message
    assert not out.exists() and leftovers(tmp_path) == []


# ---------------------------------------------------------------- rendering (needs GL)


def test_mujoco_imported_first_without_mujoco_gl_gives_one_line_fix(tmp_path) -> None:
    """mujoco fixes its GL backend at import: imported before snake with MUJOCO_GL unset it picks GLFW, which
    needs a display. Headless, rendering then fails with one line that says to set MUJOCO_GL."""
    env = {k: v for k, v in os.environ.items() if k not in ("MUJOCO_GL", "DISPLAY", "WAYLAND_DISPLAY")}
    code = (
        "import mujoco\n"
        "import numpy as np\n"
        "from snake.render import video\n"
        "m = mujoco.MjModel.from_xml_string('<mujoco><worldbody><geom size=\"1\"/></worldbody></mujoco>')\n"
        "try:\n"
        "    list(video.iter_frames(m, np.array([0.0, 0.1]), np.zeros((2, 0)), video.VideoOptions(camera=None)))\n"
        "except video.GLUnavailableError as err:\n"
        "    print('error:', err)\n"
    )
    root = Path(__file__).resolve().parents[1]
    done = subprocess.run(
        [sys.executable, "-c", code], cwd=root, env=env, capture_output=True, text=True, timeout=120
    )
    lines = done.stdout.strip().splitlines()
    assert len(lines) == 1 and "set MUJOCO_GL=egl before importing mujoco" in lines[0], done.stdout + done.stderr


@pytest.mark.render
@pytest.mark.parametrize(
    ("width", "height", "fps", "window"),
    [
        (640, 480, 10.0, (None, None)),  # whole 1 s log: 10 frames
        (320, 200, 20.0, (0.25, 0.9)),  # not a multiple of 16, partial window: ceil(0.65 * 20) = 13 frames
    ],
)
def test_mp4_has_ceil_window_fps_frames_of_the_asked_size(
    gl, model, tmp_path, width, height, fps, window
) -> None:
    times, qpos = trajectory(model, 1.0, x_m=-0.2, vx_m_s=0.4)
    t0, t1 = window
    out = tmp_path / "clip.mp4"
    options = video.VideoOptions(width=width, height=height, fps=fps, t_start=t0, t_end=t1, camera="track")
    stats = video.render_trajectory(model, times, qpos, out, options, progress=False)

    n_expected = math.ceil(((t1 or times[-1]) - (t0 or times[0])) * fps)
    frames = read_mp4(out)
    assert frames.shape == (n_expected, height, width, 3)
    meta = iio.immeta(out)
    assert meta["codec"] == "h264" and meta["pix_fmt"].startswith("yuv420p")
    assert out.read_bytes()[4:8] == b"ftyp"  # an MP4 container
    assert stats.frames == n_expected and stats.file_bytes == out.stat().st_size
    assert stats.width == width and stats.height == height
    assert min(float(f.std()) for f in frames) > MIN_FRAME_STD
    assert leftovers(tmp_path) == []
    assert (model.vis.global_.offwidth, model.vis.global_.offheight) == (320, 240)  # caller's model untouched


W_TOP, H_TOP = 320, 240  # small frames for the pixel tests
TOP = video.VideoOptions(width=W_TOP, height=H_TOP, fps=10.0, camera="top", ghost_rgba=(0.3, 0.7, 1.0, 0.3))


@pytest.fixture(scope="module")
def top_renders(gl, model, tmp_path_factory) -> dict[str, np.ndarray]:
    """One 0.5 s (5-frame) top-view render per variant, read back: empty scene, body, body + ghost, + path."""
    directory = tmp_path_factory.mktemp("top")
    times, body = trajectory(model, 0.5)
    _, empty = trajectory(model, 0.5, x_m=FAR_AWAY_M)
    _, ghost = trajectory(model, 0.5, y_m=GHOST_Y_M)
    path = np.column_stack([np.linspace(-0.6, 0.6, 50), np.full(50, PATH_Y_M)])
    variants = {
        "empty": dict(qpos=empty),
        "body": dict(qpos=body),
        "ghost": dict(qpos=body, ghost_qpos=ghost),
        "opaque_ghost": dict(
            qpos=body, ghost_qpos=ghost, options=replace(TOP, ghost_rgba=(0.3, 0.7, 1.0, 1.0))
        ),
        "path": dict(qpos=body, path_xy=path),
        # a centre-line ghost straight across the view at GHOST_Y_M, the same at every sample
        "ghost_line": dict(
            qpos=body,
            ghost_xy=np.repeat([[[-0.6, GHOST_Y_M], [0.6, GHOST_Y_M]]], times.size, axis=0),
            options=replace(TOP, ghost_rgba=(0.2, 1.0, 0.3, 0.35)),
        ),
        "caption": dict(qpos=body, caption=lambda k, t: f"test  mujoco  t = {t:4.2f} s"),
    }
    out = {}
    for name, kw in variants.items():
        video.render_trajectory(
            model,
            times,
            kw.pop("qpos"),
            directory / f"{name}.mp4",
            kw.pop("options", TOP),
            progress=False,
            **kw,
        )
        out[name] = read_mp4(directory / f"{name}.mp4")[-1]
    return out


GHOST_Y_M = 0.45  # ghost offset sideways, clear of the body in the top view
PATH_Y_M = -0.4
HULL_X_M = -0.08  # a point on the red hull's top, clear of the mast and the nose in the top view


def body_pixel(model: mujoco.MjModel, x_m: float = HULL_X_M, y_m: float = 0.0) -> tuple[int, int]:
    _, qpos = trajectory(model, 0.0)
    return project(model, "top", np.array([x_m, y_m, BODY_Z_M + 0.05]), W_TOP, H_TOP, qpos[0])


@pytest.mark.render
def test_body_is_visible_where_it_projects(model, top_renders) -> None:
    col, row = body_pixel(model, x_m=HULL_X_M)
    assert patch_diff(top_renders["body"], top_renders["empty"], col, row) > MIN_OBJECT_DIFF
    corner = (PATCH_HALF_PX + 2, PATCH_HALF_PX + 2)
    assert patch_diff(top_renders["body"], top_renders["empty"], *corner) < MAX_CODEC_NOISE
    box = top_renders["body"][row - 3 : row + 4, col - 3 : col + 4].reshape(-1, 3).mean(axis=0)
    assert box[0] > box[1] + 40 and box[0] > box[2] + 40  # the red hull


@pytest.mark.render
def test_ghost_is_drawn_translucent_at_its_own_place(model, top_renders) -> None:
    col, row = body_pixel(model, y_m=GHOST_Y_M)
    with_ghost, without = top_renders["ghost"], top_renders["body"]
    assert patch_diff(with_ghost, without, col, row) > MIN_OBJECT_DIFF
    ghost_rgb = with_ghost[row - 3 : row + 4, col - 3 : col + 4].reshape(-1, 3).mean(axis=0)
    floor_rgb = without[row - 3 : row + 4, col - 3 : col + 4].reshape(-1, 3).mean(axis=0)
    assert ghost_rgb[2] - ghost_rgb[0] > floor_rgb[2] - floor_rgb[0] + 20  # bluer than the floor behind it
    # Translucent: it changes the floor less than the same ghost drawn opaque does.
    assert patch_diff(with_ghost, without, col, row) < 0.8 * patch_diff(
        top_renders["opaque_ghost"], without, col, row
    )
    # The body itself is unchanged by the ghost.
    assert patch_diff(with_ghost, without, *body_pixel(model)) < MAX_CODEC_NOISE


@pytest.mark.render
def test_centre_line_ghost_is_drawn_opaque_on_the_ground(model, top_renders) -> None:
    """ghost_xy is drawn as a line on the ground in the ghost colour at full alpha; the body is untouched."""
    _, qpos = trajectory(model, 0.0)
    col, row = project(model, "top", np.array([0.3, GHOST_Y_M, 0.0]), W_TOP, H_TOP, qpos[0])
    with_line, without = top_renders["ghost_line"], top_renders["body"]
    assert patch_diff(with_line, without, col, row) > MIN_OBJECT_DIFF
    rgb = with_line[row - 1 : row + 2, col - 1 : col + 2].reshape(-1, 3).mean(axis=0)
    assert rgb[1] > rgb[0] + 40 and rgb[1] > rgb[2] + 40  # green
    assert patch_diff(with_line, without, *body_pixel(model)) < MAX_CODEC_NOISE


def test_ghost_xy_shape_is_checked(model) -> None:
    times, qpos = trajectory(model, 0.5)
    with pytest.raises(ValueError, match="ghost_xy"):
        list(video.iter_frames(model, times, qpos, TOP, ghost_xy=np.zeros((times.size, 1, 2))))


def test_caption_wraps_at_its_field_separators() -> None:
    """A caption too wide for the frame breaks at its double spaces; no line is wider than the frame (less the
    margins) unless it is a single field; nothing is lost."""
    text = "fig9  mujoco  (green: ideal)  t = 12.34 s  joint 4 at bend limit: 39.6 deg"
    font = ImageFont.load_default(size=16)
    for width in (160, 400, 2000):
        lines = video.caption_lines(text, width, 16)
        assert "  ".join(lines) == text
        margin = max(4, 16 // 2)
        assert all(font.getlength(line) <= width - 2 * margin or "  " not in line for line in lines)
    assert len(video.caption_lines(text, 160, 16)) > len(video.caption_lines(text, 400, 16)) >= 2
    assert video.caption_lines(text, 2000, 16) == [text]


def test_caption_draws_what_pillows_multiline_text_draws() -> None:
    """Caption (drawn field by field on the rows it covers, glyph masks kept between frames) gives the pixels of
    Pillow's own multiline_text of the wrapped text, white with a black outline, over a random background: for
    one-line and wrapped captions, the time changing from frame to frame and captions drawn a second time."""
    rng = np.random.default_rng(7)
    for width in (640, 320):
        caption = video.Caption(16)
        for t in (0.0, 12.34, 59.99, 12.34):
            for note in ("", "  joint 4 at bend limit: 40 deg (limit 40)"):
                text = f"fig9  mujoco  (green: ideal)  t = {t:5.2f} s{note}"
                frame = rng.integers(0, 256, (120, width, 3), dtype=np.uint8)
                reference = Image.fromarray(frame)
                ImageDraw.Draw(reference).multiline_text(
                    (caption.margin, caption.margin), "\n".join(video.caption_lines(text, width, 16)),
                    font=ImageFont.load_default(size=16), fill=(255, 255, 255), stroke_width=caption.stroke,
                    stroke_fill=(0, 0, 0))
                drawn = caption.draw(frame, text)
                assert np.array_equal(drawn, np.asarray(reference)), (width, text)
                assert not np.array_equal(drawn, frame)


def test_caption_font_lengths_are_pillows_to_the_last_bit() -> None:
    """The caption font's text lengths, summed from kept character advances and pair kerning, equal Pillow's
    getlength exactly (the basic layout's lengths are whole 1/64 px per glyph): random printable strings,
    captions, and the same strings asked again."""
    font = video._MaskCachedFont(16)
    pillow = ImageFont.load_default(size=16)
    assert font.layout_engine == pillow.layout_engine
    rng = np.random.default_rng(3)
    printable = [chr(c) for c in range(32, 127)] + ["°", "é", "±"]
    strings = ["".join(rng.choice(printable, size=int(rng.integers(1, 60)))) for _ in range(300)]
    strings += [f"fig9  mujoco  (green: ideal)  t = {t:5.2f} s" for t in np.arange(0, 3, 1 / 30)]
    for s in strings + strings[:50]:
        assert font.getlength(s) == pillow.getlength(s), repr(s)


@pytest.mark.render
def test_path_line_is_drawn_on_the_ground(model, top_renders) -> None:
    _, qpos = trajectory(model, 0.0)
    col, row = project(model, "top", np.array([0.3, PATH_Y_M, 0.0]), W_TOP, H_TOP, qpos[0])
    line = top_renders["path"][row - 2 : row + 3, col]
    base = top_renders["body"][row - 2 : row + 3, col]
    assert float(np.abs(line.astype(float) - base.astype(float)).max()) > 2 * MIN_OBJECT_DIFF
    assert patch_diff(top_renders["path"], top_renders["body"], *body_pixel(model)) < MAX_CODEC_NOISE


@pytest.mark.render
def test_caption_is_drawn_at_the_top_left(model, top_renders) -> None:
    assert (
        float(np.abs(top_renders["caption"][:24, :160].astype(float) - top_renders["body"][:24, :160]).mean())
        > 5
    )
    assert patch_diff(top_renders["caption"], top_renders["body"], *body_pixel(model)) < MAX_CODEC_NOISE


@pytest.mark.render
def test_free_camera_renders_the_scene(gl, model, tmp_path) -> None:
    times, qpos = trajectory(model, 0.2)
    out = tmp_path / "free.mp4"
    video.render_trajectory(
        model,
        times,
        qpos,
        out,
        video.VideoOptions(width=160, height=120, fps=10.0, camera=None),
        progress=False,
    )
    frames = read_mp4(out)
    assert frames.shape == (2, 120, 160, 3) and float(frames[0].std()) > MIN_FRAME_STD


@pytest.mark.render
@pytest.mark.parametrize("error", [RuntimeError, KeyboardInterrupt])
def test_failure_while_writing_leaves_no_file(gl, model, tmp_path, error) -> None:
    times, qpos = trajectory(model, 1.0)

    def caption(k: int, t: float) -> str:
        if k == 4:
            raise error("caption failed at frame 4")
        return f"t = {t:.2f} s"

    out = tmp_path / "v.mp4"
    with pytest.raises(error, match="frame 4"):
        video.render_trajectory(model, times, qpos, out, TOP, caption=caption, progress=False)
    assert not out.exists()
    assert leftovers(tmp_path) == []

    # An older file under the final name survives a failed re-render untouched.
    out.write_bytes(b"previous video")
    with pytest.raises(error):
        video.render_trajectory(model, times, qpos, out, TOP, caption=caption, progress=False)
    assert out.read_bytes() == b"previous video" and leftovers(tmp_path) == []


@pytest.mark.render
def test_progress_bar_goes_to_stderr(gl, model, tmp_path, capsys) -> None:
    times, qpos = trajectory(model, 0.3)
    video.render_trajectory(model, times, qpos, tmp_path / "v.mp4", TOP, progress=True)
    captured = capsys.readouterr()
    assert "v.mp4" in captured.err and "100" in captured.err and captured.out == ""


@pytest.mark.render
def test_preview_gif_is_small_and_loops(gl, model, tmp_path) -> None:
    times, qpos = trajectory(model, 1.0, x_m=-0.2, vx_m_s=0.4)
    out = tmp_path / "preview.gif"
    stats = video.save_preview_gif(
        model, times, qpos, out, video.VideoOptions(width=160, height=120, fps=10.0, camera="track")
    )
    with Image.open(out) as gif:
        assert gif.format == "GIF" and gif.size == (160, 120)
        assert gif.n_frames == 10 and gif.info["loop"] == 0 and gif.info["duration"] == 100
    assert stats.frames == 10 and leftovers(tmp_path) == []
    with pytest.raises(ValueError, match="max_frames"):
        video.save_preview_gif(model, times, qpos, tmp_path / "long.gif", max_frames=5)


# ---------------------------------------------------------------- benchmark for docs/video.md


def benchmark(duration_s: float = 10.0, n_render_only: int = 60) -> None:
    """Print render-only cost per frame, and full-pipeline fps, encode cost and file size of 10 s clips.

    Every frame has the ghost, the path and a caption, camera "track".
    """
    import resource
    import time

    def cpu_s() -> float:  # this process, all threads (llvmpipe rasterises on worker threads)
        ru = resource.getrusage(resource.RUSAGE_SELF)
        return ru.ru_utime + ru.ru_stime

    print(f"load average before: {os.getloadavg()[0]:.2f} on {os.cpu_count()} cores")
    scene = mujoco.MjModel.from_xml_string(SCENE_XML)
    times, qpos = trajectory(scene, duration_s, x_m=-0.5, vx_m_s=0.1)
    ghost = qpos.copy()
    ghost[:, 1] += 0.3
    path = np.column_stack([qpos[:, 0], qpos[:, 1] + 0.3])
    extras = dict(ghost_qpos=ghost, path_xy=path, caption=lambda k, t: f"bench  mujoco  t = {t:5.2f} s")
    variants = (
        ("defaults", {}),
        ("msaa_samples=4", {"msaa_samples": 4}),
        ("shadows+reflection", {"shadows": True, "reflection": True}),
    )
    out_dir = Path(os.environ.get("TMPDIR", "/tmp")) / "omnisnake-video-bench"
    print(f"render only (no encoder running), mean of {n_render_only} frames:")
    print("| size | options | render ms/frame (wall) | render fps | CPU ms/frame |")
    print("|---|---|---|---|---|")
    for w, h in ((640, 480), (1280, 720)):
        for label, extra in variants:
            opts = video.VideoOptions(width=w, height=h, camera="track", **extra)
            frames = video.iter_frames(scene, times, qpos, opts, **extras)
            next(frames)  # context creation and first frame excluded
            t0, c0 = time.perf_counter(), cpu_s()
            for _ in range(n_render_only):
                next(frames)
            ms = 1e3 * (time.perf_counter() - t0) / n_render_only
            cpu_ms = 1e3 * (cpu_s() - c0) / n_render_only
            frames.close()
            print(f"| {w}x{h} | {label} | {ms:.1f} | {1e3 / ms:.1f} | {cpu_ms:.1f} |")
    print(f"\nfull pipeline, {duration_s:g} s clip at 30 fps (render and ffmpeg share the cores):")
    print("| size | options | frames | fps | render ms/f | encode wait ms/f | ffmpeg CPU ms/f | kB |")
    print("|---|---|---|---|---|---|---|---|")
    for w, h in ((640, 480), (1280, 720)):
        for label, extra in variants[:2]:
            opts = video.VideoOptions(width=w, height=h, camera="track", **extra)
            s = video.render_trajectory(
                scene, times, qpos, out_dir / f"{w}x{h}-{label}.mp4", opts, progress=False, **extras
            )
            print(
                f"| {w}x{h} | {label} | {s.frames} | {s.fps:.1f} | {s.render_ms_per_frame:.1f} | "
                f"{s.encode_ms_per_frame:.1f} | {s.encoder_cpu_ms_per_frame:.1f} | {s.file_bytes / 1e3:.0f} |"
            )
    print(f"load average after: {os.getloadavg()[0]:.2f}")


if __name__ == "__main__":
    benchmark()


def test_a_segments_frames_are_those_frames_of_the_whole_window(gl, model) -> None:
    """iter_frames(frames=range(a, b)) yields frames a .. b-1 of the window, numbered as in the window, pixel for
    pixel (before any encoding): a video cut into segments shows what the whole render shows."""
    times, qpos = trajectory(model, 1.0, x_m=-0.2, vx_m_s=0.4)
    options = video.VideoOptions(width=160, height=120, fps=10.0, camera="track")
    caption = lambda k, t: f"frame {k}  t = {t:5.2f} s"  # noqa: E731 (the caption shows the frame number)
    whole = list(video.iter_frames(model, times, qpos, options, caption=caption))
    part = list(video.iter_frames(model, times, qpos, options, caption=caption, frames=range(3, 7)))
    assert [k for k, _, _ in part] == [3, 4, 5, 6]
    for (k, t, frame), (k2, t2, frame2) in zip(part, whole[3:7], strict=True):
        assert (k, t) == (k2, t2) and np.array_equal(frame, frame2)
    with pytest.raises(ValueError, match=r"frames=range\(8, 11\): need a non-empty range"):
        next(video.iter_frames(model, times, qpos, options, frames=range(8, 11)))


def test_joined_segments_decode_to_the_segments_frames(gl, model, tmp_path) -> None:
    """concat_videos joins MP4 segments without re-encoding: the joined file has every frame of the segments in
    order, decodes to exactly their pixels, lasts frames / fps, and leaves no temporary file."""
    times, qpos = trajectory(model, 1.0, x_m=-0.2, vx_m_s=0.4)
    options = video.VideoOptions(width=160, height=120, fps=10.0, camera="track")
    parts = []
    for a, b in [(0, 4), (4, 9), (9, 10)]:
        parts.append(tmp_path / f"part{a}.mp4")
        stats = video.render_trajectory(model, times, qpos, parts[-1], options, progress=False, frames=range(a, b))
        assert stats.frames == b - a
    size = video.concat_videos(parts, tmp_path / "joined.mp4")
    joined = read_mp4(tmp_path / "joined.mp4")
    assert size == (tmp_path / "joined.mp4").stat().st_size
    assert np.array_equal(joined, np.concatenate([read_mp4(p) for p in parts]))
    meta = iio.immeta(tmp_path / "joined.mp4")
    assert meta["duration"] == pytest.approx(1.0, abs=1e-3) and meta["fps"] == pytest.approx(10.0, abs=1e-3)
    assert leftovers(tmp_path) == []
    with pytest.raises(RuntimeError, match="joining 1 video segments into bad.mp4 failed"):
        (tmp_path / "junk.mp4").write_bytes(b"not a video")
        video.concat_videos([tmp_path / "junk.mp4"], tmp_path / "bad.mp4")
    assert not (tmp_path / "bad.mp4").exists() and leftovers(tmp_path) == []


SKY_XML = """
<mujoco model="sky_test">
  <visual><global offwidth="160" offheight="120"/></visual>
  <asset>
    <texture type="skybox" builtin="gradient" rgb1="0.3 0.5 0.7" rgb2="0 0 0" width="64" height="384"/>
    <texture name="grid" type="2d" builtin="checker" rgb1="0.35 0.4 0.45" rgb2="0.25 0.3 0.35" width="64" height="64"/>
    <material name="grid" texture="grid" texrepeat="8 8"/>
  </asset>
  <worldbody>
    <light pos="0 0 4" dir="0 0 -1" directional="true"/>
    <geom name="floor" type="plane" size="0 0 0.05" material="grid"/>
    <camera name="down" pos="0 -1 1.2" xyaxes="1 0 0 0 0.8 0.6"/>
    <camera name="level" pos="0 -1 0.3" xyaxes="1 0 0 0 0 1"/>
    <body pos="0 0 0.1"><freejoint/><geom type="box" size="0.1 0.1 0.1" rgba="0.9 0.2 0.2 1"/></body>
  </worldbody>
</mujoco>
"""


def test_the_sky_is_skipped_only_where_no_pixel_can_show_it(gl, monkeypatch) -> None:
    """Over an infinite flat floor a camera pitched down far enough never shows the sky: its frames are drawn
    without skybox and haze and are the same pixel for pixel as with them; a camera looking level shows the sky
    and keeps them; a finite floor (the scene of the other tests) always keeps them."""
    model = mujoco.MjModel.from_xml_string(SKY_XML)
    times, qpos = np.array([0.0, 0.5]), np.tile([0, 0, 0.1, 1, 0, 0, 0], (2, 1)).astype(float)
    seen = []
    real = video.sky_visible

    def spy(*args):
        seen.append(real(*args))
        return seen[-1]

    for camera, expected in (("down", False), ("level", True)):
        options = video.VideoOptions(width=160, height=120, fps=4.0, camera=camera)
        seen.clear()
        monkeypatch.setattr(video, "sky_visible", spy)
        auto = [f for _, _, f in video.iter_frames(model, times, qpos, options)]
        assert seen == [expected] * len(auto), camera
        monkeypatch.setattr(video, "sky_visible", lambda *args: True)
        drawn = [f for _, _, f in video.iter_frames(model, times, qpos, options)]
        assert all(np.array_equal(a, b) for a, b in zip(auto, drawn, strict=True)), camera
    monkeypatch.setattr(video, "sky_visible", spy)
    seen.clear()
    finite = mujoco.MjModel.from_xml_string(SCENE_XML)  # a 5 m x 5 m floor, seen from straight above
    t, q = trajectory(finite, 0.5)
    list(video.iter_frames(finite, t, q, video.VideoOptions(width=160, height=120, fps=4.0, camera="top")))
    assert seen and all(seen)
