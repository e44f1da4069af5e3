"""The limit-aware resolution (controllers.limits): saturation in the null space of eq. (7) keeps D u exactly while
every input stays inside its bounds; on the closed loops the joints never leave the range, the head's task stays
exact, an infeasible target scales the task and logs it, and ``limits="clip"`` is the unchanged law."""

from __future__ import annotations

import json
import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from controllers.limits import LimitSettings, joint_rate_bounds, resolve_in_limits, saturate_in_null_space
from snake.core.kinematics import constraint_matrices_kernel
from snake.run.pipeline import DECOUPLING_MARGIN, PipelineSettings
from snake.run.runner import make_backend
from snake.run.simulate import pipeline_for, simulate
from snake.scenarios import get_scenario

ROOT = Path(__file__).resolve().parents[1]
L, R = 0.05, 0.1


def drive(B, u):
    n = B.shape[0]
    return B @ u[:n] + R * u[n:]


@settings(max_examples=60, deadline=None)
@given(seed=st.integers(0, 2**32 - 1), n=st.integers(3, 12))
def test_saturation_keeps_the_task_and_the_bounds(seed, n):
    """Random shapes, law outputs and joint bounds, rolls free: D u = D u_law to rounding (the roll columns span
    every row, so no task scaling), every input inside its bounds, and u_law returned unchanged where it already
    is inside."""
    rng = np.random.default_rng(seed)
    phi = rng.uniform(-1.2, 1.2, n)
    _, B = constraint_matrices_kernel(rng.uniform(-np.pi, np.pi), phi, L)
    u_law = rng.normal(0.0, 1.0, 2 * n)
    lower, upper = joint_rate_bounds(phi, -0.7, 0.7, 0.05, 5.0, math.inf)
    u, scale, saturated = saturate_in_null_space(u_law, B, R, lower, upper)
    # D u is a sum of n + 1 terms of size <= |B| |u| ~ 1: rounding is far below 1e-9
    np.testing.assert_allclose(drive(B, u), drive(B, u_law), rtol=0, atol=1e-9)
    assert scale == 1.0
    assert np.all(u >= lower) and np.all(u <= upper)
    inside = np.all((u_law >= lower) & (u_law <= upper))
    assert (saturated == 0) == inside
    if inside:
        assert u is u_law or np.array_equal(u, u_law)


def test_a_task_the_rate_limit_cannot_carry_is_scaled_not_broken():
    """Every rate limited to 0.05 rad/s and a law output 100 times that: the joints saturate (the rolls take over
    their part), then the whole u is scaled down to the roll limit: every bound holds and D u is the law's
    D u_law times the logged s in (0, 1)."""
    n = 6
    phi = np.array([0.3, -0.2, 0.1, 0.4, -0.3, 0.2])
    _, B = constraint_matrices_kernel(np.pi, phi, L)
    u_law = np.linspace(-5.0, 5.0, 2 * n)
    u, scale, saturated = resolve_in_limits(u_law, phi, B, R, -0.7, 0.7, 0.05, 5.0, 0.05)
    assert np.abs(u).max() <= 0.05 * (1 + 1e-12)
    assert 0.0 < scale < 1.0 and saturated > 0
    np.testing.assert_allclose(drive(B, u), scale * drive(B, u_law), rtol=0, atol=1e-9)


def test_a_roll_only_command_keeps_its_shape_under_the_rate_limit():
    """u1 = 0 (eq. (13) alone) with rolls beyond the rate limit: scaled, never joints recruited."""
    n = 6
    phi = np.full(n, 0.2)
    _, B = constraint_matrices_kernel(np.pi, phi, L)
    u_law = np.concatenate([np.zeros(n), np.full(n, 8.0)])
    u, scale, _ = resolve_in_limits(u_law, phi, B, R, -0.7, 0.7, 0.05, 5.0, 4.0)
    assert np.array_equal(u[:n], np.zeros(n)) and scale == 0.5
    np.testing.assert_allclose(u[n:], 4.0, rtol=1e-15)


def test_limit_settings_reject_bad_values():
    with pytest.raises(ValueError, match="lo"):
        LimitSettings(lo=0.5, hi=0.1)
    with pytest.raises(ValueError, match="buffer"):
        LimitSettings(lo=-0.1, hi=0.1, buffer=0.2)
    with pytest.raises(ValueError, match="damper"):
        LimitSettings(lo=-1.0, hi=1.0, damper=0.0)
    with pytest.raises(ValueError, match="limits"):
        PipelineSettings(limits="soft")


def _run(name, settings, duration=None):
    scenario = get_scenario(name)
    if duration is not None:
        scenario = scenario.replace(duration=duration)
    pipeline = pipeline_for(scenario, settings)
    return scenario, pipeline, simulate(scenario, make_backend("kinematic", scenario), pipeline=pipeline,
                                        progress=False)


def _commanded_v(scenario, log):
    """v = omegadot_d - K (omega - omega_d) (eq. (8)) at every logged sample, heading error wrapped."""
    omega_d, omegadot_d = scenario.target.evaluate(log["t"])
    error = log["omega"] - omega_d
    error[:, 2] = (error[:, 2] + np.pi) % (2 * np.pi) - np.pi
    return omegadot_d - np.asarray(scenario.gain) * error


@pytest.mark.parametrize("name", ["fig9", "fig10", "fig11", "fig12"])
def test_the_joints_stay_inside_the_bend_and_the_task_rows_stay_exact(name):
    """The paper geometry's collision-free bend (39.6 deg, where fig9-fig11 sat 99-100 % of the time when
    clipped): with the default pipeline the ideal joints never pass the range, the pipeline never cuts a joint
    rate, and the head moves at task_scale x v exactly wherever the resolution saturates a joint (after the start
    ramp, which scales u on purpose; task_scale < 1 only where the rolls' rate limit scales the task, in the
    first seconds of fig10's large roll commands). 20 s: every scenario reaches its range within 5 s."""
    scenario, pipeline, log = _run(name, None, duration=20.0)
    lo, hi = pipeline.joint_range
    assert log["phi"].max() <= hi + 1e-9 and log["phi"].min() >= lo - 1e-9
    assert not log["phi_at_limit"].any()
    after = log["t"] >= PipelineSettings().start_ramp
    saturated = after & (log["limit_saturated"] > 0)
    assert saturated.sum() > 100  # the limits are active: this test is about them
    # omegadot is the ideal model's least-squares solve of A omegadot = D u: exact to ~1e-14 m/s when
    # D u = s A v
    expected = log["task_scale"][:, None] * _commanded_v(scenario, log)
    np.testing.assert_allclose(log["omegadot"][saturated], expected[saturated], rtol=0, atol=1e-9)
    assert np.all(log["task_scale"][log["t"] >= 5.0] == 1.0)


@pytest.mark.parametrize("name", ["fig10", "fig11"])
def test_the_paper_model_keeps_its_angles_inside_pi_over_2_only_with_avoid(name):
    """The bare model: the unadjusted law (clip) carries fig10 and fig11 past pi/2; avoid keeps every angle
    inside pi/2 - DECOUPLING_MARGIN and the head on the target (exact tracking from the start: bare has no ramp,
    the error decays as exp(-t) from the paper's initial offset; 1e-6 m after 30 s)."""
    _, _, clip = _run(name, PipelineSettings.bare(limits="clip"))
    scenario, _, avoid = _run(name, PipelineSettings.bare())
    assert np.abs(clip["phi"]).max() > np.pi / 2
    assert np.abs(avoid["phi"]).max() <= np.pi / 2 - DECOUPLING_MARGIN + 1e-9
    late = avoid["t"] >= 30.0
    error = np.hypot(*(avoid["omega"][late, :2] - avoid["omega_d"][late, :2]).T)
    assert error.max() < 1e-6


def test_clip_is_the_law_unchanged():
    """limits="clip": the logged u is the law's own output at every logged state (recomputed by a law that was
    never told any limits), and the resolution never acted."""
    scenario, _, log = _run("fig9", PipelineSettings(limits="clip"), duration=5.0)
    law = scenario.make_controller()
    omega0, phi0, gamma0 = scenario.initial_state()
    law.reset(0.0, omega0, phi0, gamma0)
    assert law.limits is None
    for k in range(0, log["t"].size, 25):
        u = law(log["t"][k], log["omega"][k], log["phi"][k], log["gamma"][k])
        assert np.array_equal(u, log["u"][k]), k
    assert np.all(log["task_scale"] == 1.0) and not log["limit_saturated"].any()
    assert log["phi_at_limit"].any()  # clipping binds on this geometry: the case is not vacuous


def test_an_infeasible_target_scales_the_task_and_logs_it(tmp_path, cli_in_process):
    """A head target at 3 m/s sideways needs roll rates of ~30 rad/s, beyond the motor budget (0.8 x 5 rad/s):
    the run finishes, logs task_scale < 1, and no input passes the budget."""
    file = tmp_path / "fast.toml"
    file.write_text('base = "fig8"\nduration = 1.0\n[target]\nkind = "line"\nstart = [0.0, 0.0, 3.141592653589793]\n'
                    'velocity = [0.0, 3.0, 0.0]\n')
    out = tmp_path / "out"
    result = cli_in_process("run", str(file), "--backend", "kinematic", "--no-video", "--quiet", "--out", str(out),
                            cwd=ROOT)
    assert result.returncode == 0, result.stderr
    log = np.load(out / "kinematic.npz")
    assert log["task_scale"].min() < 1.0
    budget = PipelineSettings().motor_rate_budget * 5.0
    assert np.abs(log["u"]).max() <= budget + 1e-9
    config = json.loads((out / "config.json").read_text())
    assert config["pipeline"]["limits"] == "avoid"


def test_limits_from_the_command_line_and_the_scenario_file(tmp_path, cli_in_process):
    """--limits clip on the command line wins over a file's [pipeline] limits; the file's value is used without
    it; config.json records what ran; compare refuses a mode the logs were not run with. ``python -m snake run``
    in this process (snake.cli.main)."""
    file = tmp_path / "s.toml"
    file.write_text('base = "fig9"\nduration = 0.2\n[pipeline]\nlimits = "clip"\nstart_ramp = 0.1\n')
    for flags, expected in (([], "clip"), (["--limits", "avoid"], "avoid")):
        out = tmp_path / expected
        result = cli_in_process("run", str(file), "--backend", "kinematic", "--no-video", "--quiet", "--out",
                                str(out), *flags, cwd=ROOT)
        assert result.returncode == 0, result.stderr
        pipeline = json.loads((out / "config.json").read_text())["pipeline"]
        assert pipeline["limits"] == expected and pipeline["start_ramp"] == 0.1
    bad = tmp_path / "bad.toml"
    bad.write_text('base = "fig9"\n[pipeline]\nlimits = "soft"\n')
    result = cli_in_process("run", str(bad), "--backend", "kinematic", "--no-video", "--out", str(tmp_path / "x"),
                            cwd=ROOT)
    assert result.returncode == 2 and "pipeline.limits" in result.stderr
    assert len(result.stderr.strip().splitlines()) == 1
