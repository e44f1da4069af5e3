"""Live viewer (`python -m snake view`): the real MuJoCo viewer under a virtual X server (Xvfb) for one second of
simulated time and with real key presses (xdotool), and the loop itself with the viewer handle replaced: pacing
to real time, space pauses, backspace restarts from the same initial state, and the overlay draws the ideal
ghost and the desired path."""

import contextlib
import os
import shutil
import subprocess
import sys
from pathlib import Path

import mujoco
import numpy as np
import pytest

from snake.core.kinematics import joint_positions
from snake.render.viewer import KEY_BACKSPACE, KEY_SPACE, PAUSED_POLL, ViewerKeys, ViewerOptions, view_live
from snake.run.live import LiveRun
from snake.run.runner import model_params_for
from snake.scenarios.files import load_scenario_file

ROOT = Path(__file__).resolve().parents[1]


class FakeHandle:
    """What view_live uses of mujoco.viewer.Handle; ``script`` maps a frame number to keys pressed after it."""

    def __init__(self, model, keys, script, on_sync):
        self.user_scn = mujoco.MjvScene(model, maxgeom=2000)
        self.keys, self.script, self.on_sync = keys, script, on_sync
        self.frames = 0
        self.open = True

    def is_running(self):
        return self.open

    def lock(self):
        return contextlib.nullcontext()

    def sync(self):
        self.on_sync(self)
        for key in self.script.get(self.frames, ()):
            self.keys(key)
        self.frames += 1

    def close(self):
        self.open = False


class FakeClock:
    """Wall time that only moves when the loop sleeps, so pacing is checked exactly."""

    def __init__(self):
        self.now = 0.0

    def __call__(self):
        return self.now

    def sleep(self, seconds):
        assert seconds >= 0
        self.now += seconds


@pytest.fixture(scope="module")
def live():
    scenario = load_scenario_file("sideways.toml").scenario
    return LiveRun(scenario, model_params_for(scenario))


def test_loop_paces_pauses_restarts_and_draws(live):
    keys, clock = ViewerKeys(), FakeClock()
    # frame 10: pause; frame 20: resume; frame 40: restart
    script = {10: (KEY_SPACE,), 20: (KEY_SPACE,), 40: (KEY_BACKSPACE,)}
    seen = []

    def on_sync(handle):
        seen.append((handle.frames, live.steps, keys.paused, handle.user_scn.ngeom))

    holder = {}

    def launch(model, data, *, key_callback, show_left_ui, show_right_ui):
        assert model is live.mujoco.model and data is live.mujoco.data and key_callback is keys
        holder["h"] = FakeHandle(model, keys, script, on_sync)
        return holder["h"]

    live.restart()
    initial_qpos = live.mujoco.data.qpos.copy()
    options = ViewerOptions(speed=2.0, path_points=50, stop_after=0.5)
    report = view_live(live, options, launch=launch, clock=clock, sleep=clock.sleep, keys=keys)
    steps = {frame: s for frame, s, _, _ in seen}
    # one control step per running frame; none while paused (frames 11..20 show the same step count)
    assert steps[10] == 11 and all(steps[f] == 11 for f in range(11, 21)) and steps[21] == 12
    # backspace after frame 40: the next frame starts again from t = 0
    assert steps[40] == 31 and steps[41] == 1
    assert report.restarts == 1 and holder["h"].open is False and report.paused_frames == 10
    assert report.sim_time == pytest.approx(0.5) and report.steps == 50
    # overlay: the path (path_points - 1 lines) and the ghost (head link + n units = n + 1 capsules)
    n = live.scenario.geometry.n_units
    assert {g for *_, g in seen} == {options.path_points - 1 + n + 1}
    scn = holder["h"].user_scn
    ghost = live.ideal_state()
    chain = np.vstack([ghost.omega[:2], joint_positions(ghost.omega, ghost.phi, live.scenario.geometry.half_length)])
    first_capsule = scn.geoms[options.path_points - 1]
    np.testing.assert_allclose(first_capsule.pos[:2], 0.5 * (chain[0] + chain[1]), atol=1e-6)
    assert first_capsule.pos[2] == pytest.approx(live.scenario.geometry.roll_radius)
    # paced: wall time = simulated time run / speed, plus PAUSED_POLL per paused frame (frames 11..20); the
    # loop stops right after its last step, before that step's sleep
    dt = live.scenario.control_dt
    expected = (31 * dt + 49 * dt) / options.speed + 10 * PAUSED_POLL
    assert report.wall_time == pytest.approx(expected, abs=1e-9)
    # the restart is the same deterministic initial state
    live.restart()
    np.testing.assert_array_equal(live.mujoco.data.qpos, initial_qpos)


def test_bad_options_are_refused():
    with pytest.raises(ValueError, match="speed"):
        ViewerOptions(speed=0.0)
    with pytest.raises(ValueError, match="stop_after"):
        ViewerOptions(stop_after=-1.0)


def test_view_without_a_display_says_how_to_run_it(capsys, monkeypatch):
    from snake.cli import main

    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    assert main(["view", "fig8", "--seconds", "1"]) == 4
    assert "xvfb-run" in capsys.readouterr().err


@pytest.mark.render
def test_real_viewer_under_xvfb_runs_one_simulated_second():
    xvfb = shutil.which("xvfb-run")
    if xvfb is None:
        if os.environ.get("OMNISNAKE_REQUIRE_GL") == "1":
            pytest.fail("OMNISNAKE_REQUIRE_GL=1 but xvfb-run is missing (apt-get install xvfb)")
        pytest.skip("xvfb-run not installed (apt-get install xvfb); OMNISNAKE_REQUIRE_GL=1 makes this a failure")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("DISPLAY", None)
    result = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1024x768x24", sys.executable, "-m", "snake", "view", "fig8", "--seconds", "1"],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=120,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    assert "fig8 view: 100 control steps, 1.00 s simulated" in result.stdout


# Real key presses sent to the viewer window by xdotool: 1.5 s after the window appears, space, 1 s, space,
# backspace. The window appears before the loop's first step, which loads the law's compiled kernels from the JIT
# cache (CI once saw all three keys land before it: 0 paused frames, 300 frames in all); the run is 3 s of simulated
# time at real-time speed, so keys sent ~1.5-2.5 s after the window arrive while it runs.
KEY_SCRIPT = """
{python} -m snake view fig8 --seconds 3 &
pid=$!
w=$(xdotool search --sync --name MuJoCo | head -1)
xdotool windowfocus --sync "$w"
sleep 1.5
xdotool key --window "$w" space; sleep 1; xdotool key --window "$w" space; xdotool key --window "$w" BackSpace
wait $pid
"""


@pytest.mark.render
def test_real_keys_pause_and_restart_the_viewer_under_xvfb():
    xvfb, xdotool = shutil.which("xvfb-run"), shutil.which("xdotool")
    if xvfb is None or xdotool is None:
        if os.environ.get("OMNISNAKE_REQUIRE_GL") == "1":
            pytest.fail("OMNISNAKE_REQUIRE_GL=1 but xvfb-run or xdotool is missing (apt-get install xvfb xdotool)")
        pytest.skip("xvfb-run or xdotool not installed; OMNISNAKE_REQUIRE_GL=1 makes this a failure")
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("DISPLAY", None)
    result = subprocess.run(
        [xvfb, "-a", "-s", "-screen 0 1024x768x24", "bash", "-c", KEY_SCRIPT.format(python=sys.executable)],
        cwd=ROOT, env=env, capture_output=True, text=True, timeout=180,
    )
    assert result.returncode == 0, result.stderr[-2000:]
    line = next(x for x in result.stdout.splitlines() if x.startswith("fig8 view:"))
    assert "300 control steps" in line and "1 restarts" in line, line  # backspace restarted; 3 s after it
    paused = int(line.split(" paused)")[0].split("(")[-1])
    assert paused >= 5, line  # the 1 s pause: frames without a step (each <= 0.2 s even on a loaded machine)
