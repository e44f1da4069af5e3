"""Videos of real runs: `python -m snake run ... --backend both` writes MP4s that read back with the asked
frame count and size, show the snake, and differ where the ghost is drawn."""

import ctypes.util
import math
import subprocess
import sys

import imageio.v3 as iio
import numpy as np
import pytest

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


def test_no_video_flag_and_missing_gl_message(tmp_path):
    out = tmp_path / "novideo"
    subprocess.run(
        [
            sys.executable,
            "-m",
            "snake",
            "run",
            "fig8",
            "--duration",
            "0.2",
            "--no-video",
            "--out",
            str(out),
            "--quiet",
        ],
        check=True,
        capture_output=True,
    )
    assert not list(out.glob("*.mp4"))
    # EGL with no vendor library: libEGL loads (so mujoco imports) but no display/context can be made
    env = {"MUJOCO_GL": "egl", "__EGL_VENDOR_LIBRARY_FILENAMES": "/nonexistent.json", "PATH": "/usr/bin:/bin"}
    bad = subprocess.run(
        [
            sys.executable,
            "-m",
            "snake",
            "run",
            "fig8",
            "--duration",
            "0.2",
            "--out",
            str(tmp_path / "nogl"),
            "--quiet",
        ],
        capture_output=True,
        text=True,
        env=env,
    )
    assert bad.returncode != 0
    lines = [line for line in bad.stderr.strip().splitlines() if line]
    assert len(lines) == 1 and "--no-video" in lines[0], bad.stderr
    assert not (tmp_path / "nogl").exists()  # checked before anything is written
    if ctypes.util.find_library("OSMesa"):
        return  # the broken-backend case below needs a machine without OSMesa
    broken = subprocess.run(
        [sys.executable, "-m", "snake", "run", "fig8", "--out", str(tmp_path / "x")],
        capture_output=True,
        text=True,
        env={"MUJOCO_GL": "osmesa", "PATH": "/usr/bin:/bin"},
    )
    assert broken.returncode == 4 and len(broken.stderr.strip().splitlines()) == 1, broken.stderr
