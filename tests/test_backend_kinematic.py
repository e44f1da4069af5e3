"""The ideal backend: integration order, constraint residual, determinism, and the paper's behaviours of
Fig. 7-12 over the full 60 s."""

import numpy as np
import pytest

from snake.backends.kinematic import KinematicBackend
from snake.run.pipeline import PipelineSettings
from snake.run.runner import make_backend
from snake.run.simulate import pipeline_for, simulate
from snake.scenarios import SCENARIOS, get_scenario

# Every law returns u with all n rows of eq. (7) consistent, so the least-squares head solve is exact and the
# residual is rounding (entries <= 1, ~20 flops): 1e-12 m/s bounds it away from singular shapes.
RESIDUAL_TOL = 1e-12
# With every row consistent the head obeys edot = -K e exactly (K = 1/s), so after 60 s the tracking error is
# e^-60 of the initial 2pi/3 rad, i.e. rounding; RK4's local error on this linear ODE is (h K)^5 / 120 ~ 1e-12.
TRACKING_TOL = 1e-9  # m and rad
# "Non-singular": det(A^T A) above the paper's own singularity threshold of section 5 (0.001 m^2).
SINGULAR_DET = 1e-3
# Singularity avoidance by the null-space term of eq. (11) / (15): gradient ascent on V = a det(A^T A) + ...
# must move the shape well away from the singular set, not just keep it where it started. After 5 s (5 / K:
# the tracking transient is over) det(A^T A) must exceed AVOIDANCE_GAIN times its initial value, and never fall
# below it. Measured on the ideal backend, bare pipeline, over 10 s (both runs of the test below): with the
# paper's eps the late minimum is 159 (fig9), 221 (fig10), 232 (fig11) times the initial 2.98e-3 m^2; with
# eps = 0 it is 6.0, 8.6, 7.8 times, and fig10 and fig11 dip to 1.13e-3 and 0.94e-3 m^2 on the way. 30 lies a
# factor >= 3.5 from both sides, so the bound separates "avoids" from "tracks without the null-space term".
AVOIDANCE_GAIN = 30.0
AVOIDANCE_AFTER_S = 5.0


def run(name, **changes):
    scenario = get_scenario(name).replace(**changes) if changes else get_scenario(name)
    bare = pipeline_for(scenario, PipelineSettings.bare())  # the paper's model: no command shaping
    return scenario, simulate(scenario, make_backend("kinematic", scenario), pipeline=bare, progress=False)


@pytest.fixture(scope="module")
def full_runs():
    return {name: run(name) for name in SCENARIOS}


def final_error(log):
    err = log["omega"][-1] - log["omega_d"][-1]
    return np.hypot(err[0], err[1]), abs(np.angle(np.exp(1j * err[2])))


def test_rk4_converges_at_fourth_order():
    """Halving the step divides the error at t = 2 s by ~16 (RK4); the band 10-22 allows the pre-asymptotic
    drift of the ratio at these steps."""
    ref = run("fig9", duration=2.0, control_dt=0.0025)[1]
    errors = []
    for dt in (0.04, 0.02, 0.01):
        log = run("fig9", duration=2.0, control_dt=dt)[1]
        errors.append(np.abs(log["phi"][-1] - ref["phi"][-1]).max())
    ratios = np.array(errors[:-1]) / np.array(errors[1:])
    assert np.all((ratios > 10) & (ratios < 22)), (errors, ratios)


def test_same_inputs_give_bit_identical_logs():
    a = run("fig12", duration=3.0)[1]
    b = run("fig12", duration=3.0)[1]
    assert a.keys() == b.keys()
    for key in a:
        assert np.array_equal(a[key], b[key], equal_nan=True), key


def test_log_has_the_documented_fields_and_shapes():
    scenario, log = run("fig12", duration=0.5)
    T, n = scenario.n_steps + 1, scenario.geometry.n_units
    shapes = {
        "t": (T,),
        "omega": (T, 3),
        "phi": (T, n),
        "gamma": (T, n),
        "u": (T, 2 * n),
        "det_ATA": (T,),
        "residual": (T,),
        "motion_group": (T,),
    }
    for key, shape in shapes.items():
        assert log[key].shape == shape, key
    from snake.run.simulate import LOG_FIELDS

    assert set(log) - {"switch_times"} == set(LOG_FIELDS)  # every field documented


def test_fig7_eq8_reaches_a_singular_shape_and_stops(full_runs):
    _, log = full_runs["fig7"]
    assert log["det_ATA"][0] > SINGULAR_DET
    assert log["det_ATA"][-1] < 1e-12  # converged onto the singular shape
    # nearly straight (the lemma's straight-line/arc shape): every relative angle below a tenth of the
    # smallest initial one (pi/15 = 0.21 rad)
    assert np.abs(log["phi"][-1]).max() < 0.02
    late = log["t"] >= 30.0
    progress = np.ptp(log["omega"][late, 0])
    assert progress < 0.01 * 0.1 * 30.0  # < 1 % of the 3 m the target covers in the last 30 s
    assert final_error(log)[0] > 3.0  # the target ran away


def test_fig8_rolls_only_keeps_shape_and_tracks(full_runs):
    _, log = full_runs["fig8"]
    np.testing.assert_array_equal(log["phi"], np.broadcast_to(log["phi"][0], log["phi"].shape))  # u1 = 0
    pos, heading = final_error(log)
    assert pos < TRACKING_TOL and heading < TRACKING_TOL


@pytest.mark.parametrize("name", ["fig9", "fig10", "fig11", "fig12"])
def test_composite_null_space_grouped_track_without_singular_shape(full_runs, name):
    """Exact tracking; det(A^T A) above the paper's threshold (for fig9-11 the stronger avoidance check is
    test_eq11_eq15_null_space_term_moves_the_shape_away_from_singular)."""
    _, log = full_runs[name]
    pos, heading = final_error(log)
    assert pos < TRACKING_TOL and heading < TRACKING_TOL
    assert log["det_ATA"].min() > SINGULAR_DET
    assert log["residual"].max() < RESIDUAL_TOL
    assert not log["damped"].any()


def test_fig12_motion_group_switches_repeatedly_through_every_group(full_runs):
    _, log = full_runs["fig12"]
    assert log["switch_times"].size >= 5
    assert set(np.unique(log["motion_group"])) == {0, 1, 2}
    switches = np.flatnonzero(np.diff(log["motion_group"]) != 0)
    assert switches.size == log["switch_times"].size


def test_literal_reading_of_eq13_moves_head_at_twice_v():
    """Evidence for the decision on eq. (11) + (13): read literally with xi = 1 the head velocity is 2 v, so
    with K = 1 the head leads the target by omegadot_d / 2 = 0.05 m in steady state."""
    from snake.scenarios import ControllerSpec

    scenario = get_scenario("fig9")
    options = dict(scenario.controller.kwargs, split="literal")
    scenario = scenario.replace(
        controller=ControllerSpec(law="composite", options=tuple(options.items())), duration=30.0
    )
    log = simulate(
        scenario,
        KinematicBackend(half_length=0.05, roll_radius=0.1, control_dt=0.01),
        pipeline=pipeline_for(scenario, PipelineSettings.bare()),
        progress=False,
    )
    lead = log["omega"][-1, 0] - log["omega_d"][-1, 0]
    assert abs(lead - 0.05) < 1e-6  # e(30 s) - e_ss ~ e^-60 (the gain doubles to 2 K)


def avoids_singular_shape(log) -> bool:
    """det(A^T A) never below its initial value and, after AVOIDANCE_AFTER_S, AVOIDANCE_GAIN times above it."""
    det, t = log["det_ATA"], log["t"]
    return bool(det.min() >= det[0] and det[t >= AVOIDANCE_AFTER_S].min() >= AVOIDANCE_GAIN * det[0])


@pytest.mark.parametrize("name", ["fig9", "fig10", "fig11"])
def test_eq11_eq15_null_space_term_moves_the_shape_away_from_singular(name):
    """With the paper's eps the shape avoids the singular set; the same law with eps = 0 (which tracks just as
    exactly) fails the same check, so the check measures the null-space term."""
    from snake.scenarios import ControllerSpec

    scenario, log = run(name, duration=10.0)
    assert scenario.controller.kwargs["eps"] > 0
    assert avoids_singular_shape(log), (log["det_ATA"].min(), log["det_ATA"][log["t"] >= AVOIDANCE_AFTER_S].min())
    options = dict(scenario.controller.kwargs, eps=0.0)
    plain = scenario.replace(controller=ControllerSpec(law=scenario.controller.law, options=tuple(options.items())))
    log0 = simulate(plain, make_backend("kinematic", plain), pipeline=pipeline_for(plain, PipelineSettings.bare()),
                    progress=False)
    for each in (log, log0):  # both track exactly, e(t) = e(0) exp(-K t): only the avoidance differs
        err = each["omega"] - each["omega_d"]
        err[:, 2] = np.angle(np.exp(1j * err[:, 2]))
        expected = err[0] * np.exp(-np.asarray(scenario.gain) * scenario.duration)
        np.testing.assert_allclose(err[-1], expected, atol=TRACKING_TOL)
    assert not avoids_singular_shape(log0)


# The normal equations of eq. (7)'s head solve are used only where cond(A^T A) <= 1e4, so they agree with an
# SVD least-squares solution to ~1e4 eps relative; 1e-10 leaves a margin of 100.
HEAD_SOLVE_REL = 1e-10


def test_head_solve_is_the_least_squares_solution_and_damps_near_singular_shapes():
    """head_velocity against numpy's SVD: lstsq where A is well conditioned (the normal-equation path), and
    Nakamura-Hanafusa's damped V diag(s / (s^2 + lambda^2)) U^T where sigma_min < sigma_threshold (the SVD
    path), on random A with prescribed singular values; det(A^T A) of the same kernel against numpy's det."""
    from controllers.base import SolveSettings
    from snake.backends.kinematic import head_velocity, head_velocity_det_kernel

    rng = np.random.default_rng(3)
    solve = SolveSettings()
    n, R = 6, 0.03
    for trial in range(60):
        U, _ = np.linalg.qr(rng.normal(size=(n, 3)))
        V, _ = np.linalg.qr(rng.normal(size=(3, 3)))
        small = [0.5, 2e-3, 1e-4][trial % 3]  # normal equations / SVD undamped / SVD damped
        s = np.array([1.5, 0.7, small])
        A = U @ np.diag(s) @ V.T
        B = np.tril(rng.normal(size=(n, n)))
        u = rng.normal(size=2 * n)
        Du = B @ u[:n] + R * u[n:]
        omegadot, residual, damped = head_velocity(A, B, R, u, solve)
        if small >= solve.sigma_threshold:
            expected = np.linalg.lstsq(A, Du, rcond=None)[0]
            assert not damped
        else:
            lam2 = solve.lambda_max**2 * (1.0 - (small / solve.sigma_threshold) ** 2)
            expected = V @ np.diag(s / (s**2 + lam2)) @ U.T @ Du
            assert damped
        assert np.allclose(omegadot, expected, rtol=HEAD_SOLVE_REL, atol=HEAD_SOLVE_REL * np.abs(expected).max())
        assert abs(residual - np.linalg.norm(A @ omegadot - Du)) <= RESIDUAL_TOL
        det = head_velocity_det_kernel(A, B, R, u, solve.sigma_threshold, solve.lambda_max)[3]
        assert det == pytest.approx(np.linalg.det(A.T @ A), rel=HEAD_SOLVE_REL)
