"""The floor's grid drawn only under the camera (snake.render.floor_window): the ground footprint against its
closed form, and frames pixel for pixel those of MuJoCo's whole grid while the window is in use and moves."""

from __future__ import annotations

import math

import mujoco
import numpy as np
import pytest

from snake.model.builder import build_model
from snake.model.params import ModelParams
from snake.render import floor_window, video


def gl_camera(pos, forward, up, *, near=0.01, far=100.0, half_h=0.004, half_w=0.005, ortho=False):
    cam = mujoco.MjvGLCamera()
    cam.pos[:] = pos
    cam.forward[:] = forward
    cam.up[:] = up
    cam.frustum_near, cam.frustum_far = near, far
    cam.frustum_bottom, cam.frustum_top = -half_h, half_h
    cam.frustum_center, cam.frustum_width = 0.0, half_w
    cam.orthographic = int(ortho)
    return cam


def test_footprint_of_a_camera_looking_straight_down_is_its_frustum_scaled_by_height() -> None:
    """Looking down from height h, a corner ray (x, y) / near per unit depth meets the ground h depth units away:
    the footprint is the rectangle of half sides h x half_w / near and h x half_h / near (each widened by the
    margin; half_w from the aspect when that is wider), centred under the camera."""
    h, near, half_h, half_w = 1.5, 0.01, 0.004, 0.005
    cam = gl_camera((1.0, 2.0, h), (0, 0, -1), (0, 1, 0), near=near, half_h=half_h, half_w=half_w)
    margin = 0.1
    corners = floor_window.ground_footprint(cam, aspect=1.0, margin=margin)  # aspect 1: half_w stays 0.005
    # right = forward x up = (1, 0, 0): x along +x, y along +y
    hx, hy = h * half_w * (1 + margin) / near, h * half_h * (1 + margin) / near
    expected = [(1 - hx, 2 - hy), (1 - hx, 2 + hy), (1 + hx, 2 - hy), (1 + hx, 2 + hy)]
    # closed form; MjvGLCamera holds float32 (relative rounding ~6e-8 in each field)
    np.testing.assert_allclose(corners, expected, rtol=1e-6, atol=0)
    wide = floor_window.ground_footprint(cam, aspect=2.0, margin=0.0)  # the aspect's half width 0.008 wins
    assert np.ptp(wide[:, 0]) == pytest.approx(2 * h * 2 * half_h / near, rel=1e-6)


def test_footprint_is_unbounded_where_a_ray_misses_the_ground() -> None:
    level = gl_camera((0, 0, 1.0), (0, 1, 0), (0, 0, 1))  # the upper half of the view looks above the horizon
    assert floor_window.ground_footprint(level, 4 / 3) is None
    # pitched down, but the far plane cuts the rays short of the ground
    tilted = (0, math.cos(0.5), -math.sin(0.5))
    up = (0, math.sin(0.5), math.cos(0.5))
    assert floor_window.ground_footprint(gl_camera((0, 0, 1.0), tilted, up), 4 / 3) is not None
    assert floor_window.ground_footprint(gl_camera((0, 0, 1.0), tilted, up, far=1.5), 4 / 3) is None
    assert floor_window.ground_footprint(gl_camera((0, 0, -1.0), (0, 0, 1), (0, 1, 0)), 4 / 3) is None
    assert floor_window.ground_footprint(gl_camera((0, 0, 1.0), (0, 0, -1), (0, 1, 0), ortho=True), 1) is None


def test_plane_grid_cells_are_centred_and_span_more_than_the_far_plane() -> None:
    """The grid MuJoCo's list has for the snake's floor: 200 equal cells centred on the plane's origin, together
    wider than 2.1 zfar (the far plane both ways, so nothing of the infinite floor is cut); a plane of finite
    size is no infinite floor. (That these are MuJoCo's own cells, to the bit, is what the pixel tests below
    check.)"""
    model = build_model(ModelParams())[0]
    geom = floor_window.flat_ground_geom(model)
    assert geom is not None and model.geom(geom).name == "floor"
    gx, gy = floor_window.plane_grid(model, geom)
    n = mujoco.mjMAXPLANEGRID
    zfar = model.vis.map.zfar * model.stat.extent
    for g in (gx, gy):
        assert g.shape == (n + 1,) and g[n // 2] == 0.0
        np.testing.assert_allclose(np.diff(g), np.diff(g)[0], rtol=1e-12)
        assert g[-1] - g[0] > 2.1 * zfar
    assert floor_window.flat_ground_geom(mujoco.MjModel.from_xml_string(
        '<mujoco><worldbody><geom type="plane" size="5 5 0.1"/></worldbody></mujoco>')) is None


def moving_snake(model: mujoco.MjModel, n: int, span_m: float) -> tuple[np.ndarray, np.ndarray]:
    """(times (n,) s, qpos (n, nq)): the snake at rest, its free joint carried span_m along x and 0.6 m in y."""
    free = next(j for j in range(model.njnt) if model.jnt_type[j] == mujoco.mjtJoint.mjJNT_FREE)
    adr = model.jnt_qposadr[free]
    qpos = np.tile(model.qpos0, (n, 1))
    qpos[:, adr] += np.linspace(0.0, span_m, n)
    qpos[:, adr + 1] += np.linspace(0.0, 0.6, n)
    return np.arange(n) / 10.0, qpos


@pytest.mark.render
@pytest.mark.parametrize("camera", ["side", "track", "top"])
def test_windowed_floor_draws_the_pixels_of_mujocos_whole_grid(gl, camera, monkeypatch) -> None:
    """The snake's scene carried 12 m across the floor (MuJoCo re-centres the plane under the camera; the track
    camera's footprint moves against it, so its window is rebuilt on the way): every frame drawn from the window's list is the same pixel for pixel as from MuJoCo's
    whole grid, and every frame is drawn from the window (these cameras see no sky)."""
    model = build_model(ModelParams())[0]
    times, qpos = moving_snake(model, 40, 12.0)
    used, made = [], []
    real_init, real_apply = floor_window.FloorWindow.__init__, floor_window.FloorWindow.apply

    def init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)
        made.append(self)

    def apply(self, *args, **kwargs):
        used.append(real_apply(self, *args, **kwargs))
        return used[-1]

    monkeypatch.setattr(floor_window.FloorWindow, "__init__", init)
    monkeypatch.setattr(floor_window.FloorWindow, "apply", apply)
    frames = {}
    for on in (True, False):
        options = video.VideoOptions(width=320, height=240, fps=10.0, camera=camera, floor_window=on)
        frames[on] = [f for _, _, f in video.iter_frames(model, times, qpos, options)]
    assert used == [True] * len(frames[True])  # only the first pass makes a window; it drew every frame
    assert len(made) == 1 and made[0].rebuilds >= 1
    if camera == "track":  # its footprint moves against the re-centred plane: the rebuilt lists are checked too
        assert made[0].rebuilds > 1
    for k, (a, b) in enumerate(zip(frames[True], frames[False], strict=True)):
        assert np.array_equal(a, b), f"{camera}: frame {k} differs in {int((a != b).any(-1).sum())} pixels"


@pytest.mark.render
def test_no_window_where_the_sky_shows_or_shadows_are_drawn(gl, monkeypatch) -> None:
    """The low camera sees the horizon: MuJoCo's whole grid is drawn (apply is never asked); with shadows on no
    window is made at all."""
    model = build_model(ModelParams())[0]
    times, qpos = moving_snake(model, 3, 0.5)
    made = []
    real_init = floor_window.FloorWindow.__init__
    monkeypatch.setattr(floor_window.FloorWindow, "apply", lambda *a, **k: pytest.fail("apply under an open sky"))

    def init(self, *args, **kwargs):
        real_init(self, *args, **kwargs)
        made.append(self)

    monkeypatch.setattr(floor_window.FloorWindow, "__init__", init)
    list(video.iter_frames(model, times, qpos, video.VideoOptions(width=160, height=120, fps=4.0, camera="low")))
    assert len(made) == 1
    monkeypatch.setattr(floor_window.FloorWindow, "apply", floor_window.FloorWindow.apply)
    list(video.iter_frames(model, times, qpos,
                           video.VideoOptions(width=160, height=120, fps=4.0, camera="side", shadows=True)))
    assert len(made) == 1


@pytest.mark.parametrize("field", ["floor_window", "shadows", "reflection"])
def test_switches_must_be_booleans(field) -> None:
    with pytest.raises(ValueError, match=rf"VideoOptions.{field}='yes': need True or False"):
        video.VideoOptions(**{field: "yes"})


@pytest.mark.render
def test_frames_fall_back_to_mujocos_grid_where_no_window_can_be_made(gl, monkeypatch) -> None:
    """Without PyOpenGL no window is made; a list that fails to compile leaves MuJoCo's list for the rest of
    the video: either way the frames are those of MuJoCo's whole grid."""
    import sys

    model = build_model(ModelParams())[0]
    times, qpos = moving_snake(model, 4, 1.0)
    options = video.VideoOptions(width=160, height=120, fps=10.0, camera="side")
    reference = [f for _, _, f in video.iter_frames(model, times, qpos, replace_options(options, floor_window=False))]
    with monkeypatch.context() as patch:
        patch.setitem(sys.modules, "OpenGL", None)  # `from OpenGL import GL` raises ImportError
        assert all(np.array_equal(a, b) for a, b in zip(
            [f for _, _, f in video.iter_frames(model, times, qpos, options)], reference, strict=True))
    calls = []

    def broken(self, window):
        calls.append(window)
        raise RuntimeError("GL error")

    monkeypatch.setattr(floor_window.FloorWindow, "_compile", broken)
    frames = [f for _, _, f in video.iter_frames(model, times, qpos, options)]
    assert len(calls) == 1  # tried once, then MuJoCo's list
    assert all(np.array_equal(a, b) for a, b in zip(frames, reference, strict=True))


def replace_options(options: video.VideoOptions, **changes) -> video.VideoOptions:
    import dataclasses

    return dataclasses.replace(options, **changes)
