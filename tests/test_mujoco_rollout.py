"""The compiled MuJoCo loop (snake.run.mujoco_rollout) against the Python loop it replaces (snake.run.simulate's
step_loop): the same log bit for bit, field by field, in the same order and dtypes, the same backend state at the
end, the same law state and switch times, and the same failure with the same partial log."""

from __future__ import annotations

import math

import numpy as np
import pytest

from snake.backends.base import PlanarState
from snake.backends.mujoco_backend import MujocoSettings
from snake.run.mujoco_rollout import can_roll_out, mujoco_rollout
from snake.run.pipeline import ShapedController
from snake.run.runner import make_backend, model_params_for
from snake.run.simulate import pipeline_for, step_loop
from snake.scenarios import get_scenario


LOOPS = {"python": step_loop, "compiled": mujoco_rollout}


def _start(scenario, model=None, settings=None):
    """(backend, controller) of ``scenario`` on MuJoCo after their resets, as snake.run.simulate sets them up."""
    backend = make_backend("mujoco", scenario, model, settings)
    omega, phi, gamma = scenario.initial_state()
    backend.reset(PlanarState(omega, phi, gamma))
    controller = ShapedController(scenario.make_controller(), pipeline_for(scenario))
    controller.reset(0.0, omega, phi, gamma)
    return backend, controller


def _run(loop: str, scenario, model=None, settings=None, break_law=None):
    """(log, failure, backend, law) of ``scenario`` on MuJoCo through ``loop`` (a key of LOOPS)."""
    backend, controller = _start(scenario, model, settings)
    if break_law is not None:
        break_law(controller.law)
    if loop == "compiled":
        assert can_roll_out(backend, controller)
    log, failure = LOOPS[loop](scenario, backend, controller, scenario.n_steps + 1)
    return log, failure, backend, controller.law


def _assert_same(python, compiled) -> None:
    (log_p, fail_p, backend_p, law_p), (log_c, fail_c, backend_c, law_c) = python, compiled
    assert list(log_c) == list(log_p)  # the same fields in the same order
    for key, value in log_p.items():
        assert value.dtype == log_c[key].dtype and value.shape == log_c[key].shape, key
        assert np.array_equal(value, log_c[key], equal_nan=True), key
    assert type(fail_c) is type(fail_p) and str(fail_c) == str(fail_p)
    assert law_c.state == law_p.state and list(law_c.switch_times) == list(law_p.switch_times)
    # the backend carries on from the same state: its readout, unwrapped angles and servo
    for field in ("omega", "phi", "gamma", "psi", "tilt", "unit_xy", "unit_velocity", "head_velocity", "psi_rate",
                  "roll_rate", "link_axes"):
        assert np.array_equal(getattr(backend_c.readout, field), getattr(backend_p.readout, field)), field
    assert backend_c.heading == backend_p.heading and np.array_equal(backend_c.rolls, backend_p.rolls)
    assert np.array_equal(backend_c.servo.phi_desired, backend_p.servo.phi_desired)
    assert np.array_equal(backend_c.servo.rho_desired, backend_p.servo.rho_desired)
    assert np.array_equal(backend_c.data.qpos, backend_p.data.qpos)


@pytest.mark.parametrize("name, seconds", [("fig9", 1.0), ("fig12", 1.0)])
def test_compiled_loop_is_bit_identical_to_the_python_loop(name, seconds):
    """fig9's composite law and fig12's grouped alternation (a law with a discrete state: its first switch on
    MuJoCo comes at 0.57 s) on the paper geometry's robot with the default pipeline."""
    scenario = get_scenario(name).replace(duration=seconds)
    python, compiled = _run("python", scenario), _run("compiled", scenario)
    assert python[1] is None and python[0]["t"].size == scenario.n_steps + 1
    if name == "fig12":
        assert len(python[3].switch_times) >= 1
    _assert_same(python, compiled)


def test_a_slope_reads_in_the_ground_frame_in_both_loops():
    """On a slope the readout transforms every quantity into the inclined ground frame (flat False)."""
    scenario = get_scenario("fig9").replace(duration=0.5)
    model = model_params_for(scenario, terrain="slope:5")
    python, compiled = _run("python", scenario, model), _run("compiled", scenario, model)
    _assert_same(python, compiled)


def test_a_divergence_stops_both_loops_at_the_same_step_with_the_same_message():
    """fig9 with a 0.5 rad/s runaway threshold, which its roll joints pass once the start ramp is under way:
    SimulationDiverged after the same row."""
    scenario = get_scenario("fig9").replace(duration=2.0)
    settings = MujocoSettings(max_joint_speed=0.5)
    python = _run("python", scenario, settings=settings)
    compiled = _run("compiled", scenario, settings=settings)
    assert "runaway joint" in str(python[1]) and 0 < python[0]["t"].size < scenario.n_steps + 1
    _assert_same(python, compiled)


def test_a_non_finite_command_stops_both_loops_before_its_row():
    """A NaN gain makes u non-finite at the first sample: FloatingPointError, no row written."""
    scenario = get_scenario("fig9").replace(duration=0.2)

    def nan_gain(law):
        law.gain = np.full(3, math.nan)

    python = _run("python", scenario, break_law=nan_gain)
    compiled = _run("compiled", scenario, break_law=nan_gain)
    assert isinstance(python[1], FloatingPointError) and python[0].get("t", np.zeros(0)).size == 0
    assert set(compiled[0]) >= set(python[0])
    for key, value in python[0].items():
        assert np.array_equal(value, compiled[0][key]), key
    assert str(compiled[1]) == str(python[1])


def test_the_wheeled_robot_runs_the_compiled_loop_too():
    """The passive-wheel robot (one yaw motor per unit) under fig7's law: the same log as the Python loop."""
    scenario = get_scenario("fig7").replace(duration=0.5)
    model = model_params_for(scenario, robot="wheeled")
    python, compiled = _run("python", scenario, model), _run("compiled", scenario, model)
    _assert_same(python, compiled)


def test_an_interrupt_in_the_physics_leaves_the_backend_as_the_python_loop_does(monkeypatch):
    """A KeyboardInterrupt out of mj_step at the 10th control step propagates from both loops, and both leave the
    backend at the last state read and the servo one step on (test of the compiled loop's hand-back)."""
    import mujoco

    scenario = get_scenario("fig9").replace(duration=0.5)
    real_step = mujoco.mj_step
    results = []
    for loop in ("python", "compiled"):
        calls = {"control": 0}

        def interrupted(m, d, nstep=1):
            if nstep > 1:  # a control step's physics (the settling steps one at a time)
                calls["control"] += 1
                if calls["control"] == 10:
                    raise KeyboardInterrupt
            real_step(m, d, nstep)

        monkeypatch.setattr(mujoco, "mj_step", interrupted)
        backend, controller = _start(scenario)
        with pytest.raises(KeyboardInterrupt):
            LOOPS[loop](scenario, backend, controller, scenario.n_steps + 1)
        monkeypatch.setattr(mujoco, "mj_step", real_step)
        results.append(backend)
    python, compiled = results
    assert np.array_equal(compiled.readout.phi, python.readout.phi)
    assert np.array_equal(compiled.readout.omega, python.readout.omega)
    assert np.array_equal(compiled.servo.phi_desired, python.servo.phi_desired)
    assert np.array_equal(compiled.data.qpos, python.data.qpos)
