"""Videos of real runs: `python -m snake run ... --backend both` writes MP4s that read back with the asked
frame count and size, show the snake, and differ where the ghost is drawn."""

import ctypes.util
import math
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

from snake.render.video import VideoOptions

pytestmark = pytest.mark.render

DURATION, FPS, WIDTH, HEIGHT = 1.5, 20, 320, 240
# A rendered frame of floor, sky and snake has pixel std ~40-60 (0-255 scale); a blank or black frame ~0.
MIN_PIXEL_STD = 10.0


@pytest.fixture(scope="module")
def run_dir(tmp_path_factory, gl):
    out = tmp_path_factory.mktemp("fig9video")
    subprocess.run(
        [
            sys.executable,
            "-m",
            "snake",
            "run",
            "fig9",
            "--backend",
            "both",
            "--duration",
            str(DURATION),
            "--fps",
            str(FPS),
            "--width",
            str(WIDTH),
            "--height",
            str(HEIGHT),
            "--out",
            str(out),
            "--quiet",
        ],
        check=True,
        capture_output=True,
        text=True,
    )
    return out


@pytest.mark.parametrize("backend", ["kinematic", "mujoco"])
def test_video_frame_count_size_and_content(run_dir, backend):
    frames = iio.imread(run_dir / f"{backend}.mp4", index=None)
    assert frames.shape == (math.ceil(DURATION * FPS), HEIGHT, WIDTH, 3)
    assert np.all(frames.reshape(frames.shape[0], -1).std(axis=1) > MIN_PIXEL_STD)


def test_ghost_is_drawn_in_the_mujoco_video(run_dir):
    """At t = 0 both snakes stand at the same pose; the MuJoCo video adds the translucent ghost and a different
    caption, so its frame differs from the kinematic one, most where the snake is (the image centre)."""
    kin = iio.imread(run_dir / "kinematic.mp4", index=0).astype(float)
    mj = iio.imread(run_dir / "mujoco.mp4", index=0).astype(float)
    diff = np.abs(kin - mj).mean(axis=2)
    centre = diff[HEIGHT // 4 : 3 * HEIGHT // 4, WIDTH // 4 : 3 * WIDTH // 4].mean()
    corner = diff[HEIGHT - 40 :, :40].mean()  # floor only, far from snake and caption
    assert centre > 1.0 and centre > 5 * corner


def test_no_video_flag_writes_no_mp4(tmp_path):
    out = tmp_path / "novideo"
    subprocess.run(
        [sys.executable, "-m", "snake", "run", "fig8", "--duration", "0.2", "--no-video", "--out", str(out)]
        + ["--quiet"],
        check=True,
        capture_output=True,
    )
    assert not list(out.glob("*.mp4"))


# Environments in which no OpenGL context can be made, each a different way for a GL backend to break.
BROKEN_GL = {
    # libEGL loads (so mujoco imports) but finds no vendor library: no display, no context
    "egl-no-vendor": {"MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json"},
    # GLFW needs a display; there is none
    "glfw-no-display": {"MUJOCO_GL": "glfw"},
    # rendering switched off in mujoco
    "disabled": {"MUJOCO_GL": "disable"},
    # a value mujoco refuses at import
    "invalid": {"MUJOCO_GL": "no-such-backend"},
    # OSMesa: PyOpenGL 4 prints a destructor traceback from a half-made context where the library is missing
    "osmesa": {"MUJOCO_GL": "osmesa"},
}


@pytest.mark.parametrize("case", sorted(BROKEN_GL))
def test_no_gl_context_is_one_line_and_exit_4(tmp_path, case):
    """Whatever MUJOCO_GL says and whichever PyOpenGL is installed, a video run without a GL context stops with
    exit status 4 and exactly one line on stderr (with the fix), before anything is written."""
    if case == "osmesa" and ctypes.util.find_library("OSMesa"):
        pytest.skip("OSMesa is installed here, so MUJOCO_GL=osmesa works")
    env = {"PATH": "/usr/bin:/bin", **BROKEN_GL[case]}
    out = tmp_path / "nogl"
    bad = subprocess.run(
        [sys.executable, "-m", "snake", "run", "fig8", "--duration", "0.2", "--out", str(out), "--quiet"],
        capture_output=True,
        text=True,
        env=env,
    )
    lines = [line for line in bad.stderr.splitlines() if line.strip()]
    assert bad.returncode == 4, bad.stderr
    assert len(lines) == 1 and lines[0].startswith("error: ") and "MUJOCO_GL" in lines[0], bad.stderr
    assert not out.exists()  # checked before anything is written


def test_videos_rendered_at_once_equal_videos_rendered_one_after_the_other(run_dir, tmp_path):
    """The run's two videos, each drawn in its own process, decode to the same frames as the same videos drawn
    in this process one after the other: which process renders a video does not change a pixel. The output folder
    need not exist (it is made, as the benchmark's render section relies on)."""
    from snake.render.scenario_video import render_run_videos
    from snake.run.runner import load_config

    scenario, params, _, config = load_config(run_dir)
    logs = {name: dict(np.load(run_dir / f"{name}.npz")) for name in ("kinematic", "mujoco")}
    options = VideoOptions(
        **{k: tuple(v) if isinstance(v, list) else v for k, v in config["video"].items()})
    out = tmp_path / "new" / "videos"
    serial = render_run_videos(out, ["kinematic", "mujoco"], logs, scenario_name=scenario.name,
                               params=params, options=options, progress=False, workers=1)
    for name, stats in serial.items():
        parallel = iio.imread(run_dir / f"{name}.mp4", index=None)
        assert stats.frames == parallel.shape[0] == math.ceil(DURATION * FPS)
        assert np.array_equal(iio.imread(stats.path, index=None), parallel), name
        # the segments do not depend on the processes, so neither do the files' bytes
        assert stats.path.read_bytes() == (run_dir / f"{name}.mp4").read_bytes(), name
    assert sorted(p.name for p in out.iterdir()) == ["kinematic.mp4", "mujoco.mp4"]  # no segment left


def test_a_video_cut_into_segments_is_the_same_file_whatever_draws_the_segments(run_dir, tmp_path, monkeypatch):
    """Segments of 7 frames (30 frames: 5 segments, the last one short), drawn by 2 processes and by this one:
    the same bytes; decoded, the frames of the whole-video render within H.264 noise (the segments are encoded
    apart, so their bits differ from one encode's)."""
    from snake.render import scenario_video
    from snake.run.runner import load_config

    scenario, params, _, config = load_config(run_dir)
    logs = {name: dict(np.load(run_dir / f"{name}.npz")) for name in ("kinematic", "mujoco")}
    options = VideoOptions(**{k: tuple(v) if isinstance(v, list) else v for k, v in config["video"].items()})
    monkeypatch.setattr(scenario_video, "SEGMENT_FRAMES", 7)
    files = {}
    for workers in (1, 2):
        out = tmp_path / f"w{workers}"
        out.mkdir()
        stats = scenario_video.render_run_videos(out, ["mujoco"], logs, scenario_name=scenario.name, params=params,
                                                 options=options, progress=False, workers=workers)
        assert stats["mujoco"].frames == math.ceil(DURATION * FPS)
        files[workers] = stats["mujoco"].path.read_bytes()
        assert sorted(p.name for p in out.iterdir()) == ["mujoco.mp4"]
    assert files[1] == files[2]
    cut = iio.imread(tmp_path / "w2" / "mujoco.mp4", index=None).astype(float)
    whole = iio.imread(run_dir / "mujoco.mp4", index=None).astype(float)
    assert cut.shape == whole.shape
    assert np.abs(cut - whole).mean() < MAX_CODEC_NOISE  # the same pictures, coded apart


# Mean |difference| (8-bit levels) between two H.264 codings (crf 23) of the same frames: ~1; a frame of another
# instant or a missing ghost differs by far more (tests/test_video.py measures objects at > 25 levels per patch).
MAX_CODEC_NOISE = 3.0
