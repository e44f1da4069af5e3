"""The paper's controllers on the MuJoCo model: checks of issue 4 on short runs (the README's numbers come from
the full 60 s runs, `python -m snake run NAME --backend both`)."""

import json
import subprocess
import sys

import numpy as np
import pytest

from snake.run.runner import make_backend, model_params_for, scenario_for_geometry
from snake.run.simulate import simulate
from snake.scenarios import get_scenario

# Shape kept while rolling (issue 4): every relative angle within 2 degrees of the initial one.
SHAPE_TOL = np.radians(2.0)
# Link axes in the ground plane (issue 4): tilt of every unit < 2 degrees.
TILT_TOL = np.radians(2.0)
# Rolling without slip: per unit, RMS(lateral velocity - R gammadot) / RMS(R gammadot) after the start
# transient. Measured over fig8's 60 s (`python -m snake run fig8 --backend both`, comparison.json):
# 1.0-2.8 % for units 2-6 and 11.9 % for unit 1, which carries the head's casters and turns the near-singular
# arc; the bounds add ~30 % for the shorter window.
SLIP_RATIO_TOL = {"unit1": 0.15, "others": 0.04}
# Following omega_d: the notes measured 7-22 % head error for open-loop rigid translation of this
# near-singular arc; closed loop must do better: the final head error < 5 % of the target's path.
FOLLOW_TOL = 0.05


@pytest.fixture(scope="module")
def fig8_mujoco():
    scenario = get_scenario("fig8").replace(duration=20.0)
    return scenario, simulate(scenario, make_backend("mujoco", scenario), progress=False)


@pytest.fixture(scope="module")
def fig9_both():
    """fig9 at the clear geometry: its ideal joint 4 reaches 53 deg, past the 39.6 deg at which the paper
    geometry's rings touch, so only the clear rings (touch at 91 deg) let the MuJoCo snake follow the ideal;
    at the paper geometry the shape is held at the ring limit and the head ends 13 mm off (docs/model.md)."""
    scenario = scenario_for_geometry(get_scenario("fig9").replace(duration=20.0), "clear")
    model = model_params_for(scenario, geometry="clear")
    return scenario, {
        name: simulate(scenario, make_backend(name, scenario, model), progress=False)
        for name in ("kinematic", "mujoco")
    }


def test_fig8_keeps_shape_and_follows_target(fig8_mujoco):
    scenario, log = fig8_mujoco
    assert np.abs(log["phi"] - np.asarray(scenario.phi0)).max() < SHAPE_TOL
    err = np.linalg.norm(log["omega"][-1, :2] - log["omega_d"][-1, :2])
    assert err < FOLLOW_TOL * 0.1 * scenario.duration
    assert np.abs(log["tilt"]).max() < TILT_TOL


def test_rolling_drives_units_sideways_at_R_gammadot(fig8_mujoco):
    _, log = fig8_mujoco
    late = log["t"] >= 5.0
    slip, roll = log["slip"][late], log["roll_velocity"][late]
    ratio = np.sqrt(np.mean(slip**2, axis=0)) / np.sqrt(np.mean(roll**2, axis=0))
    assert ratio[0] < SLIP_RATIO_TOL["unit1"], ratio
    assert np.all(ratio[1:] < SLIP_RATIO_TOL["others"]), ratio
    # the sign of eq. (5): lateral velocity and R gammadot agree in sign wherever the roll is fast
    fast = np.abs(roll) > 0.05
    assert np.all(np.sign(log["lateral_velocity"][late][fast]) == np.sign(roll[fast]))


def test_fig9_mujoco_avoids_singular_shape_tracks_and_stays_near_ideal(fig9_both):
    scenario, logs = fig9_both
    kin, mj = logs["kinematic"], logs["mujoco"]
    assert mj["det_ATA"].min() > 1e-3  # the paper's singularity level (section 5)
    assert np.linalg.norm(mj["omega"][-1, :2] - mj["omega_d"][-1, :2]) < 0.005
    # Head-path deviation from the ideal: the 0.5 s start ramp delays the head by at most
    # (ramp/2) * |v(0)| ~ 0.25 s * 0.1 m/s = 2.5 cm, after which both converge to omega_d; bound 3 cm.
    deviation = np.linalg.norm(mj["omega"][:, :2] - kin["omega"][:, :2], axis=1)
    assert deviation.max() < 0.03
    assert deviation[-1] < 0.005
    assert np.abs(mj["tilt"]).max() < TILT_TOL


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
        "2",
        "--out",
        str(out),
        "--quiet",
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
    assert metrics["samples"] == 201
    again = subprocess.run(cmd, capture_output=True, text=True)  # would overwrite: refused without --force
    assert again.returncode == 2 and "--force" in again.stderr


def test_commands_beyond_the_motor_limit_are_scaled_and_units_stay_upright():
    """fig10 starts with roll commands of ~13 rad/s against the motors' 5 rad/s: the backend scales the whole
    command down (logged as command_scale < 1) instead of letting the desired state run ahead of the joints,
    which tipped units by 6 deg before; here the start stays within the 2 deg tilt bound."""
    scenario = get_scenario("fig10").replace(duration=1.5)
    log = simulate(scenario, make_backend("mujoco", scenario), progress=False)
    assert log["command_scale"].min() < 0.9
    assert np.all((log["command_scale"] > 0) & (log["command_scale"] <= 1))
    assert np.abs(log["tilt"]).max() < TILT_TOL
