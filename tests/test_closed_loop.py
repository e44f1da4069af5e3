"""The paper's controllers on the MuJoCo model: checks on short runs (the README's numbers come from
the full 60 s runs, `python -m snake run NAME --backend both`)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from snake.run.runner import make_backend
from snake.run.simulate import simulate
from snake.scenarios import get_scenario

# Shape kept while rolling: every relative angle within 2 degrees of the initial one.
SHAPE_TOL = np.radians(2.0)
# Link axes in the ground plane: tilt of every unit < 2 degrees.
TILT_TOL = np.radians(2.0)
# Rolling without slip (eq. (5)) once the start transient is over (t >= SLIP_FROM_S = 10 / K: the tracking
# error is down to e^-10 of its start and the rigid snake translates steadily): per unit, the RMS of
# lateral velocity - R gammadot below SLIP_SPEED_TOL. A loaded ring in steady rolling creeps by at most 0.5 % of
# its speed (SNAKE_SLIP_TOL, tests/test_model_physics.py, from the soft-contact sink and creep); the closed loop
# adds the ring's ripple and the shape's small corrections, so we allow four times that, 2 % of the target
# speed 0.1 m/s. A roll radius wrong by 5 % would slip by 5 mm/s, a reversed eq. (5) by 200 mm/s.
SLIP_FROM_S = 10.0
SLIP_SPEED_TOL = 4 * 0.005 * 0.1  # m/s
# Following omega_d: after 20 s = 20 / K the start error is gone (e^-20) and what is left is the steady lag of
# the closed loop under the contact's disturbance d, |e| <= d / K; with d up to a fifth of the target speed (as in
# tests/test_mujoco_tracking.py) that is 2 cm.
FOLLOW_TOL = 0.2 * 0.1 / 1.0  # m (K = 1/s)


@pytest.fixture(scope="module")
def fig8_mujoco():
    scenario = get_scenario("fig8").replace(duration=20.0)
    return scenario, simulate(scenario, make_backend("mujoco", scenario), progress=False)


def test_fig8_keeps_shape_and_follows_target(fig8_mujoco):
    scenario, log = fig8_mujoco
    assert np.abs(log["phi"] - np.asarray(scenario.phi0)).max() < SHAPE_TOL
    err = np.linalg.norm(log["omega"][-1, :2] - log["omega_d"][-1, :2])
    assert scenario.gain == (1.0, 1.0, 1.0)
    assert err < FOLLOW_TOL
    assert np.abs(log["tilt"]).max() < TILT_TOL


def test_rolling_drives_units_sideways_at_R_gammadot(fig8_mujoco):
    _, log = fig8_mujoco
    late = log["t"] >= SLIP_FROM_S
    slip, roll = log["slip"][late], log["roll_velocity"][late]
    slip_rms = np.sqrt(np.mean(slip**2, axis=0))
    assert np.all(slip_rms < SLIP_SPEED_TOL), slip_rms
    # the sign of eq. (5): lateral velocity and R gammadot agree in sign wherever the roll is fast
    fast = np.abs(roll) > 0.05
    assert fast.any()
    assert np.all(np.sign(log["lateral_velocity"][late][fast]) == np.sign(roll[fast]))


def test_two_mujoco_runs_are_bit_identical():
    scenario = get_scenario("fig12").replace(duration=1.0)
    a = simulate(scenario, make_backend("mujoco", scenario), progress=False)
    b = simulate(scenario, make_backend("mujoco", scenario), progress=False)
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key


def test_mujoco_log_fields_and_shapes():
    scenario = get_scenario("fig9").replace(duration=0.2)
    log = simulate(scenario, make_backend("mujoco", scenario), progress=False)
    T, n = scenario.n_steps + 1, scenario.geometry.n_units
    for key in ("lateral_velocity", "axial_velocity", "roll_velocity", "slip", "tilt", "axial_force"):
        assert log[key].shape == (T, n), key
    assert log["unit_xy"].shape == (T, n, 2)
    assert log["actuator_force"].shape == (T, 3 * n)
    assert log["u"].shape == (T, 2 * n) and log["residual"].shape == (T,)
    np.testing.assert_allclose(log["slip"], log["lateral_velocity"] - log["roll_velocity"])
    from snake.backends.mujoco_backend import MUJOCO_LOG_FIELDS
    from snake.run.simulate import LOG_FIELDS

    assert set(LOG_FIELDS) | set(MUJOCO_LOG_FIELDS) == set(log) - {"switch_times"}  # every field documented


def test_cli_both_backends_smoke(tmp_path):
    """The run's logs, figures and comparison from a new interpreter, and the refusal to overwrite them. No videos:
    the same command with videos, and their frames, is tests/test_scenario_video.py's run_dir (the default
    640 x 480 size: tests/test_video.py)."""
    out = tmp_path / "fig9"
    cmd = [
        sys.executable,
        "-m",
        "snake",
        "run",
        "fig9",
        "--backend",
        "both",
        "--duration",
        "1",
        "--out",
        str(out),
        "--quiet",
        "--no-video",
    ]
    subprocess.run(cmd, check=True, capture_output=True, text=True)
    for name in (
        "config.json",
        "kinematic.npz",
        "mujoco.npz",
        "kinematic.png",
        "mujoco.png",
        "comparison.json",
        "comparison.png",
    ):
        assert (out / name).stat().st_size > 0, name
    metrics = json.loads((out / "comparison.json").read_text())
    assert metrics["samples"] == 101  # 1 s / 0.01 s + 1
    again = subprocess.run(cmd, capture_output=True, text=True)  # would overwrite: refused without --force
    assert again.returncode == 2 and "--force" in again.stderr


def test_commands_beyond_the_motor_limit_are_scaled_and_units_stay_upright():
    """fig10 starts with roll commands of ~13 rad/s against the motors' 5 rad/s: the law (task_scale) or the
    pipeline (command_scale) scales the whole command down instead of letting the desired state run ahead of the joints,
    which tipped units by 6 deg before; here the start stays within the 2 deg tilt bound."""
    scenario = get_scenario("fig10").replace(duration=1.5)
    log = simulate(scenario, make_backend("mujoco", scenario), progress=False)
    # scaled by the law's limit-aware resolution (its rate limit, task_scale) or by the pipeline's motor stage
    scale = log["command_scale"] * log["task_scale"]
    assert scale.min() < 0.9
    assert np.all((scale > 0) & (scale <= 1))
    assert np.abs(log["tilt"]).max() < TILT_TOL
