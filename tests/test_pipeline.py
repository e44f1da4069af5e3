"""The command pipeline between a law's u and either backend (snake.run.pipeline): each step against its
defining formula, and the same shaping in both backends' logs."""

from __future__ import annotations

import dataclasses
import math

import numpy as np
import pytest

from snake.model.bend_range import ring_touch_angle
from snake.model.coupling import actuator_targets_from_joint_rates, coupling_matrix
from snake.model.params import ModelParams
from snake.model.pose import joint_angles_for_planar_state
from snake.run.pipeline import CommandPipeline, PipelineSettings, motor_rate_bound
from snake.run.runner import make_backend, model_params_for
from snake.run.simulate import simulate
from snake.scenarios import get_scenario

PARAMS = ModelParams(n_units=6)
H = 0.01  # s, the paper scenarios' control step
EXACT = 1e-12
"""Relative rounding bound for a few float operations on O(1) numbers."""


def _random_state(rng: np.random.Generator, n: int = 6) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    phi = rng.uniform(-1.0, 1.0, n)
    gamma = rng.uniform(-3.0, 3.0, n)
    u = rng.normal(0.0, 1.0, 2 * n)
    return phi, gamma, u


def test_ramp_is_the_cosine_ramp_and_1_after() -> None:
    pipeline = CommandPipeline(PipelineSettings(start_ramp=0.5), PARAMS, H)
    for t in (0.0, 0.1, 0.25, 0.4999):
        assert pipeline.ramp(t) == pytest.approx(0.5 * (1 - math.cos(math.pi * t / 0.5)), rel=EXACT, abs=EXACT)
    assert pipeline.ramp(0.25) == pytest.approx(0.5, rel=EXACT)
    assert pipeline.ramp(0.5) == 1.0 and pipeline.ramp(7.0) == 1.0
    assert CommandPipeline(PipelineSettings(start_ramp=0.0), PARAMS, H).ramp(0.0) == 1.0


def test_bare_pipeline_passes_u_unchanged() -> None:
    rng = np.random.default_rng(1)
    pipeline = CommandPipeline(PipelineSettings.bare(), PARAMS, H)
    for _ in range(20):
        phi, gamma, u = _random_state(rng)
        shaped = pipeline.shape(0.0, phi, gamma, 100.0 * u)
        assert np.array_equal(shaped.u_applied, 100.0 * u)
        assert shaped.ramp == 1.0 and shaped.scale == 1.0 and not shaped.at_limit.any()


def test_joint_range_stops_at_the_boundary_and_never_pushes() -> None:
    """A joint rate that would cross the range within one control step reaches the boundary exactly; a joint
    already outside keeps its rate if it moves inward and gets 0 if it moves further out."""
    settings = PipelineSettings(start_ramp=0.0, motor_rate_budget=None, joint_limit_margin=0.35)
    # without self-collision the range is the margin's alone (with it, see the test below)
    pipeline = CommandPipeline(settings, dataclasses.replace(PARAMS, self_collision=False), H)
    lo, hi = pipeline.joint_range
    assert (lo, hi) == pytest.approx((-math.pi / 2 + 0.35, math.pi / 2 - 0.35), rel=EXACT)
    phi = np.array([hi - 0.001, lo + 0.001, 0.0, hi + 0.1, hi + 0.1, lo - 0.1])
    u = np.concatenate([[1.0, -1.0, 1.0, 1.0, -1.0, -1.0], np.full(6, 2.0)])
    shaped = pipeline.shape(0.0, phi, np.zeros(6), u)
    joint = shaped.u_applied[:6]
    assert phi[0] + H * joint[0] == pytest.approx(hi, rel=EXACT)
    assert phi[1] + H * joint[1] == pytest.approx(lo, rel=EXACT)
    assert joint[2] == 1.0  # far inside: unchanged
    assert joint[3] == 0.0 and joint[5] == 0.0  # outside, moving further out: stopped
    assert joint[4] == -1.0  # outside, moving back in: unchanged
    assert shaped.at_limit.tolist() == [True, True, False, True, False, True]
    assert np.array_equal(shaped.u_applied[6:], u[6:])  # rolls are not limited by the joint range


def test_joint_range_is_cut_to_the_collision_free_bend_limit_with_self_collision() -> None:
    """Paper geometry: neighbouring rings touch at 39.6 deg (closed form and search, tests/test_bend_range.py),
    inside the margin's 70 deg, so the range is +-39.6 deg; clear geometry: the rings clear 90 deg and the
    margin's +-(pi/2 - 0.35) stays."""
    settings = PipelineSettings(joint_limit_margin=0.35)
    touch = ring_touch_angle(PARAMS)
    assert CommandPipeline(settings, PARAMS, H).joint_range == pytest.approx((-touch, touch), rel=EXACT)
    clear = PARAMS.with_geometry("clear")
    margin_only = (-math.pi / 2 + 0.35, math.pi / 2 - 0.35)
    assert CommandPipeline(settings, clear, H).joint_range == pytest.approx(margin_only, rel=EXACT)


def test_motor_limit_scales_the_whole_command_to_the_budget() -> None:
    """Motor rates computed independently (eq. (1)-(3) at both ends of the step, differenced, through the
    coupling matrix) stay within the budget, the direction of u is kept, and a command within the budget is
    not touched."""
    settings = PipelineSettings(start_ramp=0.0, joint_limit_margin=None, motor_rate_budget=1.0)
    pipeline = CommandPipeline(settings, PARAMS, H)
    C = coupling_matrix(PARAMS)
    rng = np.random.default_rng(2)
    scaled = 0
    for _ in range(30):
        phi, gamma, u = _random_state(rng)
        u = 8.0 * u  # often beyond the 5 rad/s motors
        shaped = pipeline.shape(0.0, phi, gamma, u)
        n = phi.size
        now = joint_angles_for_planar_state(phi, gamma, PARAMS.layout)
        nxt = joint_angles_for_planar_state(
            phi + H * shaped.u_applied[:n], gamma + H * shaped.u_applied[n:], PARAMS.layout
        )
        peak = np.abs(actuator_targets_from_joint_rates((nxt - now) / H, C=C)).max()
        # 1 % above the budget at most: three fixed-point steps of a map that is linear to O(h u) = O(0.1)
        assert peak <= PARAMS.ctrl_limit * 1.01
        assert np.allclose(shaped.u_applied, shaped.scale * u, rtol=EXACT, atol=0.0)
        if shaped.scale < 1.0:
            scaled += 1
            assert peak >= PARAMS.ctrl_limit * 0.95  # scaled to the budget, not far below it
    assert scaled > 5  # the sample really exercised the limit
    small = pipeline.shape(0.0, np.zeros(6), np.zeros(6), np.full(12, 0.1))
    assert small.scale == 1.0 and np.array_equal(small.u_applied, np.full(12, 0.1))


BOUND_ROUNDING = 1e-9
"""rad/s: the independently computed motor rates carry rounding of (|angle| eps) / h ~ 1e-12 rad/s."""


@pytest.mark.parametrize("layout", ["chain", "shell"])
@pytest.mark.parametrize("drive", ["coupled", "direct"])
def test_motor_rate_bound_is_never_below_the_motor_rates(layout: str, drive: str) -> None:
    """motor_rate_bound (the derivative bounds of eq. (1)-(3)) is >= the motor rates computed independently
    (eq. (1)-(3) at both ends of the step, differenced, through C), over random shapes up to |phi| = 1.3 rad,
    rolls near the worst case tan(rho) = 1/cos(phi), and steps large enough to matter; and it is finite there,
    and within a factor 3 of the rates for the small shapes the scenarios have (the skip must be useful)."""
    params = dataclasses.replace(PARAMS, layout=layout, drive=drive)
    C = np.ascontiguousarray(coupling_matrix(params))
    rng = np.random.default_rng(5)
    ratios = []
    for trial in range(400):
        reach = 1.3 if trial % 2 else 0.4
        phi = rng.uniform(-reach, reach, 6)
        gamma = rng.uniform(-3.0, 3.0, 6)
        if trial % 3 == 0:
            gamma = np.arctan(1.0 / np.cos(phi)) + rng.normal(0.0, 0.05, 6)
        u = rng.normal(0.0, 3.0, 12)
        u[:6] = np.clip(u[:6], (-reach - phi) / H, (reach - phi) / H)  # stay within |phi| <= reach
        now = joint_angles_for_planar_state(phi, gamma, layout)
        nxt = joint_angles_for_planar_state(phi + H * u[:6], gamma + H * u[6:], layout)
        peak = np.abs(actuator_targets_from_joint_rates((nxt - now) / H, C=C)).max()
        bound = motor_rate_bound(phi, u, H, layout == "shell", C)
        assert math.isfinite(bound)
        assert bound >= peak - BOUND_ROUNDING
        if reach < 1.0:
            ratios.append(bound / peak)
    assert np.median(ratios) < 3.0
    assert motor_rate_bound(np.full(6, 1.45), np.zeros(12), H, False, C) == math.inf


def test_validation_names_the_field() -> None:
    with pytest.raises(ValueError, match="start_ramp"):
        PipelineSettings(start_ramp=-1.0)
    with pytest.raises(ValueError, match="joint_limit_margin"):
        PipelineSettings(joint_limit_margin=2.0)
    with pytest.raises(ValueError, match="motor_rate_budget"):
        PipelineSettings(motor_rate_budget=0.0)


def test_both_backends_log_u_and_u_applied_with_the_same_ramp() -> None:
    """With the default pipeline, |u_applied| / |u| over the first second is the start ramp in both logs (fig9
    on the model without self-collision never reaches the joint range or the motor limit; with it, its joints 3
    and 5 reach the rings' 39.6 deg within the second, and at the clear geometry its 2.2x faster rolls reach
    the motor limit), and u_applied is what the ramp makes of u."""
    scenario = get_scenario("fig9").replace(duration=1.0)
    model = model_params_for(scenario, self_collision=False)
    ratios = {}
    for name in ("kinematic", "mujoco"):
        pipeline = CommandPipeline(PipelineSettings(), model, scenario.control_dt)
        log = simulate(scenario, make_backend(name, scenario, model), pipeline=pipeline, progress=False)
        assert log["u_applied"].shape == log["u"].shape
        ramp = np.array([pipeline.ramp(t) for t in log["t"]])
        assert np.array_equal(log["command_ramp"], ramp)
        assert np.all(log["command_scale"] == 1.0) and not log["phi_at_limit"].any()
        assert np.allclose(log["u_applied"], ramp[:, None] * log["u"], rtol=EXACT, atol=0.0)
        norm_u = np.linalg.norm(log["u"], axis=1)
        ratios[name] = np.linalg.norm(log["u_applied"], axis=1) / norm_u
    np.testing.assert_allclose(ratios["kinematic"], ratios["mujoco"], rtol=1e-9, atol=1e-12)
